"""The task protocols of the paper's Tables 6-7 and their scripted transitions.

Each :class:`Protocol` names its env (id + kwargs), the hands its keyframes use (one right hand, or a
two-hand keyframe), and builds its transition: a :class:`~.motions.Sequence` of ``pd_joint_pos`` rows
from the hold configuration ``q`` (the last row of the grasp-and-lift plan) of a
:class:`~synmandex_data.execute.keyframes.Keyframe`.

========================  ====================  =====================================================
protocol                  env                   transition after the two-hand / one-hand lift
========================  ====================  =====================================================
``handover_l2r``          Handover (left)       receiver squeezes, left fingers open, left retracts
``handover_r2l``          Handover (right)      same, mirrored
``pick_zone``             PickPlace zone        carry over the zone, lower, open, retract up
``pick_offhand``          PickPlace offhand     both carry over the zone, offhand opens + retracts,
                                                main hand lowers, opens, retracts
``pick_bin``              PickPlace bin_drop    (clutter around) carry over the bin, open, retract
``ingrasp``               InGrasp (left holds)  right hand pushes, holds, opens, retracts
========================  ====================  =====================================================
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Callable

import numpy as np

from .motions import MotionBuilder, Sequence

BIMANUAL = ("xhand_left", "xhand_right")
RIGHT = ("xhand_right",)


class ProtocolError(ValueError):
    """Unknown protocol or bad transition config."""


@dataclass
class TransitionConfig:
    """Transition timings (control steps at 20 Hz) and distances (m, rad)."""

    release_steps: int = 12          # fingers to the open pose
    retract_distance: float = 0.08   # back along the hand's approach direction
    retract_up: float = 0.03         # and up, while retracting
    retract_steps: int = 16
    settle_steps: int = 24           # final hold (>= the env's hold_steps)
    receiver_squeeze: float = 0.1    # extra closing of the hand that keeps the object, before release
    squeeze_steps: int = 6
    transport_steps: int = 40
    place_clearance: float = 0.01    # let go this far above the grasp height
    lower_steps: int = 24
    push_direction: str = "approach"  # approach (into the object) | up | lateral
    push_distance: float = 0.02
    push_steps: int = 16
    push_hold_steps: int = 6

    @classmethod
    def from_dict(cls, values: dict | None) -> "TransitionConfig":
        values = dict(values or {})
        unknown = set(values) - {f.name for f in fields(cls)}
        if unknown:
            raise ProtocolError(f"unknown transition config keys {sorted(unknown)}")
        cfg = cls(**values)
        if cfg.push_direction not in ("approach", "up", "lateral"):
            raise ProtocolError(f"transition.push_direction must be approach|up|lateral, got {cfg.push_direction!r}")
        for f in fields(cls):
            if f.name.endswith("_steps") and int(getattr(cfg, f.name)) < 1:
                raise ProtocolError(f"transition.{f.name} must be >= 1, got {getattr(cfg, f.name)}")
        return cfg


@dataclass
class Context:
    """What a transition needs besides ``q``: the keyframe, the place target (world xy, m) and the
    lift height of the plan (m)."""

    keyframe: object
    target_xy: tuple[float, float] = (0.0, 0.0)
    lift_height: float = 0.15


@dataclass(frozen=True)
class Protocol:
    name: str
    suite: str
    label: str
    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    hands: tuple[str, ...] = BIMANUAL
    build: Callable[[MotionBuilder, np.ndarray, Context, TransitionConfig], Sequence] | None = None
    holder: str | None = None
    """the hand that must hold the object alone at the end (its final force closure is checked)"""

    @property
    def bimanual(self) -> bool:
        return len(self.hands) == 2


def _approach(ctx: Context, side: str) -> np.ndarray:
    return np.asarray(ctx.keyframe.hands[side].approach_direction(), dtype=np.float64)


def release(mb: MotionBuilder, seq: Sequence, side: str, ctx: Context, cfg: TransitionConfig) -> Sequence:
    """``side``'s fingers open, then its wrist backs off along its approach direction (and up)."""
    seq.add(f"release_{side}", mb.open_hand(seq.q, side, cfg.release_steps))
    back = -cfg.retract_distance * _approach(ctx, side) + np.array([0.0, 0.0, cfg.retract_up])
    return seq.add(f"retract_{side}", mb.translate(seq.q, [side], back, cfg.retract_steps))


def squeeze(mb: MotionBuilder, seq: Sequence, side: str, cfg: TransitionConfig) -> Sequence:
    """``side``'s finger targets ``receiver_squeeze`` rad further along their closing direction."""
    from synmandex_data.execute.phases import hand_slices

    h = hand_slices(side)[1]
    closing = np.sign(seq.q[h] - mb.open_hands[side])
    return seq.add(f"squeeze_{side}", mb.set_fingers(seq.q, side, seq.q[h] + cfg.receiver_squeeze * closing,
                                                     cfg.squeeze_steps))


