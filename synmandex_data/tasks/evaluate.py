"""``python -m synmandex_data task-eval``: the Table 6 / Table 7 analogues (paper Sec. 4.5, App. H.1).

Per object (one job of :func:`synmandex_data.runner.run_objects`, resumable: ``<out_dir>/objects/<id>.json``):

1. one-hand grasps of the right hand (and of the left, when a two-hand protocol runs) from ``source``
   (``random`` = Optimization-only, ``human_prior``, ``retarget_only``: the generator's own seeding
   and refinement), IK at every table yaw (:meth:`.trials.ObjectTrials.solve`);
2. trial keyframes: right-hand ones for ``pick_zone`` / ``pick_bin`` (the latter re-solved with the
   clutter as obstacles), two-hand pairs (:mod:`.pairing`) for the others; a trial is an EXECUTABLE
   keyframe (IK valid, approach planned), at most ``trials_per_object`` per protocol, best Q1 first; for a
   protocol whose last phase leaves ONE hand holding (``Protocol.holder``), a two-hand keyframe whose holding
   hand alone does not give force closure (:mod:`.holder`, config ``holder_check``) is skipped before
   execution and counted by reason;
3. each trial: grasp-and-lift in the protocol's env from the table -> keyframe valid (Eq. 8 lift,
   two-hand possession where both hands grasp, transition reachable) -> the scripted transition from
   the possession state -> the env's success / first violated condition.

Then every object file is pooled into ``summary.json`` / ``summary.md``: per protocol trials, keyframe
FC % (static force closure of the keyframe's hands), keyframe valid %, end-to-end success %, the main
failure category, mean slip (cm, protocols that measure it) and final-check %.
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_data.records import RefinedGrasp

from .protocols import PROTOCOLS, Protocol, TransitionConfig, get_protocol

SIDE_HAND = {"left": ["xhand_left"], "right": ["xhand_right"], "both": ["xhand_left", "xhand_right"]}
TWO_HAND_SOURCES = ("joint", "paired")
UNREFINED = "taxonomy_unrefined"
"""keyframe source of the Retarget-only analogue without a prior checkpoint: the taxonomy synthesizer's
pre-grasps retargeted (``source=taxonomy`` seeds) and scored as they are, not refined"""


class TaskEvalError(ValueError):
    """A task-eval run that cannot start (unknown protocol, bad source)."""


@dataclass
class TaskEvalJob:
    """The per-object job (picklable); config sections are plain dicts."""

    out_dir: str
    protocols: list[str]
    source: str
    n_seeds: int
    trials_per_object: int
    refine: dict
    execute: dict
    transition: dict = field(default_factory=dict)
    env: dict = field(default_factory=dict)
    protocol_env: dict = field(default_factory=dict)
    prior: dict = field(default_factory=dict)
    retarget: dict = field(default_factory=dict)
    device: str = "cpu"
    save_episodes: int = 1
    record: bool = False
    two_hand: list = field(default_factory=lambda: list(TWO_HAND_SOURCES))
    admitted_only: bool = True
    holder_check: dict = field(default_factory=dict)

    def __post_init__(self):
        from .holder import HolderCheckConfig

        for name in self.protocols:
            get_protocol(name)
        HolderCheckConfig.from_dict(self.holder_check)  # validates it
        if not self.two_hand or set(self.two_hand) - set(TWO_HAND_SOURCES):
            raise TaskEvalError(f"two_hand must list sources of {TWO_HAND_SOURCES}, got {self.two_hand}")
        from synmandex_data.pipeline import GenerateJob

        GenerateJob(out_dir=self.out_dir, source="taxonomy" if self.source == UNREFINED else self.source,
                    hands=["xhand_right"], n_seeds=self.n_seeds, refine=self.refine, execute=self.execute,
                    prior=self.prior, retarget=self.retarget)  # validates the source

    def grasps(self, asset, side: str, seed: int) -> list[RefinedGrasp]:
        """Refined grasps of one hand (``side`` left / right) or of both hands together (``both``) from the
        generator's seeding + refinement (the ``generate`` path)."""
        from synmandex_data.pipeline import GenerateJob

        unrefined = self.source == UNREFINED
        job = GenerateJob(out_dir=self.out_dir, source="taxonomy" if unrefined else self.source, hands=SIDE_HAND[side],
                          n_seeds=self.n_seeds, refine=self.refine, execute=self.execute, prior=self.prior,
                          retarget=self.retarget, device=self.device)
        if not unrefined:
            return job.refined_grasps(asset, seed)[0]
        from synmandex_data.grasp.refine import RefineConfig, cached_hand_models
        from synmandex_data.pipeline import score_unrefined

        rcfg = RefineConfig.from_dict({**self.refine, "hands": SIDE_HAND[side], "n_seeds": int(self.n_seeds)})
        seeds = job.seed_choice().taxonomy_seeds(asset, seed)
        return score_unrefined(asset, cached_hand_models(tuple(rcfg.hands), self.device), rcfg, self.device,
                               seeds) if seeds else []

    def __call__(self, ref, seed: int) -> dict:
        from synmandex_data.execute.stage import ExecuteConfig
        from synmandex_data.runner import write_json

        from .trials import ObjectTrials

        t0 = time.perf_counter()
        asset = ref.load()
        protos = [get_protocol(p) for p in self.protocols]
        trials = ObjectTrials(asset, ExecuteConfig.from_dict(self.execute), TransitionConfig.from_dict(self.transition),
                              object_dir=ref.object_dir, device=self.device, env_kwargs=self.env, record=self.record)
        rows, funnel, episodes = [], {}, []
        try:
            grasps = {}
            if any(not p.bimanual for p in protos) or (any(p.bimanual for p in protos) and "paired" in self.two_hand):
                grasps["right"] = self.grasps(asset, "right", seed)
            if any(p.bimanual for p in protos):
                if "paired" in self.two_hand:
                    grasps["left"] = self.grasps(asset, "left", seed)
                if "joint" in self.two_hand:
                    grasps["both"] = self.grasps(asset, "both", seed)
            runner = _Runner(self, trials, grasps, seed, Path(self.out_dir), asset.object_id, self.holder(asset))
            rows = runner.run(protos)
            funnel, episodes = runner.funnel, runner.episodes
        finally:
            trials.close()
        if self.record:
            from synmandex_data.dataset import shard_path, write_shard

            write_shard(shard_path(Path(self.out_dir) / "shards", asset.object_id), episodes, [],
                        {"object_id": asset.object_id, "rows": rows})
        out = {"object_id": asset.object_id, "class_name": asset.class_name, "split": asset.split, "rows": rows,
               "funnel": funnel, "seconds": time.perf_counter() - t0}
        write_json(Path(self.out_dir) / "objects" / f"{asset.object_id}.json", out, indent=1)
        return {"trials": len(rows), "seconds": out["seconds"]}

    def holder(self, asset):
        """The per-hand closure check of ``asset``'s two-hand keyframes (:mod:`.holder`); None when off."""
        from .holder import HolderCheck, HolderCheckConfig

        cfg = HolderCheckConfig.from_dict(self.holder_check)
        return None if cfg.mode == "off" else HolderCheck(asset, self.refine, cfg, self.device)


