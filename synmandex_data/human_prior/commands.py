"""CLI commands of SynManDex-Human: ``train-prior``, ``sample-prior``, ``eval-prior`` (the corpus command lives in :mod:`.corpus`).

Each takes the composed Hydra/OmegaConf config of ``configs/data/<command>.yaml``; they are registered
in :mod:`synmandex_data` (``python -m synmandex_data train-prior corpus=...``). Objects are manifest ids,
or entries of a mesh folder when the config's ``object_dir`` is set
(:func:`synmandex_envs.objects.source.load_object`).

Per-object library function: :func:`sample_object` (a loaded :class:`HumanPrior` + an ``ObjectAsset``
-> HumanPreGrasp records). ``sample-prior`` runs it over the selected objects with
:func:`synmandex_data.runner.run_objects` and writes one ``<out_dir>/<object_id>.npz`` per object
(a corpus-style folder that ``retarget records=<out_dir>`` and :func:`.corpus.load_corpus` read).

Frames (:mod:`.frames`): ``train-prior frame=table`` trains in the table (rest) frame with
``yaw_augment`` yaw copies per object; the checkpoint stores its frame, and :func:`load_prior` /
:func:`sample_object` honour it (object-frame codes and samples for ``object`` and for older
checkpoints; the rested mesh's code and samples carried back to the object frame for ``table``),
so ``sample-prior``, ``generate`` and ``benchmarks/seed_quality.py`` need no setting for it.
"""
from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from synmandex_data.config import known_fields, plain

from .bps import BPSEncoder
from .diffusion import DiffusionConfig, PreGraspDiffusion, draw_labels, load_checkpoint, vectors_to_records
from .frames import TABLE_Z, check_frame, inverse, table_from_object, transform_mesh, transform_records, \
    transform_vectors, yaw
from .records import HumanPreGrasp, load_records
from .train import TrainConfig, train_from_records

__all__ = ["train_prior", "sample_prior", "eval_prior", "SampleConfig", "HumanPrior", "load_prior", "cached_prior",
           "sample_object", "SampleJob", "keypoint_heights", "above_table", "table_training_set", "FRAME_TURNS",
           "TABLE_YAWS"]


class PriorCommandError(ValueError):
    """Bad sample-prior settings (unknown keys)."""


def _load(path) -> list:
    """Records from a corpus directory (per-object npz of :mod:`.corpus`) or one records npz."""
    path = Path(path)
    if path.is_dir():
        from .corpus import load_corpus

        return load_corpus(path)
    return load_records(path)


def _bps_encoder(bps: dict | None) -> BPSEncoder:
    b = dict(bps or {})
    return BPSEncoder(n_points=int(b.get("n_points", 1024)), radius=float(b.get("radius", 0.2)),
                      seed=int(b.get("seed", 0)))


def _asset(object_id: str, object_dir: str | None):
    from synmandex_envs.objects.source import load_object

    return load_object(object_id, object_dir)


def train_prior(cfg) -> None:
    """Train SynManDex-Human on a corpus npz; writes the checkpoint."""
    from synmandex_data.runner import set_threads

    c = plain(cfg)
    # One thread by default (config ``threads``): the MLP is small, and torch's default of one thread
    # per core fights the other jobs on a shared box.
    set_threads(c.get("threads", 1))
    recs = _load(c["corpus"])
    enc = _bps_encoder(c.get("bps"))
    frame = check_frame(str(c.get("frame") or "object"))
    tcfg = TrainConfig(**dict(c.get("train") or {}))
    ids = sorted({r.object_id for r in recs})
    assets = {oid: _asset(oid, c.get("object_dir")) for oid in ids}
    if frame == "object":
        rows, codes, keys = recs, {oid: enc.encode(a) for oid, a in assets.items()}, None
        extra = {"frame": "object"}
    else:
        n_yaw = int(c.get("yaw_augment", 8))
        rows, codes, keys = table_training_set(recs, assets, enc, n_yaw, tcfg.seed)
        extra = {"frame": "table", "table_z": TABLE_Z, "yaw_augment": n_yaw, "n_records": len(recs), "object_ids": ids}
    dcfg = DiffusionConfig(bps_dim=enc.n_points, **dict(c.get("model") or {}))
    res = train_from_records(rows, codes, c["checkpoint"], dcfg, tcfg, device=c.get("device", "cpu"), log=print,
                             code_keys=keys, extra=extra)
    print(f"trained on {len(recs)} records / {len(ids)} objects ({frame} frame, {len(rows)} rows / {len(codes)} "
          f"codes) in {res.seconds:.0f}s; loss {res.losses[0]:.3f} -> {res.losses[-1]:.3f}; checkpoint {c['checkpoint']}")


