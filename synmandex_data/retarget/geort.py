"""GeoRT-style learned retargeting g_psi: human keypoints -> robot joints (paper Eq. 2, App. B.2 Eq. 15-18).

The mapping is one small MLP per finger (GeoRT's design), from that human fingertip to the joints
of the matching robot finger. The fingertip is read in one of two input spaces (``input_frame``):

- ``"mcp"`` (default): the wrist-fixed fingertip convention of :mod:`.tipmetric` (the one
  dex-retargeting and a new user measure with): the human hand in its MCP wrist frame, rotated into
  the robot root frame, scaled by ``tip_scale`` and put on the robot wrist, i.e. the fingertip
  *target* in the robot root frame, divided by the robot palm length;
- ``"palm"``: canonical palm coordinates (wrist-relative, rotated into the palm landmark frame and
  divided by the human palm length, see :mod:`.frames`), the first version's input.

Robot keypoints in the losses are put in the same space. Each finger's joints are the actuated joints on the
chain from the robot's root to that fingertip keypoint, found from the spec. The output is squashed into the joint limits, ``q = lo + (hi - lo) sigmoid(h)``,
so every prediction is executable. It is trained with no paired data, only with geometric losses
evaluated through the robot's differentiable forward kinematics: the five of the paper and a
fingertip term:

- direction (Eq. 15): nudging one human fingertip by ``delta`` must move the robot fingertip the same
  way: ``1 - cos(dx^R, delta)`` with ``dx^R = x^R(g(X + delta)) - x^R(g(X))``;
- coverage (Eq. 16): the robot fingertips produced over a batch must cover the robot's reachable
  fingertip space (Chamfer distance to a point cloud sampled by FK over the joint limits);
- flatness (Eq. 17): second finite difference ``x^R(g(X+delta)) - 2 x^R(g(X)) + x^R(g(X-delta))``;
- pinch (Eq. 18): when a human thumb tip is within ``tau_H`` (m) of a fingertip, the robot pair is
  pulled within ``tau_R`` (m);
- self-collision: squared sphere penetration between non-adjacent links (:mod:`.selfcollision`);
- fingertip (``w_tip``): squared distance between the robot fingertip and the human fingertip in the
  input space (with ``input_frame="mcp"`` that is the fingertip target of :mod:`.tipmetric`).

Input-space units are palm lengths, so the loss weights do not depend on the hand's size; pinch
thresholds are metres (human hand before ``tip_scale``).

Training data: synthesized human hands (:mod:`.synmotion`: human-like coupled joints, the grasp
taxonomy's synergies, uniform samples, varied hand shapes) plus, optionally, real human motion
(e.g. ``../shared/data/human_hand_keypoints_mediapipe_right.npy``), of which only the training
frames of :func:`.tipmetric.heldout_split` are used by default (``real_frames="train"``), so the
held-out frames stay unseen for scoring. Everything takes the robot :class:`HandSpec`; nothing is
specific to the XHand.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from synmandex_envs import runtime
from synmandex_data.config import known_fields
from synmandex_envs.robots.kinematics import HandKinematics
from synmandex_envs.robots.spec import HandSpec

from .frames import FINGERTIPS, RobotPalmFrame, to_canonical
from .geort_losses import chamfer_distance, coverage_loss, direction_loss, flatness_loss, pinch_loss  # noqa: F401
from .motion import REAL_MOTION_ENV, REAL_MOTION_NAME, find_real_motion, load_motion, synthesize_human_motion  # noqa: F401
from .selfcollision import SelfCollisionModel
from .synmotion import SynthConfig, synthesize_training_hands
from .tipmetric import TipTargetMap, heldout_split

CHECKPOINT_VERSION = 2
INPUT_FRAMES = ("mcp", "palm")
REAL_FRAMES = ("train", "all", "none")


class GeoRTError(ValueError):
    """Bad input to the learned retargeter (shapes, mismatched spec or checkpoint)."""


@dataclass
class GeoRTConfig:
    """Hyper-parameters of g_psi and its training (units in brackets).

    ``fingertips``: the keypoints of the fingers (default the five tips): each finger's MLP reads that
    human keypoint and drives the joints of that robot finger's chain; the direction, coverage and
    flatness terms are taken on the same keypoints.
    ``delta_std``: std of the finite-difference nudges [canonical units: palm lengths; 0.05 ~ 5 mm].
    ``tau_h`` / ``tau_r``: pinch thresholds of Eq. 18 [m]. ``self_margin``: sphere inflation [m];
    ``self_batch``: how many of each batch the self-collision term sees (its cost grows with the
    square of the sphere count: ~80k sphere pairs per hand for the Shadow hand).
    ``real_fraction``: share of each batch drawn from real motion when it is given; ``real_frames``:
    which real frames train (``"train"``: the training part of :func:`.tipmetric.heldout_split`,
    ``"all"``, ``"none"``). ``input_frame`` / ``tip_scale``: the input space (module docstring);
    ``w_tip``: weight of the fingertip term; ``synth``: :class:`.synmotion.SynthConfig` fields.
    ``num_threads``: torch intra-op threads during :meth:`GeoRTRetargeter.fit` (0: leave as is). The
    many small FK ops run several times faster on one thread than on a shared multi-core CPU.
    """

    fingertips: tuple[int, ...] = FINGERTIPS
    hidden: tuple[int, ...] = (128, 128)
    steps: int = 1600
    batch_size: int = 128
    lr: float = 3e-3
    delta_std: float = 0.05
    eps: float = 1e-6
    input_frame: str = "mcp"
    tip_scale: float = 1.2
    w_tip: float = 200.0
    w_dir: float = 1.0
    w_cov: float = 20.0
    w_flat: float = 100.0
    w_pinch: float = 20000.0
    w_self: float = 2000.0
    tau_h: float = 0.03
    tau_r: float = 0.03
    self_margin: float = 0.0
    self_batch: int = 32
    n_synthetic: int = 20000
    synth: dict = dataclasses.field(default_factory=dict)
    real_fraction: float = 0.5
    real_frames: str = "train"
    n_reachable: int = 4096
    chamfer_points: int = 1024
    num_threads: int = 1
    seed: int = 0

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict | None) -> "GeoRTConfig":
        d = known_fields(cls, d, GeoRTError, "GeoRT config keys")
        for k in ("fingertips", "hidden"):
            if k in d:
                d[k] = tuple(int(v) for v in d[k])
        return cls(**d)

    def __post_init__(self) -> None:
        if self.input_frame not in INPUT_FRAMES:
            raise GeoRTError(f"input_frame must be one of {INPUT_FRAMES}, got {self.input_frame!r}")
        if self.real_frames not in REAL_FRAMES:
            raise GeoRTError(f"real_frames must be one of {REAL_FRAMES}, got {self.real_frames!r}")
        SynthConfig.from_dict(self.synth)  # checks its keys


# ----------------------------------------------------------------------------- network


def finger_joint_groups(spec: HandSpec, fingertips: tuple[int, ...], free: np.ndarray) -> list[list[int]]:
    """Per fingertip keypoint, the indices of the actuated joints on its chain to the root (only
    ``free`` ones, i.e. not pinned). A joint on several chains goes to the first finger that has it."""
    link_of = {k.human_index: k.link for k in spec.keypoints}
    parent_joint = {j.child: j for j in spec.joints}
    names = spec.actuated_joint_names
    taken: set[int] = set()
    groups = []
    for tip in fingertips:
        chain, link = [], link_of[tip]
        while link in parent_joint:
            j = parent_joint[link]
            if j.type != "fixed":
                chain.append(names.index(j.name))
            link = j.parent
        group = [i for i in sorted(chain) if free[i] and i not in taken]
        taken.update(group)
        groups.append(group)
    return groups


class GeoRTNet(nn.Module):
    """One small MLP per finger, batched (GeoRT's per-finger design): finger ``f``'s canonical human
    fingertip (3,) -> the joints of that robot finger's chain, squashed into ``[lower, upper]``.
    Joints on no finger chain (or pinned) stay at ``init_q``."""

    def __init__(self, groups: list[list[int]], lower: torch.Tensor, upper: torch.Tensor, hidden: tuple[int, ...],
                 init_q: torch.Tensor):
        super().__init__()
        n_f = len(groups)
        width_out = max(1, max(len(g) for g in groups))
        dims = [3, *hidden, width_out]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for a, b in zip(dims[:-1], dims[1:]):
            w = torch.empty(n_f, a, b)
            for f in range(n_f):  # default nn.Linear-style init, per finger
                nn.init.kaiming_uniform_(w[f].T, a=5 ** 0.5)
            bound = 1.0 / a ** 0.5
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.empty(n_f, 1, b).uniform_(-bound, bound)))
        # Flat (finger, slot) index of every joint driven by a finger net; -1 for the others.
        slot = torch.full((lower.numel(),), -1, dtype=torch.long)
        for f, g in enumerate(groups):
            for k, j in enumerate(g):
                slot[j] = f * width_out + k
        self.register_buffer("slot", slot)
        self.register_buffer("lower", lower.clone())
        self.register_buffer("upper", upper.clone())
        frac = ((init_q - lower) / (upper - lower).clamp_min(1e-9)).clamp(0.05, 0.95)
        self.register_buffer("rest_logit", torch.logit(frac))
        with torch.no_grad():
            # Start at init_q (the open pose) so early steps do not sit in saturated sigmoid tails.
            self.weights[-1].mul_(0.1)
            head = self.biases[-1].reshape(-1)
            driven = slot >= 0
            head[slot[driven]] = self.rest_logit[driven]

    def forward(self, tips: torch.Tensor) -> torch.Tensor:
        """(B, F, 3) canonical fingertips -> (B, n) joints."""
        h = tips.transpose(0, 1)  # (F, B, 3)
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = torch.baddbmm(b, h, w)
            if i < len(self.weights) - 1:
                h = torch.nn.functional.silu(h)
        flat = h.transpose(0, 1).reshape(tips.shape[0], -1)
        driven = self.slot >= 0
        logits = torch.where(driven, flat[:, self.slot.clamp_min(0)], self.rest_logit)
        return self.lower + (self.upper - self.lower) * torch.sigmoid(logits)


def training_frames(real_motion: np.ndarray | torch.Tensor | None, which: str) -> np.ndarray | None:
    """The frames of a (T, 21, 3) real motion that train g_psi: ``"train"`` the training part of
    :func:`.tipmetric.heldout_split`, ``"all"`` every frame, ``"none"`` none (returns None)."""
    if which not in REAL_FRAMES:
        raise GeoRTError(f"real_frames must be one of {REAL_FRAMES}, got {which!r}")
    if real_motion is None or which == "none" or not len(real_motion):
        return None
    arr = np.asarray(real_motion, dtype=np.float32)
    return arr if which == "all" else arr[heldout_split(len(arr))[0]]


# ----------------------------------------------------------------------------- the retargeter


class GeoRTRetargeter:
    """A trained (or freshly initialised) g_psi for one robot hand spec.

    ``joints(human_kp)`` maps (B, 21, 3) human keypoints (m, any frame; same side as the spec) to
    (B, n) joint vectors within the spec's limits.
    """

    def __init__(self, spec: HandSpec, cfg: GeoRTConfig | None = None, device: str | torch.device = "cpu",
                 kin: HandKinematics | None = None):
        self.spec = spec
        self.cfg = cfg or GeoRTConfig()
        self.device = torch.device(device)
        self.kin = kin or HandKinematics(spec, self.device)
        self.palm = RobotPalmFrame.from_kinematics(self.kin)
        self.tipmap = TipTargetMap.for_robot(self.kin, self.cfg.tip_scale)
        q_open = self.palm.clamp(torch.as_tensor(spec.open_pose_vector(), dtype=self.kin.dtype, device=self.device))
        free = (self.palm.upper > self.palm.lower).cpu().numpy()
        self.groups = finger_joint_groups(spec, self.cfg.fingertips, free)
        with torch.random.fork_rng(devices=[]):  # seeded init without touching the caller's RNG state
            torch.manual_seed(self.cfg.seed)
            self.net = GeoRTNet(self.groups, self.palm.lower.cpu(), self.palm.upper.cpu(), self.cfg.hidden,
                                init_q=q_open.cpu()).to(self.device)
        self.history: list[dict] = []

    @property
    def side(self) -> str:
        return self.spec.side or "right"

    # -------------------------------------------------------------- inference
    def human_inputs(self, human_kp: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, 21, 3) human keypoints (m, any frame) -> ``(inputs (B, 21, 3) in the input space,
        human keypoints (B, 21, 3) m in a wrist-relative frame)`` (see the module docstring)."""
        kp = human_kp.to(self.device, self.kin.dtype)
        if self.cfg.input_frame == "palm":
            can, _, _, scale = to_canonical(kp)
            return can, can * scale[:, None, None]
        tgt = self.tipmap.targets(kp)
        return self.robot_inputs(tgt), (tgt - self.tipmap.origin) / self.tipmap.scale

    def robot_inputs(self, pts_root: torch.Tensor) -> torch.Tensor:
        """(..., 3) robot root-frame points (m) -> the input space (palm lengths)."""
        if self.cfg.input_frame == "palm":
            return self.palm.root_to_canonical(pts_root)
        return (pts_root - self.tipmap.origin) / self.palm.scale

    def joints_from_inputs(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 21, 3) human keypoints in the input space -> (B, n) joints (differentiable)."""
        return self.net(x.to(self.device, self.kin.dtype)[:, list(self.cfg.fingertips)])

    def joints(self, human_kp: torch.Tensor | np.ndarray) -> torch.Tensor:
        """(B, 21, 3) human keypoints (m, any frame) -> (B, n) joints (rad), no grad."""
        kp = torch.as_tensor(human_kp, dtype=self.kin.dtype, device=self.device)
        if kp.ndim != 3 or kp.shape[1:] != (21, 3):
            raise GeoRTError(f"human keypoints must be (B, 21, 3), got {tuple(kp.shape)}")
        with torch.no_grad():
            return self.joints_from_inputs(self.human_inputs(kp)[0])

    # -------------------------------------------------------------- training
    def reachable_clouds(self, n: int, seed: int) -> torch.Tensor:
        """(K, n, 3) canonical robot keypoints for ``fingertips`` from FK at uniform joint samples."""
        gen = torch.Generator(device="cpu").manual_seed(seed)
        u = torch.rand(n, self.kin.num_dofs, generator=gen).to(self.device, self.kin.dtype)
        q = self.palm.lower + (self.palm.upper - self.palm.lower) * u
        with torch.no_grad():
            can = self.robot_inputs(self.kin.keypoints(q))
        return can[:, list(self.cfg.fingertips)].transpose(0, 1).contiguous()

    def losses(self, can: torch.Tensor, human_m: torch.Tensor, clouds: torch.Tensor,
               selfcol: SelfCollisionModel, gen: torch.Generator) -> dict[str, torch.Tensor]:
        """The five terms of Eq. 2 and the fingertip term on a batch of human keypoints in the input
        space ``can`` (B, 21, 3), with the same hands in metres ``human_m`` (B, 21, 3) for the pinch
        term. Returns the unweighted terms and the weighted ``total``."""
        cfg = self.cfg
        b = can.shape[0]
        kk = list(cfg.fingertips)
        k = len(kk)
        delta = cfg.delta_std * torch.randn(b, k, 3, generator=gen).to(can)
        # Perturb one loss keypoint at a time: rows (B*K) of X +/- delta_i.
        idx = torch.tensor(kk, device=can.device)
        plus = can[:, None].repeat(1, k, 1, 1)
        minus = plus.clone()
        ar = torch.arange(k, device=can.device)
        plus[:, ar, idx] += delta
        minus[:, ar, idx] -= delta
        batch = torch.cat([can, plus.reshape(b * k, 21, 3), minus.reshape(b * k, 21, 3)])
        q = self.joints_from_inputs(batch)
        kp_root = self.kin.keypoints(q)
        kp_can = self.robot_inputs(kp_root)
        x0 = kp_can[:b][:, kk]
        # x_i^R at the nudged inputs, for the nudged keypoint i only.
        xp = kp_can[b:b + b * k].reshape(b, k, 21, 3)[:, ar, idx]
        xm = kp_can[b + b * k:].reshape(b, k, 21, 3)[:, ar, idx]
        q0 = q[:b]
        terms = {
            "dir": direction_loss(xp - x0, delta, cfg.eps),
            "cov": coverage_loss(x0, clouds),
            "flat": flatness_loss(xp, x0, xm),
            "pinch": pinch_loss(human_m, kp_root[:b], cfg.tau_h, cfg.tau_r),
            "self": selfcol.loss(q0[: cfg.self_batch]).mean() / self.palm.scale ** 2,
            "tip": (x0 - can[:, kk]).square().sum(-1).sum(-1).mean(),
        }
        terms["total"] = (cfg.w_dir * terms["dir"] + cfg.w_cov * terms["cov"] + cfg.w_flat * terms["flat"]
                          + cfg.w_pinch * terms["pinch"] + cfg.w_self * terms["self"] + cfg.w_tip * terms["tip"])
        return terms

    def fit(self, real_motion: np.ndarray | torch.Tensor | None = None, steps: int | None = None,
            log_every: int = 0) -> list[dict]:
        """Train g_psi on real motion (T, 21, 3) m (same side as the spec; may be None) plus
        synthesized motion. Returns the loss history (one dict every ``log_every`` steps and at the end)."""
        cfg = self.cfg
        old_threads = torch.get_num_threads()
        if cfg.num_threads:
            torch.set_num_threads(cfg.num_threads)
        try:
            return self._fit(real_motion, cfg.steps if steps is None else steps, log_every)
        finally:
            torch.set_num_threads(old_threads)

    def _fit(self, real_motion, steps: int, log_every: int) -> list[dict]:
        cfg = self.cfg
        gen = torch.Generator(device="cpu").manual_seed(cfg.seed)
        syn = synthesize_training_hands(cfg.n_synthetic, SynthConfig.from_dict(cfg.synth), self.side, cfg.seed,
                                        self.device)
        syn_can, syn_m = self.human_inputs(syn)
        real_can = real_m = None
        real = training_frames(real_motion, cfg.real_frames)
        if real is not None:
            real_can, real_m = self.human_inputs(torch.as_tensor(real, device=self.device))
        clouds_all = self.reachable_clouds(cfg.n_reachable, cfg.seed + 1)
        selfcol = SelfCollisionModel(self.kin, cfg.self_margin)
        opt = torch.optim.Adam(self.net.parameters(), lr=cfg.lr)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max(steps, 1), eta_min=cfg.lr * 0.05)
        n_real = 0 if real_can is None else int(round(cfg.batch_size * cfg.real_fraction))
        n_syn = cfg.batch_size - n_real
        t0 = time.perf_counter()
        history: list[dict] = []
        for step in range(steps):
            parts, scales = [], []
            i_syn = torch.randint(len(syn_can), (n_syn,), generator=gen).to(self.device)
            parts.append(syn_can[i_syn])
            scales.append(syn_m[i_syn])
            if n_real:
                i_real = torch.randint(len(real_can), (n_real,), generator=gen).to(self.device)
                parts.append(real_can[i_real])
                scales.append(real_m[i_real])
            can, human_m = torch.cat(parts), torch.cat(scales)
            sub = torch.randint(clouds_all.shape[1], (cfg.chamfer_points,), generator=gen).to(self.device)
            terms = self.losses(can, human_m, clouds_all[:, sub], selfcol, gen)
            opt.zero_grad(set_to_none=True)
            terms["total"].backward()
            opt.step()
            sched.step()
            if (log_every and step % log_every == 0) or step == steps - 1:
                rec = {k: float(v.detach()) for k, v in terms.items()}
                rec.update(step=step, seconds=time.perf_counter() - t0)
                history.append(rec)
        self.history += history
        return history

    # -------------------------------------------------------------- checkpoints
    def state(self) -> dict:
        """A checkpoint dict of tensors and plain Python values (loadable with ``weights_only=True``)."""
        return {
            "version": CHECKPOINT_VERSION,
            "spec_name": self.spec.name,
            "joint_names": list(self.spec.actuated_joint_names),
            "config": self.cfg.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in self.net.state_dict().items()},
            "history": [dict(h) for h in self.history],
        }

    def save(self, path: str | Path) -> Path:
        """Write the checkpoint atomically (temp file + rename)."""
        state = self.state()
        return runtime.atomic_write(path, lambda fh: torch.save(state, fh))

    @classmethod
    def load(cls, path: str | Path, spec: HandSpec, device: str | torch.device = "cpu",
             kin: HandKinematics | None = None) -> "GeoRTRetargeter":
        """Load a checkpoint written by :meth:`save` for ``spec`` (joint names must match)."""
        ckpt = torch.load(Path(path), map_location="cpu", weights_only=True)
        if ckpt.get("version") != CHECKPOINT_VERSION:
            raise GeoRTError(f"{path}: checkpoint version {ckpt.get('version')} != {CHECKPOINT_VERSION}")
        if list(ckpt["joint_names"]) != list(spec.actuated_joint_names):
            raise GeoRTError(f"{path}: checkpoint is for {ckpt['spec_name']!r} with joints {ckpt['joint_names']}, "
                             f"not for spec {spec.name!r}")
        out = cls(spec, GeoRTConfig.from_dict(ckpt["config"]), device, kin)
        out.net.load_state_dict(ckpt["state_dict"])
        out.history = list(ckpt.get("history", []))
        return out


def cache_key(spec: HandSpec, cfg: GeoRTConfig, real_motion: np.ndarray | None) -> str:
    """Hash of everything a trained g_psi depends on (spec, config, training data)."""
    h = hashlib.sha256()
    h.update(spec.to_yaml().encode())
    h.update(json.dumps(cfg.to_dict(), sort_keys=True).encode())
    h.update(b"none" if real_motion is None else np.ascontiguousarray(real_motion, dtype=np.float32).tobytes())
    return h.hexdigest()[:16]


def default_cache_dir() -> Path:
    """``$SYNMANDEX_CACHE_DIR/retarget`` or ``<repo>/.cache/synmandex/retarget``."""
    return runtime.cache_dir() / "retarget"


def load_or_train(spec: HandSpec, cfg: GeoRTConfig | None = None, real_motion: np.ndarray | None | str = "auto",
                  cache_dir: str | Path | None = None, device: str | torch.device = "cpu",
                  kin: HandKinematics | None = None) -> GeoRTRetargeter:
    """A trained g_psi for ``spec``: loaded from the cache when one with the same key exists, else
    trained and cached. ``real_motion="auto"`` reads :func:`find_real_motion` (mirrored for a left
    spec); ``None`` trains on synthesized motion only."""
    cfg = cfg or GeoRTConfig()
    side = spec.side or "right"
    if isinstance(real_motion, str) and real_motion == "auto":
        path = find_real_motion()
        real_motion = None if path is None else load_motion(path, side=side)
    path = Path(cache_dir or default_cache_dir()) / f"geort_{spec.name}_{cache_key(spec, cfg, real_motion)}.pt"
    if path.is_file():
        return GeoRTRetargeter.load(path, spec, device, kin)
    model = GeoRTRetargeter(spec, cfg, device, kin)
    model.fit(real_motion)
    model.save(path)
    return model