class _Runner:
    """One object's trials over the protocols (see the module docstring)."""

    def __init__(self, job: TaskEvalJob, trials, grasps: dict[str, list[RefinedGrasp]], seed: int, out: Path,
                 object_id: str, holder=None):
        self.job, self.trials, self.grasps, self.seed, self.out, self.object_id = job, trials, grasps, seed, out, object_id
        self.holder = holder  # a .holder.HolderCheck, or None
        self._verdicts: dict[tuple[int, str], Any] = {}
        self.funnel: dict[str, Any] = {f"{s}_grasps": len(g) for s, g in grasps.items()}
        self.funnel.update({f"{s}_static_admitted": sum(x.failure is None for x in g) for s, g in grasps.items()})
        self._solved: dict[str, Any] = {}
        self.episodes: list = []

    def env_kwargs(self, p: Protocol) -> Protocol:
        extra = dict(self.job.protocol_env.get(p.name, {}))
        return Protocol(p.name, p.suite, p.label, p.env_id, {**p.env_kwargs, **extra}, p.hands, p.build, p.holder)

    def solved(self, side: str, extra_points=None, key: str | None = None):
        key = key or side
        if key not in self._solved:
            admitted = [g for g in self.grasps[side] if g.failure is None or not self.job.admitted_only]
            valid, failures = self.trials.solve(admitted, self.seed, extra_points)
            self._solved[key] = (admitted, valid)
            self.funnel[f"{key}_ik_valid_grasps"] = len({v.grasp_index for v in valid})
            self.funnel[f"{key}_ik_failures"] = failures
        return self._solved[key]

    def candidates(self, p: Protocol, extra_points=None):
        """(keyframe, solution, hand metrics, kind) candidates of protocol ``p``, best first: one-hand
        keyframes of the right hand, or the two-hand sources of ``two_hand`` in order."""
        if not p.bimanual:
            key = "right_clutter" if extra_points is not None and len(extra_points) else "right"
            admitted, valid = self.solved("right", extra_points, key)
            seen, out = set(), []
            for v in valid:
                if v.grasp_index not in seen:
                    seen.add(v.grasp_index)
                    out.append((v.keyframe, v.sol, {"right": admitted[v.grasp_index].metrics}, "one_hand"))
            return out
        if "two_hand" not in self._solved:
            self._solved["two_hand"] = [c for src in self.job.two_hand for c in getattr(self, f"_{src}")()]
        return self._solved["two_hand"]

    def _joint(self) -> list:
        """Two-hand keyframes refined together (the generator's bimanual refinement), best Q1 first."""
        admitted, valid = self.solved("both")
        seen, out = set(), []
        for v in valid:
            if v.grasp_index not in seen:
                seen.add(v.grasp_index)
                out.append((v.keyframe, v.sol, {"both": admitted[v.grasp_index].metrics}, "joint"))
        return out

    def _paired(self) -> list:
        """Two-hand keyframes paired from one-hand ones (:mod:`.pairing`), best summed Q1 first."""
        from .pairing import pair_keyframes

        left_g, left = self.solved("left")
        right_g, right = self.solved("right")
        pairs = pair_keyframes(left, right, left_g, right_g, self.trials.collision, self.trials.ik_cfg.margins,
                               lambda kf: self.trials._points(kf, self.seed, None), max_pairs=10_000)
        self.funnel["compatible_pairs"] = len(pairs)
        return [(kf, sol, {"left": left_g[kf.grasp.extras["paired_from"]["left"]].metrics,
                           "right": right_g[kf.grasp.extras["paired_from"]["right"]].metrics}, "paired")
                for kf, sol in pairs]

    def run(self, protos: list[Protocol]) -> list[dict]:
        rows, lifts = [], {}
        for p in map(self.env_kwargs, protos):
            extra = self.trials.scene_points(p, self.seed) if p.env_kwargs.get("protocol") == "bin_drop" else None
            found = 0
            for idx, (kf, sol, metrics, kind) in enumerate(self.candidates(p, extra)):
                if found >= self.job.trials_per_object:
                    break
                verdict = self.holder_verdict(p, idx, kf)
                if verdict is not None and verdict.failure and self.holder.cfg.mode == "enforce":
                    continue
                # two-hand plans and lifts are shared by the two-hand protocols (same keyframe, same scene)
                if p.bimanual and idx in lifts:
                    plan, lift = lifts[idx]
                else:
                    plan, failure, stage = self.trials.lift_plan(kf, sol, self.seed, extra)
                    lift = None if plan is None else self.trials.run_lift(p, kf, plan, self.seed)
                    if plan is None:
                        key = f"{'two_hand' if p.bimanual else p.name}_{stage}_{failure}"
                        self.funnel[key] = self.funnel.get(key, 0) + 1
                    if p.bimanual:
                        lifts[idx] = (plan, lift)
                if plan is None:
                    continue
                if self.possession_rejected(p, lift):
                    continue
                row = {**self.trial_row(p, found, kf, metrics, lift), "keyframe_kind": kind}
                if verdict is not None:
                    row["holder"] = verdict.to_dict()
                rows.append(row)
                found += 1
        return rows

    def possession_rejected(self, p: Protocol, lift) -> bool:
        """True when the holder check (``enforce``) rejects a valid lift of ``p`` in its possession state: the
        holder's own simulated contacts do not give force closure (``possession``), or its executed grasp
        alone does not keep the object in the floating-hand check (``possession_simulate``, written into
        the lift's ``possession_closure[holder]["executed_floating"]``). Counted in the funnel as
        ``<protocol>_holder_rejected_<reason>`` (in ``record`` mode too: what would be rejected)."""
        cfg = None if self.holder is None else self.holder.cfg
        if cfg is None or p.holder is None or not lift.valid or not (cfg.possession or cfg.possession_simulate):
            return False
        from .holder import EXECUTED_UNSTABLE, NO_POSSESSION_CLOSURE

        closure = lift.timings.get("possession_closure", {}).get(p.holder, {})
        reasons = []
        if cfg.possession and not bool(closure.get("final_fc", False)):
            reasons.append(NO_POSSESSION_CLOSURE)
        if cfg.possession_simulate and (not reasons or cfg.mode == "record") and "hand_pose" in closure:
            if "executed_floating" not in closure:
                closure["executed_floating"] = self.holder.executed_floating(closure["hand_pose"])
            if not closure["executed_floating"]["stable"]:
                reasons.append(EXECUTED_UNSTABLE)
        for why in reasons[:1]:
            k = f"{p.name}_holder_rejected_{why}"
            self.funnel[k] = self.funnel.get(k, 0) + 1
        return bool(reasons) and cfg.mode == "enforce"

    def holder_verdict(self, p: Protocol, idx: int, kf):
        """The holding hand's own closure (:mod:`.holder`) of two-hand candidate ``idx`` of protocol ``p``
        (None: no check, or ``p`` has no single holder); counted in the funnel as ``<protocol>_holder_checked``
        and ``<protocol>_holder_rejected_<reason>``."""
        if self.holder is None or not p.bimanual or p.holder is None:
            return None
        key = (idx, p.holder)
        if key not in self._verdicts:
            self._verdicts[key] = self.holder.verdict(kf.grasp, p.holder)
        verdict = self._verdicts[key]
        self.funnel[f"{p.name}_holder_checked"] = self.funnel.get(f"{p.name}_holder_checked", 0) + 1
        if verdict.failure:
            k = f"{p.name}_holder_rejected_{verdict.failure}"
            self.funnel[k] = self.funnel.get(k, 0) + 1
        return verdict

    def trial_row(self, p: Protocol, k: int, kf, metrics: dict, lift) -> dict:
        row = {"protocol": p.name, "object_id": self.object_id, "trial": k, "yaw": float(kf.object_yaw),
               "hand_fc": {s: bool(getattr(m, "force_closure", False)) for s, m in metrics.items()},
               "hand_q1": {s: float(getattr(m, "q1", 0.0)) for s, m in metrics.items()},
               "lift_height": float(lift.max_lift), "keyframe_valid": bool(lift.valid),
               "keyframe_failure": lift.failure, "stage": lift.stage, "success": False,
               "failure": lift.failure or ""}
        if lift.timings.get("disturbance"):
            row["disturbance"] = lift.timings["disturbance"]
        if lift.timings.get("possession_closure"):
            row["possession_closure"] = lift.timings["possession_closure"]
        if not lift.valid:
            return row
        env = self.trials.envs.get(p.env_id, p.env_kwargs).unwrapped
        t = self.trials.run_transition(p, lift, getattr(env, "target_xy", (0.0, 0.0)), self.seed)
        if t.failure == "transition_unreachable":
            row.update(keyframe_valid=False, keyframe_failure=t.failure, stage="transition_ik", failure=t.failure)
            return row
        row.update(success=t.success, failure=t.failure,
                   info={k: v for k, v in t.info.items() if isinstance(v, (int, float, bool))})
        if k < self.job.save_episodes:
            self.save_episode(p, k, lift, t)
        if self.job.record and t.success:
            from .demos import task_episode

            self.episodes.append(task_episode(self.trials.asset, p, kf, lift, t, self.job.source, self.seed))
        return row

    def save_episode(self, p: Protocol, k: int, lift, t) -> None:
        """The trial's lift plan, possession state and transition rows (for strips and replays)."""
        from synmandex_envs.runtime import atomic_write

        path = self.out / "episodes" / f"{self.object_id}__{p.name}__{k}.npz"
        arrays = dict(lift_actions=lift.plan.actions, lift_phase=lift.plan.phase, transition_actions=t.actions,
                      meta=np.frombuffer(json.dumps({"protocol": p.name, "object_id": self.object_id, "seed": self.seed,
                                                     "object_yaw": float(lift.keyframe.object_yaw),
                                                     "bounds": t.bounds, "lift_bounds": lift.plan.boundaries,
                                                     "possession": lift.possession.to_dict()}).encode(), dtype=np.uint8))
        atomic_write(path, lambda f: np.savez_compressed(f, **arrays))


