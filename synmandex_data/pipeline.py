"""``python -m synmandex_data generate``: object -> seeds -> refined grasps -> executed, admitted
demonstrations -> a LeRobot v3 dataset (DESIGN.md "Data flow"; paper Algorithm 1 steps 1-9).

Per object (one job of :func:`synmandex_data.runner.run_objects`, resumable):

1. seeds by ``source`` (:mod:`synmandex_data.seed_choice`): ``random`` (the Optimization-only
   baseline), ``human_prior`` (SynManDex-Human samples -> GeoRT-style retargeting), ``retarget_only``
   (the same retargeted seeds, not refined) or ``taxonomy`` (the taxonomy synthesizer's pre-grasps ->
   retargeting: the prior's training distribution itself, no checkpoint needed);
2. refinement (``refine`` config) -> :class:`~synmandex_data.records.RefinedGrasp` s with Table-2
   metrics and static failure labels (retarget-only seeds are scored as they are);
3. execution (``execute`` config, :mod:`synmandex_data.execute.stage`): keyframes, IK, planned
   approach, close, squeeze, lift in ``SynManDex-Lift-v0``; Eq. 8 admission;
4. one shard ``<out_dir>/shards/<object_id>.npz`` (admitted episodes + every candidate's row).

Then every shard (this run's and earlier runs') is assembled into the dataset at ``<out_dir>/dataset``
(sorted by object id, so a killed-and-resumed run ends with the same dataset), with ``summary.json``
/ ``summary.md`` / ``funnel.png`` and frame strips of a few admitted episodes.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from synmandex_data.records import FailureReason, RefinedGrasp
from synmandex_data.seed_choice import SeedChoice, is_bimanual, sampler_keys

SOURCES = ("human_prior", "random", "retarget_only", "taxonomy")


class GenerateError(ValueError):
    """A generate run that cannot start (bad source, missing prior checkpoint, bad hands)."""


@dataclass
class GenerateJob:
    """The per-object job (picklable). Config sections are plain dicts (validated on first use)."""

    out_dir: str
    source: str
    hands: list[str]
    n_seeds: int
    refine: dict
    execute: dict
    prior: dict = field(default_factory=dict)
    retarget: dict = field(default_factory=dict)
    device: str = "cpu"
    pairing: dict = field(default_factory=dict)
    """:class:`~synmandex_data.execute.pairs.PairingConfig` of a two-hand run (``mode: joint`` default)"""
    pair_side: bool = False
    """True for the one-hand side jobs of ``pairing.mode=arm_aware`` (their random seeds stay arm-aware)"""

    def __post_init__(self):
        from synmandex_data.execute.pairs import PairingConfig, PairingError

        try:
            self._pairing = PairingConfig.from_dict(self.pairing)
        except PairingError as err:
            raise GenerateError(str(err)) from err
        if self._pairing.mode == "arm_aware" and not self.bimanual:
            raise GenerateError(f"pairing.mode=arm_aware needs hands=[xhand_left,xhand_right], got {self.hands}")
        if self.source not in SOURCES:
            raise GenerateError(f"source must be one of {SOURCES}, got {self.source!r}")
        if self.source in ("human_prior", "retarget_only") and not Path(str(self.prior.get("checkpoint", ""))).is_file():
            raise GenerateError(f"source={self.source} needs a trained SynManDex-Human checkpoint: "
                                f"prior.checkpoint={self.prior.get('checkpoint')!r} is not a file (train one with "
                                f"`python -m synmandex_data corpus` and `python -m synmandex_data train-prior`)")
        if self.source in ("human_prior", "retarget_only"):
            from synmandex_data.human_prior.commands import PriorCommandError, SampleConfig

            try:
                SampleConfig.from_dict(sampler_keys(self.prior))
            except PriorCommandError as err:
                raise GenerateError(f"prior: {err}") from err

    @property
    def bimanual(self) -> bool:
        return is_bimanual(self.hands)

    def seed_choice(self) -> SeedChoice:
        """The job's seed stage (:class:`~synmandex_data.seed_choice.SeedChoice`: seeds by ``source``)."""
        return SeedChoice(source=self.source, hands=self.hands, n_seeds=self.n_seeds, refine=self.refine,
                          execute=self.execute, prior=self.prior, retarget=self.retarget, device=self.device,
                          pairing=self._pairing)

    def __call__(self, ref, seed: int) -> dict:
        from synmandex_data.dataset import shard_path, write_shard
        from synmandex_data.execute.stage import ExecuteConfig

        t0 = time.perf_counter()
        asset = ref.load()
        ecfg = ExecuteConfig.from_dict(self.execute)
        kw = dict(object_dir=ref.object_dir, seed=seed, device=self.device, source=self.source)
        if self._pairing.mode == "arm_aware":
            (left, right), timings = self._side_grasps(asset, seed)
            episodes, rows, ex_t = execute_paired(asset, left, right, ecfg, self._pairing, **kw)
        else:
            grasps, timings = self.refined_grasps(asset, seed)
            episodes, rows, ex_t = execute_object(asset, grasps, ecfg, **kw)
        timings.update(ex_t)
        rejected = [r for r in rows if r.get("failure")]
        extra = {"object_id": asset.object_id, "candidates": rows, "timings": timings,
                 "seconds": time.perf_counter() - t0}
        write_shard(shard_path(Path(self.out_dir) / "shards", asset.object_id), episodes,
                    [_rejected_row(r) for r in rejected], extra)
        return {"episodes": len(episodes), "candidates": len(rows), "timings": timings}

    def refined_grasps(self, asset, seed: int) -> tuple[list[RefinedGrasp], dict]:
        """Seeds by source, then refinement (or, for retarget_only, scoring the seeds as they are): the
        grasps and the stage timings (s). Also the grasp source of :mod:`synmandex_data.tasks.evaluate`."""
        from synmandex_data.grasp.refine import RefineConfig, cached_hand_models, refine_object

        rcfg = RefineConfig.from_dict({**self._refine_dict(), "hands": list(self.hands), "n_seeds": int(self.n_seeds)})
        models = cached_hand_models(tuple(rcfg.hands), self.device)
        t0 = time.perf_counter()
        seeds = self.seed_choice().seeds(asset, models, rcfg, seed)
        t_seed = time.perf_counter() - t0
        if seeds is not None and not seeds:
            return [], {"seed_s": t_seed}
        t0 = time.perf_counter()
        if self.source == "retarget_only":
            grasps = score_unrefined(asset, models, rcfg, self.device, seeds)
        else:
            grasps = refine_object(asset, models, rcfg, self.device, seeds=seeds, rng_seed=seed,
                                   prepare=False if self.source == "random" else None).grasps
        return grasps, {"seed_s": t_seed, "refine_s": time.perf_counter() - t0}

    def _refine_dict(self) -> dict:
        """The refine config; with ``pairing.arm_seeds``, a two-hand run's random seeds are drawn toward
        their own arm (one-hand runs are left as they are)."""
        if not (self._pairing.arm_seeds and (self.bimanual or self.pair_side)):
            return dict(self.refine)
        from synmandex_data.execute.pairs import arm_reach_points

        xy = tuple(self.execute.get("object_xy", (0.0, 0.0)))
        init = {**dict(self.refine.get("init_random") or {}), "reach_from": arm_reach_points(xy), "side_halves": True}
        return {**self.refine, "init_random": init}

    def _side_grasps(self, asset, seed: int) -> tuple[tuple[list[RefinedGrasp], list[RefinedGrasp]], dict]:
        """pairing.mode=arm_aware: ``n_seeds`` one-hand grasps of the left hand (RNG seed ``seed``)
        and of the right hand (``seed + 1``), each side seeded and refined as a unimanual run."""
        from dataclasses import replace

        out, timings = [], {}
        for k, side in enumerate(("left", "right")):
            hand = next(h for h in self.hands if h.split("_")[-1] == side)
            sub = replace(self, hands=[hand], pairing={"arm_seeds": self._pairing.arm_seeds}, pair_side=True)
            grasps, t = sub.refined_grasps(asset, seed + k)
            out.append(grasps)
            for key, v in t.items():
                timings[key] = timings.get(key, 0.0) + v
        return (out[0], out[1]), timings


