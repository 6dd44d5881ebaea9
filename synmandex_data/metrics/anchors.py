"""Human references of the diversity metrics: the corpus records of an object (in their contact or
pre-contact frame) and the anchor set of HMC/PCD, i.e. those records retargeted to the robot hands.

The anchors are fixed before any generated grasp is looked at: they depend only on the held-out
object's corpus records, the hands and the retargeting config (the retarget command's
``configs/data/retarget.yaml``, with ``align.relax = 0`` so the anchors keep the human posture
instead of the opened seed pose), never on a method's outputs.

The taxonomy corpus stores the pre-contact frame (0.2 s before contact: the hand backed off and
the fingers partly open) as the record and the contact frame in ``meta``; refined grasps touch the
object, so ``frame="contact"`` (default) compares them with the human contact frame.
"""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Sequence

import numpy as np

from synmandex_data.records import RobotSeed

__all__ = ["AnchorError", "CorpusReferences", "contact_frame_records", "load_seed_anchors"]

FRAMES = ("contact", "pre_contact")


class AnchorError(ValueError):
    """A reference frame that is unknown, or records without the frame asked for."""


def contact_frame_records(records: Sequence) -> list:
    """The records with their contact frame (``meta`` contact keypoints, wrist, joint angles) as the
    record's own keypoints / ``wrist_pos`` / ``theta`` (taxonomy corpus records)."""
    from synmandex_data.human_prior.corpus_config import CorpusError
    from synmandex_data.human_prior.synthesize import contact_keypoints

    if not records:
        return []
    try:
        kp = contact_keypoints(list(records))
    except CorpusError as err:
        raise AnchorError(str(err)) from err
    return [replace(r, keypoints=k, wrist_pos=np.asarray(r.meta["contact_wrist_pos"], dtype=np.float64),
                    theta=np.asarray(r.meta["contact_theta"], dtype=np.float64))
            for r, k in zip(records, kp)]


def load_seed_anchors(anchors_dir: str | Path, object_id: str) -> list[RobotSeed]:
    """Anchors given as a folder of RobotSeed lists (``<anchors_dir>/<object_id>.json``, e.g. the
    retarget command's output for the held-out corpus); [] when the object has no file."""
    path = Path(anchors_dir) / f"{object_id}.json"
    return [RobotSeed.from_dict(r) for r in json.loads(path.read_text())] if path.is_file() else []


class CorpusReferences:
    """Per object: the corpus records in ``frame`` (:meth:`records`) and their retargeted anchors
    for a set of hands (:meth:`anchors`), each computed once. ``retarget_overrides``: extra
    overrides of ``configs/data/retarget.yaml`` (``align.relax=0`` is always applied)."""

    def __init__(self, corpus_dir: str | Path, frame: str = "contact", retarget_overrides: Sequence[str] = ()):
        if frame not in FRAMES:
            raise AnchorError(f"frame must be one of {FRAMES}, got {frame!r}")
        self.corpus_dir = Path(corpus_dir)
        self.frame = frame
        self.overrides = tuple(retarget_overrides)
        self._anchors: dict[tuple[str, tuple[str, ...]], list[RobotSeed]] = {}
        self._records: dict[str, list] = {}

    def records(self, object_id: str) -> list:
        """The object's records in the reference frame ([] when the corpus has none)."""
        from synmandex_data.human_prior.corpus import load_corpus

        if object_id not in self._records:
            recs = load_corpus(self.corpus_dir, [object_id]) if self.corpus_dir.is_dir() else []
            self._records[object_id] = contact_frame_records(recs) if self.frame == "contact" else recs
        return self._records[object_id]

    def anchors(self, object_id: str, hands: Sequence[str]) -> list[RobotSeed]:
        """The object's records retargeted to ``hands`` (one spec name per side; two = bimanual pairs)."""
        key = (object_id, tuple(sorted(hands)))
        if key not in self._anchors:
            self._anchors[key] = self._retarget(object_id, list(key[1]))
        return self._anchors[key]

    def _retarget(self, object_id: str, hands: list[str]) -> list[RobotSeed]:
        from synmandex_data.cli import load_config
        from synmandex_data.config import plain
        from synmandex_data.retarget.commands import RetargetConfig, retarget_models, usable_records
        from synmandex_data.retarget.seeds import retarget_pregrasps

        bimanual = len(hands) == 2
        c = plain(load_config("retarget", [f"hands=[{','.join(hands)}]", f"bimanual={str(bimanual).lower()}",
                                           "align.relax=0", *self.overrides]))
        rcfg = RetargetConfig.from_dict(c)
        models = retarget_models(rcfg)
        recs = usable_records(list(self.records(object_id)), sorted(models.specs), bimanual)
        if not recs:
            return []
        g = {side: models.retargeter(side) for side in {r.side for r in recs}}
        return retarget_pregrasps(recs, models.specs, g, rcfg.align, rcfg.geort, source="human_prior",
                                  pair_bimanual=bimanual, device=rcfg.device)