# ----------------------------------------------------------------------------------------- pooling
def summarize(out_dir: str | Path, protocols: list[str]) -> dict:
    """Pool ``<out_dir>/objects/*.json`` into per-protocol figures (see the module docstring)."""
    rows, funnels = [], []
    for path in sorted((Path(out_dir) / "objects").glob("*.json")):
        obj = json.loads(path.read_text())
        rows += obj["rows"]
        funnels.append(obj.get("funnel", {}))
    table = {}
    for name in protocols:
        rs = [r for r in rows if r["protocol"] == name]
        if not rs:
            continue
        fails: dict[str, int] = {}
        after: dict[str, int] = {}  # failures of keyframe-valid trials: the task phase's own
        for r in rs:
            if not r["success"]:
                fails[r["failure"]] = fails.get(r["failure"], 0) + 1
                if r["keyframe_valid"]:
                    after[r["failure"]] = after.get(r["failure"], 0) + 1
        slips = [r["info"]["slip"] for r in rs if "info" in r and "slip" in r["info"]]
        p = PROTOCOLS[name]
        table[name] = {
            "suite": p.suite, "label": p.label, "trials": len(rs), "objects": len({r["object_id"] for r in rs}),
            "keyframe_fc_pct": 100.0 * np.mean([all(r["hand_fc"].values()) for r in rs]),
            "keyframe_valid_pct": 100.0 * np.mean([r["keyframe_valid"] for r in rs]),
            "success_pct": 100.0 * np.mean([r["success"] for r in rs]),
            "main_failure": max(fails, key=fails.get) if fails else "",
            "failures": dict(sorted(fails.items(), key=lambda kv: -kv[1])),
            "main_task_failure": max(after, key=after.get) if after else "",
            "task_success_pct": (100.0 * np.mean([r["success"] for r in rs if r["keyframe_valid"]])
                                 if any(r["keyframe_valid"] for r in rs) else None),
            "slip_cm": 100.0 * float(np.mean(slips)) if slips else None,
            # the paper's final force-closure / lift check: held lifted by the holding hand alone at the
            # end, with force closure of its contacts (keyframe-invalid trials fail it)
            "final_check_pct": (100.0 * np.mean([bool(r.get("info", {}).get("final_check", False))
                                                 and bool(r.get("info", {}).get("final_fc", False)) for r in rs])
                                if any("final_check" in r.get("info", {}) for r in rs) else None),
            "final_fc_pct": (100.0 * np.mean([bool(r.get("info", {}).get("final_fc", False)) for r in rs])
                             if any("final_fc" in r.get("info", {}) for r in rs) else None),
            **holder_counts(name, rs, funnels),
        }
    return table


