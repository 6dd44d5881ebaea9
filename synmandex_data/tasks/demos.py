"""Task demonstrations: a successful trial (grasp-and-lift frames + transition frames) as one dataset
episode of the LeRobot schema (:mod:`synmandex_data.dataset`).

Frames: the lift part keeps its phase ids (approach ... hold); the transition frames are stored as
``hold`` (the schema's last phase: phases never go back in time); the finer transition segments
(``release_left``, ``transport``, ``lower``, ...) are in ``extras["transition_bounds"]`` as frame
indices of the whole episode. Roles: the protocol's hand roles (``release`` / ``receive``,
``support`` / ``place``, ``stabilize`` / ``push``, ``grasp``).
"""
from __future__ import annotations

import numpy as np

from .protocols import Protocol

ROLES = {
    "handover_l2r": {"left": "release", "right": "receive"},
    "handover_r2l": {"left": "receive", "right": "release"},
    "pick_offhand": {"left": "support", "right": "place"},
    "ingrasp": {"left": "stabilize", "right": "push"},
    "pick_zone": {"right": "grasp"},
    "pick_bin": {"right": "grasp"},
}
TASKS = {
    "handover_l2r": "hand the {obj} from the left hand to the right hand",
    "handover_r2l": "hand the {obj} from the right hand to the left hand",
    "pick_zone": "put the {obj} in the target zone",
    "pick_offhand": "lift the {obj} with both hands and place it in the target zone",
    "pick_bin": "drop the {obj} into the bin",
    "ingrasp": "hold the {obj} with the left hand while the right hand pushes it",
}


def task_episode(asset, protocol: Protocol, kf, lift, transition, source: str, seed: int):
    """(EpisodeFrames, EpisodeMeta) of one successful trial recorded with ``record=True``."""
    from synmandex_data.dataset import EpisodeFrames, EpisodeMeta, make_keyframe
    from synmandex_data.execute.keyframes import matrix_to_pq

    a, b = lift.frames, transition.frames
    if a is None or b is None:
        raise ValueError("task_episode needs a trial recorded with record=True")
    cat = {k: np.concatenate([np.stack(a[k]), np.stack(b[k])]) for k in ("state", "action", "points", "segments",
                                                                         "phase")}
    name = asset.class_name.replace("_", " ")
    frames = EpisodeFrames(state=cat["state"], action=cat["action"], points=cat["points"], segments=cat["segments"],
                           phase=cat["phase"], task=TASKS[protocol.name].format(obj=name))
    offset = len(a["state"])
    pq = matrix_to_pq(kf.world_from_object)
    metrics = kf.grasp.extras.get("hand_metrics") or _metrics(kf.grasp.metrics)
    meta = EpisodeMeta(
        object_id=asset.object_id, class_name=asset.class_name, split=asset.split, hands=kf.side,
        roles={s: r for s, r in ROLES[protocol.name].items() if s in kf.hands},
        phase_boundaries=frames.phase_boundaries(),
        keyframe=make_keyframe([p.to_dict() for p in kf.grasp.poses], pq[:3], pq[3:]),
        grasp_metrics=metrics, ik_residuals={}, lift_height=float(lift.max_lift), held_at_end=True,
        seed_source=kf.grasp.provenance.source, provenance=kf.grasp.provenance,
        extras={"protocol": protocol.name, "env_id": protocol.env_id, "env_kwargs": dict(protocol.env_kwargs),
                "object_yaw": float(kf.object_yaw), "seed": int(seed), "source": source,
                "transition_start": offset,
                "transition_bounds": {k: int(v) + offset for k, v in transition.bounds.items()},
                "possession": lift.possession.to_dict()})
    return frames, meta


def _metrics(m) -> dict:
    import dataclasses

    return dataclasses.asdict(m) if m is not None and dataclasses.is_dataclass(m) else dict(m or {})