def _handover(releasing: str):
    def build(mb: MotionBuilder, q: np.ndarray, ctx: Context, cfg: TransitionConfig) -> Sequence:
        receiver = "right" if releasing == "left" else "left"
        seq = squeeze(mb, Sequence(q), receiver, cfg)
        release(mb, seq, releasing, ctx, cfg)
        return seq.add("hold", mb.hold(seq.q, cfg.settle_steps))
    return build


def _carry_delta(ctx: Context) -> np.ndarray:
    start = np.asarray(ctx.keyframe.world_from_object)[:2, 3]
    return np.array([ctx.target_xy[0] - start[0], ctx.target_xy[1] - start[1], 0.0])


def _place(mb: MotionBuilder, seq: Sequence, side: str, ctx: Context, cfg: TransitionConfig) -> Sequence:
    down = np.array([0.0, 0.0, -(ctx.lift_height - cfg.place_clearance)])
    seq.add("lower", mb.translate(seq.q, [side], down, cfg.lower_steps))
    seq.add(f"release_{side}", mb.open_hand(seq.q, side, cfg.release_steps))
    return seq.add(f"retract_{side}", mb.translate(seq.q, [side], [0.0, 0.0, cfg.retract_distance], cfg.retract_steps))


def _pick_zone(mb, q, ctx, cfg) -> Sequence:
    seq = Sequence(q).add("transport", mb.translate(q, ["right"], _carry_delta(ctx), cfg.transport_steps))
    return _place(mb, seq, "right", ctx, cfg).add("settle", mb.hold(seq.q, cfg.settle_steps))


def _pick_offhand(mb, q, ctx, cfg) -> Sequence:
    seq = Sequence(q).add("transport", mb.translate(q, ["left", "right"], _carry_delta(ctx), cfg.transport_steps))
    release(mb, seq, "left", ctx, cfg)
    return _place(mb, seq, "right", ctx, cfg).add("settle", mb.hold(seq.q, cfg.settle_steps))


def _pick_bin(mb, q, ctx, cfg) -> Sequence:
    seq = Sequence(q).add("transport", mb.translate(q, ["right"], _carry_delta(ctx), cfg.transport_steps))
    seq.add("release_right", mb.open_hand(seq.q, "right", cfg.release_steps))
    seq.add("retract_right", mb.translate(seq.q, ["right"], [0.0, 0.0, cfg.retract_distance], cfg.retract_steps))
    return seq.add("settle", mb.hold(seq.q, cfg.settle_steps))


def push_vector(ctx: Context, side: str, cfg: TransitionConfig) -> np.ndarray:
    """World displacement (m) of the active wrist during the push."""
    a = _approach(ctx, side)
    if cfg.push_direction == "approach":
        d = a
    elif cfg.push_direction == "up":
        d = np.array([0.0, 0.0, 1.0])
    else:
        d = np.cross([0.0, 0.0, 1.0], a)
        if np.linalg.norm(d) < 1e-6:
            d = np.array([1.0, 0.0, 0.0])
    return cfg.push_distance * d / np.linalg.norm(d)


def _ingrasp(mb, q, ctx, cfg) -> Sequence:
    seq = Sequence(q).add("push", mb.translate(q, ["right"], push_vector(ctx, "right", cfg), cfg.push_steps))
    seq.add("push_hold", mb.hold(seq.q, cfg.push_hold_steps))
    release(mb, seq, "right", ctx, cfg)
    return seq.add("hold", mb.hold(seq.q, cfg.settle_steps))


PROTOCOLS: dict[str, Protocol] = {p.name: p for p in (
    Protocol("handover_l2r", "Bimanual handover", "self handover, left -> right release", "SynManDex-Handover-v0",
             {"release_side": "left"}, BIMANUAL, _handover("left"), "right"),
    Protocol("handover_r2l", "Bimanual handover", "self handover, right -> left release", "SynManDex-Handover-v0",
             {"release_side": "right"}, BIMANUAL, _handover("right"), "left"),
    Protocol("pick_zone", "Pick-and-place", "tabletop pick -> target zone", "SynManDex-PickPlace-v0",
             {"protocol": "target_zone"}, RIGHT, _pick_zone),
    Protocol("pick_offhand", "Pick-and-place", "offhand support -> placement", "SynManDex-PickPlace-v0",
             {"protocol": "offhand_support", "offhand_side": "left"}, BIMANUAL, _pick_offhand),
    Protocol("pick_bin", "Pick-and-place", "cluttered pickup -> bin drop", "SynManDex-PickPlace-v0",
             {"protocol": "bin_drop"}, RIGHT, _pick_bin),
    Protocol("ingrasp", "In-grasp", "left holds, right pushes", "SynManDex-InGrasp-v0",
             {"stabilizing_side": "left"}, BIMANUAL, _ingrasp, "left"),
)}


def get_protocol(name: str) -> Protocol:
    if name not in PROTOCOLS:
        raise ProtocolError(f"unknown protocol {name!r}; known: {sorted(PROTOCOLS)}")
    return PROTOCOLS[name]