def holder_counts(name: str, rows: list[dict], funnels: list[dict]) -> dict:
    """The holder check's figures of protocol ``name`` (empty when it did not run): candidates checked
    and rejected by reason (object funnels), and over the trial rows that carry a verdict the count whose
    holder failed it (``record`` mode) with their first failures."""
    checked = sum(int(f.get(f"{name}_holder_checked", 0)) for f in funnels)
    if not checked:
        return {}
    prefix = f"{name}_holder_rejected_"
    rejected: dict[str, int] = {}
    for f in funnels:
        for k, v in f.items():
            if k.startswith(prefix):
                rejected[k[len(prefix):]] = rejected.get(k[len(prefix):], 0) + int(v)
    out = {"holder_checked": checked, "holder_rejected": rejected}
    judged = [r for r in rows if "holder" in r]
    out.update(_split("holder", judged, lambda r: bool(r["holder"]["failure"])))
    side = PROTOCOLS[name].holder
    held = [r for r in rows if side in r.get("possession_closure", {})]
    out.update(_split("possession", held, lambda r: not r["possession_closure"][side]["final_fc"]))
    floated = [r for r in held if "executed_floating" in r["possession_closure"][side]]
    out.update(_split("executed", floated, lambda r: not r["possession_closure"][side]["executed_floating"]["stable"]))
    return out