def table_training_set(records: list[HumanPreGrasp], assets: dict, encoder: BPSEncoder, n_yaw: int,
                       seed: int) -> tuple[list[HumanPreGrasp], dict[str, np.ndarray], list[str]]:
    """Records (object frame) carried into the table frame of their object, ``n_yaw`` copies per
    object turned about the table's up axis (n_yaw = 1: yaw 0 only; more: evenly spaced from a
    random offset per object, ``seed``), with the BPS code of the object so placed.

    Returns (rows, codes by key ``<object_id>@yaw<k>``, each row's key)."""
    if n_yaw < 1:
        raise PriorCommandError(f"yaw_augment must be >= 1, got {n_yaw}")
    rng = np.random.default_rng(seed)
    by_obj: dict[str, list[HumanPreGrasp]] = {}
    for r in records:
        by_obj.setdefault(r.object_id, []).append(r)
    rows, codes, keys = [], {}, []
    for oid in sorted(by_obj):
        base = table_from_object(assets[oid])
        offset = rng.uniform(0, 2 * np.pi) if n_yaw > 1 else 0.0
        for k in range(n_yaw):
            T = yaw(offset + 2 * np.pi * k / n_yaw) @ base
            key = f"{oid}@yaw{k}"
            codes[key] = encoder.encode(transform_mesh(assets[oid].mesh, T), object_id=key)
            rows += transform_records(by_obj[oid], T)
            keys += [key] * len(by_obj[oid])
    return rows, codes, keys


# ----------------------------------------------------------------------------------------- sampling
@dataclass
class SampleConfig:
    """Sampling of one object: ``n`` pre-grasps, ``ddim_steps`` (0: full ancestral DDPM), and the
    labels to condition on (None: drawn from the checkpoint's training mix). ``temperature``
    scales the sampler's noise (starting and injected; :meth:`PreGraspDiffusion.sample`): 1 is the
    model's distribution, lower values pull the samples toward its modes, 0 is noise-free."""

    n: int = 32
    ddim_steps: int = 20
    side: str | None = None
    grasp_type: str | None = None
    hand_role: str | None = None
    # The prior sees the object (BPS, object frame), not the table: on a held-out object resting in
    # another orientation some samples put the hand under the table (seed_quality.py: all of
    # handlebar_011's, a fifth over 8 objects). ``oversample`` x n are drawn and the first n whose
    # keypoints all stay ``table_clearance`` m above the table at the asset's rest pose are kept
    # (draw order), topped up by the highest others. oversample=1 keeps every draw.
    oversample: int = 8
    table_clearance: float = 0.008
    # An object-frame prior's proposals are tied to the object frame, and a held-out object's frame
    # can put them all under the table (handlebar_011's up axis is opposite to every training
    # handlebar's). ``frames`` > 1 splits the draws over the object turned by the first ``frames``
    # of FRAME_TURNS (BPS of the turned mesh, samples turned back: exact grasps of the same
    # object), so the table filter can keep proposals on the free side. A table-frame prior turns
    # the rested object about the table's up axis instead (TABLE_YAWS): the table stays under it.
    frames: int = 4
    temperature: float = 1.0

    def __post_init__(self):
        from .diffusion import DiffusionError, labels_for

        try:  # a label the prior has no slot for fails here, before any object is sampled
            labels_for(self.side, self.grasp_type, self.hand_role)
        except DiffusionError as err:
            raise PriorCommandError(f"sample-prior side / grasp_type / hand_role: {err}") from err

    @classmethod
    def from_dict(cls, d: dict | None) -> "SampleConfig":
        return cls(**known_fields(cls, d, PriorCommandError, "sample-prior keys"))


@dataclass
class HumanPrior:
    """A loaded SynManDex-Human checkpoint with its BPS encoder (``label_combos``: the training
    mix of [side, type, role, count] rows the unspecified labels are drawn from; ``frame``: the
    frame it was trained in, :mod:`.frames`, with ``table_z`` the table height of a table frame)."""

    model: PreGraspDiffusion
    encoder: BPSEncoder
    label_combos: list = field(default_factory=list)
    frame: str = "object"
    table_z: float = TABLE_Z

    def frame_turns(self, asset, k: int) -> list[np.ndarray]:
        """The first ``k`` 4x4 transforms (object frame -> the frame the prior is asked in) of
        ``asset``: FRAME_TURNS for an object-frame prior, TABLE_YAWS after the rest pose for a
        table-frame one."""
        if self.frame == "object":
            return [_homogeneous(t) for t in FRAME_TURNS[:k]]
        base = table_from_object(asset, self.table_z)
        return [yaw(a) @ base for a in TABLE_YAWS[:k]]