def execute_paired(asset, left: list[RefinedGrasp], right: list[RefinedGrasp], cfg, pcfg, *, object_dir,
                   seed: int, device: str, source: str):
    """pairing.mode=arm_aware: pair the statically admitted one-hand grasps (at most ``max_rollouts``
    per side, best Q1 first) where both arms reach (:func:`synmandex_data.execute.pairs.pair_and_solve`)
    and execute every IK-valid pair. Returns (episodes, candidate rows, timings); the rows are one per
    one-hand grasp (``side``, ``paired_with``): a hand counts as IK valid / lifted / held when its pair
    is, so the funnel counts hands and each admitted episode counts twice in it."""
    from synmandex_data.execute.pairs import pair_and_solve
    from synmandex_data.execute.stage import ExecutedCandidate, ObjectExecutor, select_for_execution

    chosen = {"left": select_for_execution(left, cfg.max_rollouts), "right": select_for_execution(right, cfg.max_rollouts)}
    grasps = {"left": left, "right": right}
    timings = {"ik_s": 0.0, "execute_s": 0.0}
    per_hand: dict[tuple[str, int], tuple] = {}
    episodes = []
    if chosen["left"] or chosen["right"]:
        with ObjectExecutor(asset, cfg, object_dir=object_dir, device=device) as executor:
            t0 = time.perf_counter()
            pairs, unpaired = pair_and_solve(executor, [left[i] for i in chosen["left"]],
                                             [right[i] for i in chosen["right"]], pcfg, seed)
            timings["ik_s"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            for p in pairs:
                il, ir = chosen["left"][p.left], chosen["right"][p.right]
                ex = executor.execute(p.grasp, p.keyframe, p.sol, seed)
                per_hand[("left", il)], per_hand[("right", ir)] = (ex, ir), (ex, il)
                if ex.rollout is not None and ex.rollout.admitted and cfg.record:
                    episodes.append(_episode(asset, p.grasp, ex, source))
            timings["execute_s"] = time.perf_counter() - t0
        for (side, k), (why, res) in unpaired.items():
            i = chosen[side][k]
            if res is None:
                per_hand[(side, i)] = (ExecutedCandidate(grasps[side][i], None, None, why, "pairing"), None)
            else:
                other = chosen["right"][res.right] if side == "left" else chosen["left"][res.left]
                per_hand[(side, i)] = (ExecutedCandidate(res.grasp, res.keyframe, res.sol, why, "ik"), other)
    rows = []
    for side in ("left", "right"):
        for i, g in enumerate(grasps[side]):
            ex, other = per_hand.get((side, i), (None, None))
            rows.append({**_row(g, ex), "side": side, "paired_with": other})
    return episodes, rows, timings


def score_unrefined(asset, models, rcfg, device, seeds) -> list[RefinedGrasp]:
    """Retarget-only: the seeds' own Table-2 metrics and static failure label, no optimization.
    (Only the checks that need no energy terms run: penetration, contacts, force closure.)"""
    from synmandex_data.grasp.init import seeds_to_tensors
    from synmandex_data.grasp.optimizer import candidate_metrics
    from synmandex_data.grasp.refine import failure_reason, object_geometry

    obj = object_geometry(asset, rcfg, device)
    init = seeds_to_tensors(seeds, models)
    roots = {s: init[s][0] for s in models} if isinstance(init, dict) else init.roots
    joints = {s: init[s][1] for s in models} if isinstance(init, dict) else init.joints
    metrics = candidate_metrics(obj, models, roots, joints, rcfg.metrics)
    return [RefinedGrasp(s.poses, m, failure_reason(m, {}, rcfg.admission), s.provenance, {})
            for s, m in zip(seeds, metrics)]


def _finite(obj):
    """JSON-safe copy: non-finite floats (e.g. an unchecked clearance of inf) become None."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def _metrics_dict(m) -> dict:
    if hasattr(m, "__dataclass_fields__"):
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(m).items()}
    return dict(m or {})


def _row(grasp: RefinedGrasp, executed=None) -> dict:
    """The funnel row of one candidate (JSON-safe)."""
    m = _finite(_metrics_dict(grasp.metrics))
    row = {"provenance": {k: getattr(grasp.provenance, k) for k in ("object_id", "source", "seed_index", "rng_seed")},
           "poses": [p.to_dict() for p in grasp.poses],
           "contact": bool(m.get("contact_success", False)), "force_closure": bool(m.get("force_closure", False)),
           "q1": float(m.get("q1", 0.0)), "penetration_mm": float(m.get("max_penetration_mm", 0.0)),
           "refine_failure": None, "floating_failure": None, "executed": executed is not None, "ik_failure": None,
           "rollout_failure": None, "admitted": False, "held_at_end": False}
    if grasp.failure is not None:
        target = "floating_failure" if grasp.failure == FailureReason.floating_unstable else "refine_failure"
        row[target] = grasp.failure.value
    if executed is not None:
        row["stage"] = executed.stage
        row["timings"] = executed.timings
        if executed.keyframe is not None:
            row["object_yaw"] = executed.keyframe.object_yaw
            row["wrist_reachable_yaws"] = executed.keyframe.extras.get("wrist_reachable_yaws")
        sol = executed.ik
        if sol is not None:  # None: an arm-aware pairing found no partner for this hand (stage "pairing")
            row["ik"] = _finite({"wrist_pos_err": sol.wrist_pos_err, "wrist_rot_err": sol.wrist_rot_err,
                                 "keypoint_err": sol.keypoint_err, "seconds": sol.seconds})
        if executed.stage in ("ik", "pregrasp_or_lift_ik", "approach_plan", "pairing"):
            row["ik_failure"] = executed.failure.value
        elif executed.rollout is not None:
            row.update(rollout_failure=None if executed.failure is None else executed.failure.value,
                       admitted=executed.rollout.admitted, held_at_end=executed.rollout.held_at_end,
                       lift_height=executed.rollout.max_lift)
    row["failure"] = (row["refine_failure"] or row["floating_failure"] or row["ik_failure"] or row["rollout_failure"])
    return row


def _rejected_row(row: dict) -> dict:
    stage = ("refine" if row["refine_failure"] else "floating" if row["floating_failure"] else
             row.get("stage", "ik") if row["ik_failure"] else "rollout")
    return {"object_id": row["provenance"]["object_id"], "failure": row["failure"], "stage": stage,
            "provenance": row["provenance"], "q1": row["q1"], "lift_height": row.get("lift_height", 0.0)}


def execute_object(asset, grasps: list[RefinedGrasp], cfg, *, object_dir, seed: int, device: str, source: str):
    """Execute the selected grasps of one object; (episodes [(frames, meta)], candidate rows, timings)."""
    from synmandex_data.execute.stage import ObjectExecutor, select_for_execution

    chosen = select_for_execution(grasps, cfg.max_rollouts)
    executed = {}
    timings = {"ik_s": 0.0, "execute_s": 0.0}
    if chosen:
        with ObjectExecutor(asset, cfg, object_dir=object_dir, device=device) as executor:
            t0 = time.perf_counter()
            solved = executor.solve_keyframes([grasps[i] for i in chosen], seed)
            timings["ik_s"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            for i, (kf, sol) in zip(chosen, solved):
                executed[i] = executor.execute(grasps[i], kf, sol, seed)
            timings["execute_s"] = time.perf_counter() - t0
    rows = [_row(g, executed.get(i)) for i, g in enumerate(grasps)]
    episodes = [_episode(asset, grasps[i], executed[i], source) for i in sorted(executed)
                if executed[i].rollout is not None and executed[i].rollout.admitted and cfg.record]
    return episodes, rows, timings


def _episode(asset, grasp: RefinedGrasp, ex, source: str):
    from synmandex_data.dataset import EpisodeFrames, EpisodeMeta, make_keyframe
    from synmandex_data.execute.keyframes import matrix_to_pq

    f = ex.rollout.frames
    frames = EpisodeFrames(state=f["state"], action=f["action"], points=f["points"], segments=f["segments"],
                           phase=f["phase"], task=f"lift the {asset.class_name.replace('_', ' ')}")
    pq = matrix_to_pq(ex.keyframe.world_from_object)
    sol = ex.ik
    meta = EpisodeMeta(
        object_id=asset.object_id, class_name=asset.class_name, split=asset.split, hands=ex.keyframe.side,
        roles=ex.keyframe.roles, phase_boundaries=ex.plan.boundaries,
        keyframe=make_keyframe([p.to_dict() for p in grasp.poses], pq[:3], pq[3:]),
        grasp_metrics=_finite(_metrics_dict(grasp.metrics)),
        ik_residuals=_finite({"wrist_pos_err": sol.wrist_pos_err, "wrist_rot_err": sol.wrist_rot_err,
                              "keypoint_err": sol.keypoint_err, "pinch_err": sol.pinch_err,
                              "clearances": sol.clearances}),
        lift_height=ex.rollout.max_lift, held_at_end=ex.rollout.held_at_end, seed_source=grasp.provenance.source,
        provenance=grasp.provenance, extras={"object_yaw": ex.keyframe.object_yaw, "timings": ex.timings,
                                             "source": source})
    return frames, meta


# ----------------------------------------------------------------------------------------- command
def _job(c: dict) -> GenerateJob:
    return GenerateJob(out_dir=str(c["out_dir"]), source=str(c["source"]), hands=[str(h) for h in c["hands"]],
                       n_seeds=int(c["n_seeds"]), refine=dict(c.get("refine") or {}), execute=dict(c.get("execute") or {}),
                       prior=dict(c.get("prior") or {}), retarget=dict(c.get("retarget") or {}),
                       device=str(c.get("device", "cpu")), pairing=dict(c.get("pairing") or {}))


def run_generate(c: dict) -> dict:
    """Run the generator on the plain config ``c`` (``configs/data/generate.yaml`` layout); returns the summary."""
    from synmandex_data.dataset import build_lerobot_dataset
    from synmandex_data.report import write_summary
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects

    out = Path(c["out_dir"])
    job = _job(c)
    refs, skipped = ObjectSelection.from_config(c["objects"]).resolve()
    rcfg = RunConfig.from_config(c)
    if rcfg.executor == "ray":
        import synmandex_data.ray_executor  # noqa: F401  (registers executor=ray)
    t0 = time.perf_counter()
    report = run_objects(job, refs, rcfg, is_done=FilesDone(str(out / "shards"), (".npz",)), skipped=skipped,
                         desc=f"generate {job.source} {'+'.join(job.hands)}")
    wall = time.perf_counter() - t0
    shards = sorted((out / "shards").glob("*.npz"))
    rows, timings, episodes = _collect(shards)
    dataset_root = out / "dataset"
    info = {"generator_config": c, "source": job.source, "hands": job.hands}
    built = False
    if episodes:
        build_lerobot_dataset(shards, dataset_root, str(c.get("repo_id", "synmandex/generated")),
                              num_points=int(c["execute"].get("num_points", 2048)), info=info)
        built = True
    extra = {"objects": len(shards), "skipped_objects": report.skipped, "episodes": episodes,
             "dataset": str(dataset_root) if built else None, "run_wall_s": wall,
             "stage_seconds": timings, "ran_objects": list(report.results)}
    summary = write_summary(out, f"generate {job.source} {'+'.join(job.hands)}", rows, extra)
    if built and int(c.get("strips", 0)) > 0:
        write_strips(c, shards, out / "strips", int(c["strips"]))
    return summary


def _collect(shards: list[Path]) -> tuple[list[dict], dict, int]:
    from synmandex_data.dataset import read_shard_header

    rows, timings, episodes = [], {}, 0
    for p in shards:
        h = read_shard_header(p)
        extra = h.extra
        rows += list(extra.get("candidates", []))
        for k, v in dict(extra.get("timings", {})).items():
            timings[k] = timings.get(k, 0.0) + float(v)
        timings["object_s"] = timings.get("object_s", 0.0) + float(extra.get("seconds", 0.0))
        episodes += h.num_episodes
    return rows, timings, episodes


def write_strips(c: dict, shards: list[Path], out_dir: Path, n: int) -> list[Path]:
    """PNG strips (start, approach, pre-grasp, grasp, lift) of the first ``n`` admitted episodes
    (shard order = dataset order), replayed from their recorded actions in a rendering Lift env."""
    import gymnasium as gym
    import torch

    import synmandex_envs  # noqa: F401
    from synmandex_data.dataset import iter_shard_episodes
    from synmandex_data.report import frame_strip

    paths = []
    for shard in shards:
        for frames, meta in iter_shard_episodes(shard):
            if len(paths) >= n:
                return paths
            env = gym.make("SynManDex-Lift-v0", object_id=meta.object_id, object_dir=c["objects"].get("object_dir"),
                           obs_mode="state", control_mode="pd_joint_pos", render_mode="rgb_array",
                           max_episode_steps=100_000)
            env.reset(seed=0, options={"object_yaw": float(meta.extras.get("object_yaw", 0.0))})
            pb = meta.phase_boundaries
            marks = {0: "start", pb["pregrasp"]: "approach", pb["close"]: "pre-grasp", pb["lift"]: "grasp",
                     len(frames.action) - 1: "lift"}
            images, labels = [], []
            for t, a in enumerate(frames.action):
                env.step(torch.as_tensor(a[None], dtype=torch.float32))
                if t in marks:
                    images.append(np.asarray(env.render()[0].cpu().numpy()))
                    labels.append(marks[t])
            env.close()
            paths.append(frame_strip(images, labels, out_dir / f"episode_{len(paths):03d}_{meta.object_id}.png"))
    return paths


def main(cfg) -> dict:
    """Entry point of ``python -m synmandex_data generate`` (config ``configs/data/generate.yaml``)."""
    from omegaconf import OmegaConf

    return run_generate(OmegaConf.to_container(cfg, resolve=True))


def generate_default_dataset(out_root: str | Path) -> Path:
    """The README's small default dataset (``configs/data/generate.yaml`` defaults) under ``out_root``;
    returns the dataset folder (reused when already generated: the run is resumable)."""
    from synmandex_data.cli import load_config

    cfg = load_config("generate", [f"out_dir={Path(out_root)}"])
    summary = main(cfg)
    if not summary.get("dataset"):
        raise GenerateError(f"the default generate run admitted no episode (see {Path(out_root) / 'summary.md'})")
    return Path(summary["dataset"])