def _split(tag: str, rows: list[dict], failing_of) -> dict:
    """Trials whose holder fails a check (``failing_of``) vs passes it: counts, outcomes, success %."""
    failing = [r for r in rows if failing_of(r)]
    passing = [r for r in rows if not failing_of(r)]
    outcomes: dict[str, int] = {}
    for r in failing:
        outcomes[r["failure"] or "none"] = outcomes.get(r["failure"] or "none", 0) + 1
    return {f"{tag}_judged_trials": len(rows), f"{tag}_failing_trials": len(failing),
            f"{tag}_failing_outcomes": outcomes,
            f"{tag}_passing_success_pct": 100.0 * np.mean([r["success"] for r in passing]) if passing else None,
            f"{tag}_failing_success_pct": 100.0 * np.mean([r["success"] for r in failing]) if failing else None}


def summary_markdown(title: str, table: dict) -> str:
    lines = [f"# {title}", "", "| suite | protocol | trials | objects | keyframe FC % | keyframe valid % | "
             "E2E success % | main failure | main failure after a valid keyframe | slip cm |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, t in table.items():
        slip = "" if t["slip_cm"] is None else f"{t['slip_cm']:.1f}"
        lines.append(f"| {t['suite']} | {t['label']} | {t['trials']} | {t['objects']} | {t['keyframe_fc_pct']:.1f} | "
                     f"{t['keyframe_valid_pct']:.1f} | {t['success_pct']:.1f} | {t['main_failure']} | "
                     f"{t.get('main_task_failure', '')} | {slip} |")
    held = {n: t for n, t in table.items() if t.get("final_fc_pct") is not None}
    if held:
        lines += ["", "| protocol (holding hand must keep it) | keyframe FC % | success % | slip cm | final FC % | "
                  "final check % |", "|---|---|---|---|---|---|"]
        for name, t in held.items():
            slip = "" if t["slip_cm"] is None else f"{t['slip_cm']:.1f}"
            check = "" if t["final_check_pct"] is None else f"{t['final_check_pct']:.1f}"
            lines.append(f"| {t['label']} | {t['keyframe_fc_pct']:.1f} | {t['success_pct']:.1f} | {slip} | "
                         f"{t['final_fc_pct']:.1f} | {check} |")
    lines += ["", "Failure counts per protocol (first violated condition, or the keyframe stage that rejected it):", ""]
    lines += [f"- {name}: {json.dumps(t['failures'])}" for name, t in table.items()]
    checked = {n: t for n, t in table.items() if t.get("holder_checked")}
    if checked:
        lines += ["", "Holding hand's own closure (candidates checked before execution; trial rows with a failing "
                  "holder, their outcomes):", ""]
        for name, t in checked.items():
            lines.append(f"- {name}: checked {t['holder_checked']}, rejected (record mode: would reject) "
                         f"{json.dumps(t['holder_rejected'])}")
            for tag in ("holder", "possession", "executed"):
                if t.get(f"{tag}_judged_trials"):
                    pas, fail = t[f"{tag}_passing_success_pct"], t[f"{tag}_failing_success_pct"]
                    lines.append(f"  - {tag} check over {t[f'{tag}_judged_trials']} trials: failing "
                                 f"{t[f'{tag}_failing_trials']} {json.dumps(t[f'{tag}_failing_outcomes'])}; success % "
                                 f"passing {'' if pas is None else f'{pas:.1f}'} / failing "
                                 f"{'' if fail is None else f'{fail:.1f}'}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------- command
def _job(c: dict) -> TaskEvalJob:
    return TaskEvalJob(out_dir=str(c["out_dir"]), protocols=[str(p) for p in c["protocols"]], source=str(c["source"]),
                       n_seeds=int(c["n_seeds"]), trials_per_object=int(c["trials_per_object"]),
                       refine=dict(c.get("refine") or {}), execute=dict(c.get("execute") or {}),
                       transition=dict(c.get("transition") or {}), env=dict(c.get("env") or {}),
                       protocol_env=dict(c.get("protocol_env") or {}), prior=dict(c.get("prior") or {}),
                       retarget=dict(c.get("retarget") or {}), device=str(c.get("device", "cpu")),
                       save_episodes=int(c.get("save_episodes", 1)), record=bool(c.get("record", False)),
                       two_hand=[str(x) for x in c.get("two_hand", TWO_HAND_SOURCES)],
                       admitted_only=bool(c.get("admitted_only", True)),
                       holder_check=dict(c.get("holder_check") or {}))


def run_task_eval(c: dict) -> dict:
    """Run the task evaluation on the plain config ``c`` (``configs/data/task-eval.yaml``); the summary."""
    from synmandex_data.runner import FilesDone, ObjectSelection, RunConfig, run_objects, write_json

    out = Path(c["out_dir"])
    job = _job(c)
    refs, skipped = ObjectSelection.from_config(c["objects"]).resolve()
    report = run_objects(job, refs, RunConfig.from_config(c), is_done=FilesDone(str(out / "objects"), (".json",)),
                         skipped=skipped, desc=f"task-eval {job.source}")
    table = summarize(out, job.protocols)
    summary = {"config": c, "table": table, "run": report.to_dict(), "dataset": None}
    if job.record:
        summary["dataset"] = _build_dataset(out, c)
    write_json(out / "summary.json", summary, indent=1)
    (out / "summary.md").write_text(summary_markdown(f"task-eval ({job.source} keyframes, {len(refs)} objects)", table))
    if int(c.get("strips", 0)) > 0:
        from .strips import write_protocol_strips

        summary["strips"] = [str(p) for p in write_protocol_strips(out, job.protocols, c["objects"].get("object_dir"),
                                                                    dict(c.get("env") or {}),
                                                                    dict(c.get("protocol_env") or {}))]
    print(summary_markdown("task-eval", table), flush=True)
    return summary


def _build_dataset(out: Path, c: dict) -> str | None:
    """The LeRobot dataset of every shard's successful task episodes at ``<out>/dataset`` (None: none)."""
    from synmandex_data.dataset import build_lerobot_dataset, read_shard_header

    shards = sorted((out / "shards").glob("*.npz"))
    if not sum(read_shard_header(p).num_episodes for p in shards):
        return None
    root = build_lerobot_dataset(shards, out / "dataset", str(c.get("repo_id", "synmandex/tasks")),
                                 num_points=int(c["execute"].get("num_points", 2048)),
                                 info={"generator_config": c, "protocols": list(c["protocols"])})
    return str(root)


def main(cfg) -> dict:
    """Entry point of ``python -m synmandex_data task-eval`` / ``task-generate`` (configs
    ``configs/data/task-eval.yaml``, ``task-generate.yaml``: the same run with ``record: true``)."""
    from omegaconf import OmegaConf

    return run_task_eval(OmegaConf.to_container(cfg, resolve=True))