def load_prior(checkpoint: str | Path, bps: dict | None = None, device: str | torch.device = "cpu") -> HumanPrior:
    """Load ``checkpoint`` on ``device``; ``bps``: ``{n_points, radius, seed}`` of the encoder it was
    trained with. The frame comes from the checkpoint (checkpoints without one: ``object``)."""
    model, extra = load_checkpoint(checkpoint, device=device)
    return HumanPrior(model, _bps_encoder(bps), list(extra.get("label_combos", [])),
                      check_frame(str(extra.get("frame", "object"))), float(extra.get("table_z", TABLE_Z)))


@functools.lru_cache(maxsize=2)
def _cached_prior(checkpoint: str, bps_json: str, device: str) -> HumanPrior:
    return load_prior(checkpoint, json.loads(bps_json), device)


def cached_prior(checkpoint: str | Path, bps: dict | None = None, device: str | torch.device = "cpu") -> HumanPrior:
    """:func:`load_prior`, once per process for each (checkpoint, bps, device): per-object jobs reuse it."""
    return _cached_prior(str(checkpoint), json.dumps(dict(bps or {}), sort_keys=True), str(device))


def sample_object(prior: HumanPrior, asset, cfg: SampleConfig, seed: int) -> list[HumanPreGrasp]:
    """``cfg.n`` human pre-grasps (object frame, source ``diffusion``) for ``asset`` (an ObjectAsset).

    ``seed`` seeds both the label draw and the diffusion noise, so an object's samples depend only
    on (checkpoint, asset, cfg, seed); the command passes ``object_seed(seed, object_id)``."""
    gen = torch.Generator(device=prior.model.device).manual_seed(int(seed))
    rng = np.random.default_rng(int(seed))
    n = int(cfg.n)
    m = n * max(1, int(cfg.oversample))
    # Unspecified side / type / role: drawn from the training mix, so every record has real labels.
    lab = draw_labels(prior.label_combos, m, rng, cfg.side, cfg.grasp_type, cfg.hand_role)
    k = max(1, min(int(cfg.frames), len(FRAME_TURNS), m))
    chunks = np.array_split(np.arange(m), k)  # frame j proposes draws chunks[j]; frame 0 is the object as is
    turns = prior.frame_turns(asset, k)
    h = np.concatenate([_sample_turned(prior, asset, turns[j], lab[idx], cfg, gen) for j, idx in enumerate(chunks)])
    records = vectors_to_records(h, lab, object_id=asset.object_id)
    return records if m == n else above_table(records, asset, n, float(cfg.table_clearance))


# Rotations (object frame, about the object-frame origin) an object-frame prior is also asked
# about: identity, then a half turn about z, x and y.
FRAME_TURNS = tuple(np.diag(d).astype(np.float64) for d in ([1, 1, 1], [-1, -1, 1], [1, -1, -1], [-1, 1, -1]))
# Yaws (rad, about the table's up axis) a table-frame prior is asked about: the rest pose, then
# turned half, a quarter and three quarters.
TABLE_YAWS = (0.0, np.pi, 0.5 * np.pi, 1.5 * np.pi)


def _homogeneous(turn: np.ndarray) -> np.ndarray:
    """A 3x3 rotation or a 4x4 transform as a 4x4 transform."""
    turn = np.asarray(turn, dtype=np.float64)
    if turn.shape == (4, 4):
        return turn
    T = np.eye(4)
    T[:3, :3] = turn
    return T


def _sample_turned(prior: HumanPrior, asset, turn: np.ndarray, lab: np.ndarray, cfg: SampleConfig,
                   gen: torch.Generator) -> np.ndarray:
    """Pre-grasp vectors (len(lab), 29) for ``asset`` (object frame), proposed by the prior for the
    object carried by ``turn`` (3x3 rotation or 4x4 transform, object frame -> the frame asked in)
    and carried back by its inverse: wrist position as a point, both 6D rotation columns as directions."""
    T = _homogeneous(turn)
    if np.allclose(T, np.eye(4)):
        code = prior.encoder.encode(asset)
    else:
        code = prior.encoder.encode(transform_mesh(asset.mesh, T), object_id=f"{asset.object_id}-turn")
    code_t = torch.as_tensor(code)
    lab_t = torch.as_tensor(lab)
    if int(cfg.ddim_steps) > 0:
        h = prior.model.sample_ddim(code_t, lab_t, len(lab), steps=int(cfg.ddim_steps), generator=gen,
                                    temperature=float(cfg.temperature))
    else:
        h = prior.model.sample(code_t, lab_t, len(lab), generator=gen, temperature=float(cfg.temperature))
    return transform_vectors(h.cpu().numpy().astype(np.float64), inverse(T)).astype(np.float32)


