"""SynManDex-Human: an object-conditioned DDPM over the pre-grasp vector (paper Sec. 3.2, App. B.1, Eq. 13-14).

The model learns p(h_0 | M): ``h`` is a pre-grasp vector (``PreGraspVectorLayout``), ``M`` the object
given by its BPS code (:mod:`bps`), plus a label vector (side, grasp type, hand role one-hot). The
denoiser predicts the noise (Eq. 14) from (h_t, t, BPS code, labels); sampling is ancestral DDPM
(Eq. 13 with the posterior variance) or few-step DDIM.

Architecture: BPS code -> MLP -> object embedding; labels -> linear embedding; t -> sinusoidal ->
MLP; the three embeddings are summed into a condition vector that modulates (FiLM: scale and shift)
every block of a residual-MLP denoiser. Labels are zeroed with probability ``label_drop`` in training,
so a zero label vector means "any side / type / role" at sampling time.

Normalisation: the network works on ``(h - mean) / std`` with mean/std from the training set
(``Normalizer``, saved in the checkpoint). Near-constant dimensions get ``std_floor`` so they do not
blow up; samples are de-normalised back to SI units before they leave ``sample``.

Checkpoints hold only tensors and plain Python containers and load with ``torch.load(weights_only=True)``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from torch import nn

from synmandex_envs.runtime import atomic_write

from .hand_model import JOINT_LOWER, JOINT_UPPER, HandModel, matrix_to_rot6d, rot6d_to_matrix
from .records import GRASP_TYPES, HAND_ROLES, SIDES, HumanPreGrasp

__all__ = [
    "DiffusionError",
    "PreGraspVectorLayout",
    "LAYOUT",
    "DiffusionConfig",
    "Normalizer",
    "NoiseSchedule",
    "PreGraspDenoiser",
    "PreGraspDiffusion",
    "records_to_vectors",
    "labels_for",
    "draw_labels",
    "vectors_to_records",
    "save_checkpoint",
    "load_checkpoint",
]


class DiffusionError(ValueError):
    """Bad input or configuration for the pre-grasp diffusion model."""


@dataclass(frozen=True)
class PreGraspVectorLayout:
    """Layout of the 29-D pre-grasp vector h (object frame, SI units) and of the 11-D label vector.

    h = [wrist_pos (3, m) | wrist_rot 6D (6: first two columns of the hand->object rotation,
    Zhou et al. 2019) | theta (20, rad, hand_model.THETA_NAMES)].
    labels = [side one-hot (2: SIDES) | grasp type one-hot (5: GRASP_TYPES) | hand role one-hot
    (4: HAND_ROLES)]; all zeros = unconditioned.
    """

    wrist_pos: slice = field(default_factory=lambda: slice(0, 3))
    wrist_rot6d: slice = field(default_factory=lambda: slice(3, 9))
    theta: slice = field(default_factory=lambda: slice(9, 29))
    dim: int = 29
    side: slice = field(default_factory=lambda: slice(0, 2))
    grasp_type: slice = field(default_factory=lambda: slice(2, 7))
    hand_role: slice = field(default_factory=lambda: slice(7, 11))
    label_dim: int = 11

    def describe(self) -> dict[str, list[int]]:
        return {
            k: [v.start, v.stop]
            for k, v in (
                ("wrist_pos", self.wrist_pos),
                ("wrist_rot6d", self.wrist_rot6d),
                ("theta", self.theta),
                ("side", self.side),
                ("grasp_type", self.grasp_type),
                ("hand_role", self.hand_role),
            )
        }


LAYOUT = PreGraspVectorLayout()


def labels_for(side: str | None = None, grasp_type: str | None = None, hand_role: str | None = None) -> np.ndarray:
    """Label vector (11,) for the given side / grasp type / role; a None part stays all-zero (any)."""
    v = np.zeros(LAYOUT.label_dim, dtype=np.float32)
    for value, names, sl in ((side, SIDES, LAYOUT.side), (grasp_type, GRASP_TYPES, LAYOUT.grasp_type),
                             (hand_role, HAND_ROLES, LAYOUT.hand_role)):
        if value is None:
            continue
        if value not in names:
            raise DiffusionError(f"{value!r} is not one of {names}")
        v[sl.start + names.index(value)] = 1.0
    return v


def draw_labels(
    combos: Sequence[Sequence],
    n: int,
    rng: np.random.Generator,
    side: str | None = None,
    grasp_type: str | None = None,
    hand_role: str | None = None,
) -> np.ndarray:
    """Label vectors (n,11): the given parts fixed, the others drawn from ``combos`` ([side, type, role,
    count] rows, e.g. a checkpoint's ``label_combos``) in proportion to their counts. When no combo
    matches the fixed parts, the unspecified parts stay zero ("any")."""
    want = (side, grasp_type, hand_role)
    rows = [c for c in combos if all(w is None or w == v for w, v in zip(want, c[:3]))]
    if not rows:
        return np.repeat(labels_for(side, grasp_type, hand_role)[None], n, 0)
    p = np.array([float(c[3]) for c in rows])
    pick = rng.choice(len(rows), size=n, p=p / p.sum())
    return np.stack([labels_for(*rows[i][:3]) for i in pick]).astype(np.float32)


def records_to_vectors(records: Sequence[HumanPreGrasp]) -> tuple[np.ndarray, np.ndarray]:
    """Pre-grasp vectors (N,29) and label vectors (N,11), float32, from records (object frame)."""
    if not records:
        raise DiffusionError("no records")
    h = np.zeros((len(records), LAYOUT.dim), dtype=np.float32)
    lab = np.zeros((len(records), LAYOUT.label_dim), dtype=np.float32)
    for i, r in enumerate(records):
        h[i, LAYOUT.wrist_pos] = r.wrist_pos
        h[i, LAYOUT.wrist_rot6d] = matrix_to_rot6d(torch.as_tensor(r.wrist_rot, dtype=torch.float32)).numpy()
        h[i, LAYOUT.theta] = r.theta
        lab[i] = labels_for(r.side, r.grasp_type, r.hand_role)
    return h, lab


def vectors_to_records(
    h: np.ndarray | torch.Tensor,
    labels: np.ndarray | torch.Tensor,
    object_id: str,
    scale: float = 1.0,
    source: str = "diffusion",
) -> list[HumanPreGrasp]:
    """Decode vectors (N,29) + labels (N,11) into records: 6D -> rotation, theta clamped to the joint
    ranges, keypoints from the hand model. approach_dir is the palm normal (hand +x) in the object frame,
    the direction a hand closes along; an all-zero label part decodes to right / power_wrap / single.
    """
    h = torch.as_tensor(np.asarray(h), dtype=torch.float32)
    labels = np.asarray(labels, dtype=np.float32)
    if h.ndim != 2 or h.shape[1] != LAYOUT.dim or labels.shape != (h.shape[0], LAYOUT.label_dim):
        raise DiffusionError(f"expected h (N,{LAYOUT.dim}) and labels (N,{LAYOUT.label_dim})")
    rot = rot6d_to_matrix(h[:, LAYOUT.wrist_rot6d])
    theta = torch.maximum(torch.minimum(h[:, LAYOUT.theta], JOINT_UPPER), JOINT_LOWER)
    model = HandModel()
    out = []
    for i in range(h.shape[0]):
        side = SIDES[int(np.argmax(labels[i, LAYOUT.side]))] if labels[i, LAYOUT.side].any() else "right"
        gt = GRASP_TYPES[int(np.argmax(labels[i, LAYOUT.grasp_type]))]
        role = HAND_ROLES[int(np.argmax(labels[i, LAYOUT.hand_role]))]
        kp = model.keypoints(theta[i : i + 1], h[i : i + 1, LAYOUT.wrist_pos], rot[i : i + 1], scale, side=side)[0]
        out.append(
            HumanPreGrasp(
                object_id=object_id, side=side, grasp_type=gt, hand_role=role,
                approach_dir=rot[i, :, 0].numpy(), wrist_pos=h[i, LAYOUT.wrist_pos].numpy(),
                wrist_rot=rot[i].numpy(), theta=theta[i].numpy(), keypoints=kp.numpy(),
                source=source, scale=scale,
            )
        )
    return out


# ----------------------------------------------------------------------------- config / normaliser / schedule


@dataclass
class DiffusionConfig:
    """Hyper-parameters (plain values: stored in checkpoints as a dict)."""

    x_dim: int = LAYOUT.dim
    label_dim: int = LAYOUT.label_dim
    bps_dim: int = 1024
    hidden: int = 512
    n_blocks: int = 4
    cond_dim: int = 256
    timesteps: int = 100
    schedule: str = "cosine"  # "cosine" (Nichol & Dhariwal 2021) or "linear" (Ho et al. 2020, rescaled to T)
    label_drop: float = 0.1
    dropout: float = 0.0
    x0_clip: float = 6.0  # clamp predicted x0 in normalised units (|z| > 6 sigma is never data)
    std_floor: float = 1e-3


class Normalizer(nn.Module):
    """x -> (x - mean) / std with training-set statistics; std floored for near-constant dims."""

    def __init__(self, dim: int, std_floor: float = 1e-3, per_dim: bool = True) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("std", torch.ones(dim))
        self.std_floor = std_floor
        self.per_dim = per_dim

    def fit(self, x: torch.Tensor) -> "Normalizer":
        if x.ndim != 2 or x.shape[1] != self.mean.shape[0] or x.shape[0] < 2:
            raise DiffusionError(f"normaliser needs (N>=2,{self.mean.shape[0]}) data, got {tuple(x.shape)}")
        if self.per_dim:
            self.mean.copy_(x.mean(0))
            self.std.copy_(x.std(0).clamp_min(self.std_floor))
        else:
            self.mean.fill_(float(x.mean()))
            self.std.fill_(max(float(x.std()), self.std_floor))
        return self

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def denormalize(self, z: torch.Tensor) -> torch.Tensor:
        return z * self.std + self.mean


class NoiseSchedule(nn.Module):
    """Betas and the derived DDPM quantities for T steps (t = 0..T-1; t = 0 is the least noisy)."""

    def __init__(self, timesteps: int, kind: str = "cosine", max_beta: float = 0.5) -> None:
        super().__init__()
        if timesteps < 2:
            raise DiffusionError(f"timesteps must be >= 2, got {timesteps}")
        if kind == "linear":
            # Ho et al. use 1e-4..0.02 for T = 1000; scale so the total noise matches for other T.
            k = 1000.0 / timesteps
            betas = torch.linspace(1e-4 * k, min(0.02 * k, 0.999), timesteps, dtype=torch.float64)
        elif kind == "cosine":
            # Nichol & Dhariwal clip beta at 0.999; with T ~ 100 that makes the last step destroy all
            # signal at once (abar_T ~ 1e-6), so the first reverse step divides eps errors by 1e-3.
            # A 0.5 cap keeps abar_T ~ 1e-4 (x_T is still noise to 1%).
            s = 0.008
            steps = torch.arange(timesteps + 1, dtype=torch.float64) / timesteps
            f = torch.cos((steps + s) / (1 + s) * math.pi / 2) ** 2
            betas = (1 - f[1:] / f[:-1]).clamp(max=max_beta)
        else:
            raise DiffusionError(f"schedule must be 'linear' or 'cosine', got {kind!r}")
        alphas = 1 - betas
        abar = torch.cumprod(alphas, 0)
        abar_prev = torch.cat([torch.ones(1, dtype=torch.float64), abar[:-1]])
        post_var = betas * (1 - abar_prev) / (1 - abar)
        for name, v in (
            ("betas", betas), ("alphas", alphas), ("abar", abar), ("abar_prev", abar_prev),
            ("post_var", post_var),
            # Posterior mean coefficients of x0 and x_t (Ho et al. Eq. 7).
            ("post_c0", betas * abar_prev.sqrt() / (1 - abar)),
            ("post_ct", (1 - abar_prev) * alphas.sqrt() / (1 - abar)),
        ):
            self.register_buffer(name, v.float())
        self.timesteps = timesteps

    def q_sample(self, x0: torch.Tensor, t: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """h_t = sqrt(abar_t) h_0 + sqrt(1 - abar_t) eps (the argument of eps_theta in Eq. 14)."""
        a = self.abar[t][:, None]
        return a.sqrt() * x0 + (1 - a).sqrt() * noise


# ----------------------------------------------------------------------------- network


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal embedding (B,dim) of integer timesteps (Vaswani et al. / Ho et al.)."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, device=t.device, dtype=torch.float32) / half)
    args = t.float()[:, None] * freqs[None]
    emb = torch.cat([torch.sin(args), torch.cos(args)], dim=-1)
    return nn.functional.pad(emb, (0, dim % 2))


class _FiLMBlock(nn.Module):
    def __init__(self, hidden: int, cond_dim: int, dropout: float) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(hidden, elementwise_affine=False)
        self.film = nn.Linear(cond_dim, 2 * hidden)
        self.mlp = nn.Sequential(nn.Linear(hidden, hidden), nn.SiLU(), nn.Dropout(dropout), nn.Linear(hidden, hidden))
        # Zero-init the last layer: every block starts as the identity, which trains stably.
        nn.init.zeros_(self.mlp[-1].weight)
        nn.init.zeros_(self.mlp[-1].bias)

    def forward(self, h: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        scale, shift = self.film(c).chunk(2, dim=-1)
        return h + self.mlp(self.norm(h) * (1 + scale) + shift)


class PreGraspDenoiser(nn.Module):
    """eps_theta(h_t, t, bps, labels): residual MLP with FiLM conditioning."""

    def __init__(self, cfg: DiffusionConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.obj_mlp = nn.Sequential(
            nn.Linear(cfg.bps_dim, cfg.cond_dim * 2), nn.SiLU(), nn.Linear(cfg.cond_dim * 2, cfg.cond_dim)
        )
        self.label_emb = nn.Linear(cfg.label_dim, cfg.cond_dim, bias=False)
        self.t_mlp = nn.Sequential(nn.Linear(cfg.cond_dim, cfg.cond_dim), nn.SiLU(), nn.Linear(cfg.cond_dim, cfg.cond_dim))
        self.inp = nn.Linear(cfg.x_dim, cfg.hidden)
        self.blocks = nn.ModuleList(_FiLMBlock(cfg.hidden, cfg.cond_dim, cfg.dropout) for _ in range(cfg.n_blocks))
        self.out = nn.Sequential(nn.LayerNorm(cfg.hidden), nn.SiLU(), nn.Linear(cfg.hidden, cfg.x_dim))

    def condition(
        self, t: torch.Tensor, bps: torch.Tensor, labels: torch.Tensor, obj_index: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Condition vector (B,cond_dim). ``obj_index`` (B,) given: ``bps`` is a table (K,bps_dim) of
        distinct codes and row i uses ``bps[obj_index[i]]``; the object MLP then runs once per code
        (the same values as running it per row, at K/B of the cost)."""
        obj = self.obj_mlp(bps)
        if obj_index is not None:
            obj = obj[obj_index]
        c = obj + self.label_emb(labels) + self.t_mlp(timestep_embedding(t, self.cfg.cond_dim))
        return nn.functional.silu(c)

    def forward(
        self, x: torch.Tensor, t: torch.Tensor, bps: torch.Tensor, labels: torch.Tensor,
        obj_index: torch.Tensor | None = None,
    ) -> torch.Tensor:
        c = self.condition(t, bps, labels, obj_index)
        h = self.inp(x)
        for blk in self.blocks:
            h = blk(h, c)
        return self.out(h)


class PreGraspDiffusion(nn.Module):
    """Normaliser + schedule + denoiser; ``loss`` (Eq. 14), ``sample`` (DDPM, Eq. 13) and ``sample_ddim``.

    All tensors are in SI units outside this module. BPS codes are normalised inside with one scalar
    mean/std over all basis points (``bps_norm``): per-point statistics from a few dozen training
    objects would blow up small differences on a new object.
    """

    def __init__(self, cfg: DiffusionConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg or DiffusionConfig()
        self.normalizer = Normalizer(self.cfg.x_dim, self.cfg.std_floor)
        self.bps_norm = Normalizer(self.cfg.bps_dim, self.cfg.std_floor, per_dim=False)
        self.schedule = NoiseSchedule(self.cfg.timesteps, self.cfg.schedule)
        self.net = PreGraspDenoiser(self.cfg)

    @property
    def device(self) -> torch.device:
        return self.schedule.betas.device

    def fit_normalizers(self, x: torch.Tensor, bps: torch.Tensor) -> None:
        self.normalizer.fit(x.to(self.device))
        self.bps_norm.fit(bps.to(self.device))

    def _check(self, bps: torch.Tensor, labels: torch.Tensor, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        bps = torch.as_tensor(bps, dtype=torch.float32, device=self.device)
        labels = torch.as_tensor(labels, dtype=torch.float32, device=self.device)
        if bps.ndim == 1:
            bps = bps.expand(n, -1)
        if labels.ndim == 1:
            labels = labels.expand(n, -1)
        if bps.shape != (n, self.cfg.bps_dim):
            raise DiffusionError(f"bps must be ({self.cfg.bps_dim},) or ({n},{self.cfg.bps_dim}), got {tuple(bps.shape)}")
        if labels.shape != (n, self.cfg.label_dim):
            raise DiffusionError(f"labels must be ({self.cfg.label_dim},) or ({n},{self.cfg.label_dim}), got {tuple(labels.shape)}")
        return self.bps_norm.normalize(bps), labels

    def loss(
        self,
        x0: torch.Tensor,
        bps: torch.Tensor,
        labels: torch.Tensor,
        generator: torch.Generator | None = None,
        obj_index: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Eq. 14: E ||eps - eps_theta(sqrt(abar) h0 + sqrt(1-abar) eps, t, M)||^2 on a batch (SI units in).

        ``bps``: (n,bps_dim) codes, or with ``obj_index`` (n,) a (K,bps_dim) table of distinct codes
        indexed per row (training: the object MLP then runs on K codes, not n rows)."""
        n = x0.shape[0]
        if obj_index is None:
            bps, labels = self._check(bps, labels, n)
        else:
            table = torch.as_tensor(bps, dtype=torch.float32, device=self.device)
            if table.ndim != 2 or table.shape[1] != self.cfg.bps_dim:
                raise DiffusionError(f"bps table must be (K,{self.cfg.bps_dim}), got {tuple(table.shape)}")
            if obj_index.shape != (n,):
                raise DiffusionError(f"obj_index must be ({n},), got {tuple(obj_index.shape)}")
            labels = torch.as_tensor(labels, dtype=torch.float32, device=self.device)
            if labels.shape != (n, self.cfg.label_dim):
                raise DiffusionError(f"labels must be ({n},{self.cfg.label_dim}), got {tuple(labels.shape)}")
            bps = self.bps_norm.normalize(table)
        z0 = self.normalizer.normalize(x0.to(self.device))
        t = torch.randint(0, self.cfg.timesteps, (n,), device=self.device, generator=generator)
        eps = torch.randn(z0.shape, device=self.device, generator=generator)
        if self.cfg.label_drop > 0:
            keep = (torch.rand(n, 1, device=self.device, generator=generator) >= self.cfg.label_drop).float()
            labels = labels * keep
        pred = self.net(self.schedule.q_sample(z0, t, eps), t, bps, labels, obj_index)
        return ((pred - eps) ** 2).sum(-1).mean()

    def _x0(self, z: torch.Tensor, t: torch.Tensor, eps: torch.Tensor) -> torch.Tensor:
        a = self.schedule.abar[t][:, None]
        x0 = (z - (1 - a).sqrt() * eps) / a.sqrt()
        return x0.clamp(-self.cfg.x0_clip, self.cfg.x0_clip)

    @torch.no_grad()
    def sample(self, bps: torch.Tensor, labels: torch.Tensor, n: int, generator: torch.Generator | None = None,
               temperature: float = 1.0) -> torch.Tensor:
        """Ancestral DDPM sampling (Eq. 13, Sigma = posterior variance): n vectors (n,29), SI units.

        ``temperature`` scales the starting noise and every injected noise draw (normalised units):
        1 is the model's distribution, below 1 concentrates the samples toward its modes, 0 is the
        noise-free chain (the same output for the same code and labels, whatever the generator)."""
        _check_temperature(temperature)
        bps, labels = self._check(bps, labels, n)
        s = self.schedule
        z = temperature * torch.randn(n, self.cfg.x_dim, device=self.device, generator=generator)
        for step in reversed(range(self.cfg.timesteps)):
            t = torch.full((n,), step, device=self.device, dtype=torch.long)
            x0 = self._x0(z, t, self.net(z, t, bps, labels))
            mean = s.post_c0[step] * x0 + s.post_ct[step] * z
            if step > 0:
                noise = torch.randn(z.shape, device=self.device, generator=generator)
                z = mean + temperature * s.post_var[step].sqrt() * noise
            else:
                z = mean
        return self.normalizer.denormalize(z)

    @torch.no_grad()
    def sample_ddim(
        self,
        bps: torch.Tensor,
        labels: torch.Tensor,
        n: int,
        steps: int = 10,
        eta: float = 0.0,
        generator: torch.Generator | None = None,
        temperature: float = 1.0,
    ) -> torch.Tensor:
        """DDIM (Song et al. 2021) over ``steps`` evenly spaced timesteps; eta=0 is deterministic given the noise.

        ``temperature`` scales the starting noise (and, with eta > 0, the injected noise), as in
        :meth:`sample`: 1 unchanged, 0 one output per code and labels."""
        if not 1 <= steps <= self.cfg.timesteps:
            raise DiffusionError(f"steps must be in 1..{self.cfg.timesteps}, got {steps}")
        _check_temperature(temperature)
        bps, labels = self._check(bps, labels, n)
        abar = self.schedule.abar
        ts = torch.linspace(self.cfg.timesteps - 1, 0, steps).round().long().tolist()
        z = temperature * torch.randn(n, self.cfg.x_dim, device=self.device, generator=generator)
        for i, step in enumerate(ts):
            t = torch.full((n,), step, device=self.device, dtype=torch.long)
            eps = self.net(z, t, bps, labels)
            x0 = self._x0(z, t, eps)
            # Re-derive eps from the clamped x0 so the update stays consistent with it.
            a = abar[step]
            eps = (z - a.sqrt() * x0) / (1 - a).sqrt()
            if i == len(ts) - 1:
                z = x0
                break
            a_prev = abar[ts[i + 1]]
            sigma = eta * ((1 - a_prev) / (1 - a) * (1 - a / a_prev)).clamp_min(0).sqrt()
            z = a_prev.sqrt() * x0 + (1 - a_prev - sigma**2).clamp_min(0).sqrt() * eps
            if eta > 0:
                z = z + temperature * sigma * torch.randn(z.shape, device=self.device, generator=generator)
        return self.normalizer.denormalize(z)


def _check_temperature(temperature: float) -> None:
    if not (temperature >= 0.0 and math.isfinite(temperature)):
        raise DiffusionError(f"sampling temperature must be finite and >= 0, got {temperature}")


# ----------------------------------------------------------------------------- checkpoints


def save_checkpoint(path: str | Path, model: PreGraspDiffusion, extra: dict | None = None) -> Path:
    """Save config (plain dict), weights and normaliser statistics; loadable with weights_only=True."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": "synmandex-human-prior-v1",
        "config": asdict(model.cfg),
        "layout": LAYOUT.describe(),
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "extra": extra or {},
    }
    return atomic_write(path, lambda fh: torch.save(payload, fh))


def load_checkpoint(path: str | Path, device: torch.device | str = "cpu") -> tuple[PreGraspDiffusion, dict]:
    """Load a checkpoint written by :func:`save_checkpoint` (``weights_only=True``); returns (model, extra)."""
    payload = torch.load(Path(path), map_location="cpu", weights_only=True)
    if payload.get("format") != "synmandex-human-prior-v1":
        raise DiffusionError(f"{path} is not a SynManDex-Human checkpoint")
    if payload["layout"] != LAYOUT.describe():
        raise DiffusionError(f"{path} was written for vector layout {payload['layout']}, this code uses {LAYOUT.describe()}")
    model = PreGraspDiffusion(DiffusionConfig(**payload["config"]))
    model.load_state_dict(payload["state_dict"])
    return model.to(device).eval(), payload.get("extra", {})