def keypoint_heights(records: list[HumanPreGrasp], asset) -> np.ndarray:
    """(N,) lowest keypoint height (m) above the table, the asset resting at its rest pose; +inf
    for an asset without one."""
    rest = getattr(asset, "rest_pose", None)
    if rest is None:
        return np.full(len(records), np.inf)
    row = np.asarray(rest.matrix(), dtype=float)[2]  # z row of table-from-object
    kp = np.stack([np.asarray(r.keypoints, dtype=float) for r in records])  # (N, 21, 3) object frame
    return (kp @ row[:3] + row[3]).min(1)


def above_table(records: list[HumanPreGrasp], asset, n: int, clearance: float) -> list[HumanPreGrasp]:
    """The first ``n`` records (draw order) whose keypoints clear the table by ``clearance`` m,
    topped up by the highest of the others when fewer clear it."""
    low = keypoint_heights(records, asset)
    ok = np.flatnonzero(low >= clearance)
    rest = np.flatnonzero(low < clearance)
    order = np.concatenate([ok, rest[np.argsort(-low[rest], kind="stable")]])[:n]
    return [records[i] for i in order]


@dataclass
class SampleJob:
    """sample-prior's per-object job (picklable): samples -> ``<out_dir>/<object_id>.npz``; returns the count."""

    checkpoint: str
    bps: dict
    cfg: SampleConfig
    out_dir: str
    device: str = "cpu"

    def __call__(self, ref: Any, seed: int) -> int:
        from .records import save_records

        prior = cached_prior(self.checkpoint, self.bps, self.device)
        records = sample_object(prior, ref.load(), self.cfg, seed)
        save_records(Path(self.out_dir) / f"{ref.object_id}.npz", records)
        return len(records)


def sample_prior(cfg) -> dict:
    """Sample pre-grasps for the selected objects from a checkpoint; one records npz per object in
    ``out_dir`` plus ``summary.json`` (counts, objects skipped and why). Returns the summary.
    ``n x seed_oversample`` records are written per object (config ``seed_oversample``, default 1)."""
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects, write_json

    c = plain(cfg)
    scfg = SampleConfig.from_dict({k: c.get(k) for k in SampleConfig.__dataclass_fields__ if k in c})
    # Robot seed filter headroom: n x seed_oversample records per object; `retarget` writes their seeds
    # passing first (retarget.seed_filter) and `refine init=seeds n_seeds=n` reads the first n.
    scfg.n = int(scfg.n) * int(c.get("seed_oversample", 1) or 1)
    out = Path(c["out_dir"])
    device = str(c.get("device", "cpu"))
    cached_prior(c["checkpoint"], c.get("bps"), device)  # a bad checkpoint fails here, before any worker
    refs, skipped = ObjectSelection.from_config(c).resolve()
    job = SampleJob(str(c["checkpoint"]), dict(c.get("bps") or {}), scfg, str(out), device)
    report = run_objects(job, refs, RunConfig.from_config(c), is_done=FilesDone(str(out), (".npz",)),
                         skipped=skipped, desc="sample-prior")
    summary = {"samples": sum(report.results.values()), "objects": len(report.results), "run": report.to_dict()}
    write_json(out / "summary.json", summary, indent=1)
    print(f"{summary['samples']} samples for {summary['objects']} objects -> {out} "
          f"({len(report.done_before)} done before, {len(report.skipped)} skipped)")
    return summary


def eval_prior(cfg) -> None:
    """Held-out comparison of the prior with the nearest-neighbour-from-corpus baseline (prints JSON)."""
    from .evaluate import evaluate_heldout

    c = plain(cfg)
    prior = load_prior(c["checkpoint"], c.get("bps"), device=c.get("device", "cpu"))
    train = _load(c["corpus"])
    ref = _load(c["reference"])
    enc = prior.encoder
    object_dir = c.get("object_dir")
    ids = sorted({r.object_id for r in train} | {r.object_id for r in ref})
    codes = {i: enc.encode(_asset(i, object_dir)) for i in ids}
    ref_ids = sorted({r.object_id for r in ref})
    meshes = {i: _asset(i, object_dir).mesh for i in ref_ids}
    frames = None
    if prior.frame != "object":  # the prior's condition: the rested mesh (yaw 0); samples carried back
        frames = {}
        for i in ref_ids:
            a = _asset(i, object_dir)
            T = prior.frame_turns(a, 1)[0]
            frames[i] = (enc.encode(transform_mesh(a.mesh, T), object_id=f"{i}-{prior.frame}"), T)
    scores = evaluate_heldout(prior.model, meshes, ref, train, codes, n=int(c["n"]),
                              ddim_steps=int(c["ddim_steps"]) or None, seed=int(c["seed"]), prior_frames=frames)
    print(json.dumps(scores, indent=1))
