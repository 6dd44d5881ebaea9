# python -m synmandex_data task-eval [key=value ...]
# Task suite evaluation (paper Sec. 4.5, Tables 6-7, App. H.1): per object, one-hand grasps ->
# IK at every table yaw -> trial keyframes (right-hand ones; two-hand pairs) -> grasp-and-lift in the
# protocol's env -> possession -> scripted transition -> the env's success / first failure.
# Resumable: <out_dir>/objects/<id>.json per finished object; summary.{json,md} pooled from all of them.
defaults:
  - refine@refine
  - retarget@retarget
  - _self_

objects: {split: heldout, n_objects: 12, object_ids: null, object_dir: null}
protocols: [handover_l2r, handover_r2l, pick_zone, pick_offhand, pick_bin, ingrasp]
source: random            # keyframe source: random (Optimization-only) | human_prior | retarget_only | taxonomy
                          #   | taxonomy_unrefined (taxonomy pre-grasps retargeted, not refined: Retarget-only analogue)
admitted_only: true       # trial keyframes only from statically admitted grasps (false: any, e.g. Table 6 rows)
n_seeds: 24               # one-hand candidates per hand and object
trials_per_object: 2      # executable keyframes per protocol and object (best Q1 first)
two_hand: [paired, joint] # two-hand keyframe sources, in order: paired from one-hand ones | refined together.
                          # Paired first: every two-hand protocol here ends with ONE hand holding (receiver,
                          # stabilizer, placing hand), and only a paired keyframe's hands were each refined and
                          # admitted as one-hand force-closure grasps; a jointly refined hand alone is unchecked
                          # (measured, heldout_random: 12 of 19 valid joint-keyframe handover trials dropped it at release)
# the hand that ends up holding the object ALONE (handover receiver, in-grasp stabilizer: Protocol.holder) must
# give force closure with its OWN contacts (synmandex_data/tasks/holder.py): a two-hand keyframe is admitted on
# both hands' contacts together, and release_drop / contact_lost are the main failures of valid keyframes.
# enforce: a failing keyframe is skipped (the next one tried), counted in the funnel as
# <protocol>_holder_rejected_<reason>; record: verdicts only written into each trial row; off.
#   static: the keyframe's per-hand Q1 of the holder's pads, before execution (off: not related to the outcome,
#     t7_record 24 held-out objects: success 11 of 38 valid trials passing it, 4 of 12 failing it);
#   simulate: the SAPIEN floating-hand check of the holder alone at its keyframe pose (grasp/stability.py;
#     stability: StabilityConfig overrides) (off: 8 objects, passing 2 of 11 valid trials succeeded, failing 4 of 16);
#   possession: after the lift, Q1 of the holder's own simulated PhysX contacts > 0 (on: passing 12 of 19
#     valid trials succeeded, failing 3 of 31, t7_record);
#   possession_simulate: the floating-hand check of the holder's EXECUTED grasp (palm pose + joints after the
#     lift) (off: stable 7 of 15 succeeded, unstable 8 of 36). Figures: docs/tasks_summary.md section 7.
holder_check: {mode: enforce, static: false, simulate: false, possession: true, possession_simulate: false, stability: {}}
# the two-hand (joint) keyframes' refinement: refine.yaml plus the per-hand closure term of grasp/energies.py
# (force_closure_hand: each hand's OWN force-closure energy on its chosen contacts, summed over both hands; refine.yaml
# keeps 0: closure on the union of both hands' contacts only). One-hand grasps never use it. Measured 0 -> 100 on the
# 24 held-out objects x 2 trials x 3 seeds (docs/tasks_summary.md section 8): in-grasp E2E 5.0 -> 14.2 % (6 -> 16 of
# 119 / 113, Fisher p = 0.02), handover r2l valid keyframes 17.6 -> 29.2 % (p = 0.04), E2E 11.8 -> 15.0 %; but handover
# l2r E2E 15.8 -> 10.8 % (19 -> 12, p = 0.3); joint grasps admitted 74.8 -> 59.7 %.
refine:
  energy:
    weights: {force_closure_hand: 100.0}
prior: {checkpoint: outputs/human_prior/prior.pt, bps: {n_points: 1024, radius: 0.2, seed: 0}, ddim_steps: 20}
execute:
  object_xy: [0.0, 0.0]
  yaws: [0.0, 1.5708, 3.1416, -1.5708]
  object_points: 512
  dt: 0.05
  ik: {variant: full, num_seeds: 64}
  planner: {planner: RRTConnect, time_limit_s: 2.0, max_joint_vel: 1.0, max_joint_acc: 2.0, seed: 1}
  # pre-shape half open (0.5 of the way from the grasp to the open hand): the fully open hand's straight fingers
  # swept the object on the inward move (measured before/after: banana_004 2.6 -> 0.25 cm, binoculars_009
  # 1.5 -> 0.07 cm object displacement in the pregrasp phase; apple_005 lifts unchanged, 14.7 / 14.5 cm).
  # A trade-off on 4 objects (docs/tasks_summary.md): two-hand disturbances 5 -> 2 of 7, one-hand lift_failed 6 -> 9 of 16;
  # on the one-hand picks of 24 held-out objects it loses (pick_zone 20 -> 16, pick_bin 16 -> 12 successes, section 7)
  phases: {pregrasp_offset: 0.06, pregrasp_open_fraction: 0.5, pregrasp_steps: 16, close_steps: 32,
           squeeze_steps: 12, squeeze_delta: 0.2, lift_steps: 32, lift_height: 0.15, hold_steps: 16,
           # the open hands' spheres >= 1 cm off the object along the planned approach: the collision model's
           # object check covers the arm links only, and approaches planned against it swept the open hand
           # through the object (measured: every approach-phase knock-over had hand clearance < 0, e.g.
           # vase_008 -0.8 / -2.3 cm, object thrown 21 cm). 1 cm = PhysX contact_offset (0.5 cm) + the arm's
           # PD tracking error along the approach.
           approach_hand_clearance: 0.01,
           # a pre-grasp whose open fingers sit closer than that is retried farther back along the approach
           pregrasp_offset_max: 0.12, pregrasp_offset_step: 0.03,
           # per keyframe, the pre-grasp opening (0.5 above, or fully open) whose commanded inward move keeps the hand
           # spheres farthest from the object, and no keyframe whose inward move still sweeps a hand > 5 mm into it:
           # with 0.5 alone the half-closed fingers swept through the object mid-move (traced, 8 held-out objects,
           # 27 two-hand lifts: least hand clearance < -0.5 cm on 12, 10 of them disturbed_before_grasp; fully open:
           # 3 of 6). Same 8 objects, seed 0: disturbed 16 of 27 lifts -> 6 of 23, valid lifts 7 -> 13 (a slower
           # inward move, 32 steps, changed nothing: 6 of 23). 24 held-out objects x 2 trials x seeds 0-2 (handover
           # l2r / r2l / in-grasp): disturbed share 51 -> 35 % (p 0.03) / 49 -> 36 % (p 0.08), E2E 14.4 -> 19.8 /
           # 14.2 -> 16.3 / 10.4 -> 15.1 % (n.s.), trials 104-106 -> 86, single_hand 5 -> 9-10
           # (docs/tasks_summary.md section 9)
           pregrasp_open_fractions: [1.0], inward_hand_clearance: -0.005,
           # the approach / inward hand clearances on the hands' collision primitives (the sphere model under-covers the
           # palm box by up to 18 mm), and the two hands' spheres >= 1 cm apart along a two-hand approach (the sphere
           # model leaves hand-hand pairs out; traced: every approach-phase disturbance was the thumbs colliding on the
           # way in, one pushed 0.5 rad into the object). 24 held-out objects x 2 trials x seeds 0+1 (handover l2r /
           # r2l / in-grasp): disturbed share 37 -> 15 % (p 0.02) / 32 -> 13 % (p 0.04), approach-phase ones 7 -> 0,
           # E2E 15.8 -> 19.5 / 21.7 -> 31.1 / 18.3 -> 31.1 % (n.s.), trials 57-60 -> 41-45; main failure now
           # lift_failed. The one-hand picks were not rerun with them (docs/tasks_summary.md section 10)
           hand_shape_checks: [approach, inward], approach_hand_hand_clearance: 0.01}
  admission: {lift_threshold: 0.10, disturb_translation: 0.01, disturb_rotation: 0.1745, slip_rise: 0.02}
transition:
  release_steps: 12
  retract_distance: 0.08
  retract_up: 0.03
  retract_steps: 16
  settle_steps: 24
  receiver_squeeze: 0.1
  squeeze_steps: 6
  transport_steps: 40
  place_clearance: 0.01
  lower_steps: 24
  push_direction: approach
  push_distance: 0.02
  push_steps: 16
  push_hold_steps: 6
env: {lift_height: 0.10, hold_steps: 10}             # every task env
protocol_env:                                        # per protocol env kwargs
  handover_l2r: {slip_threshold: 0.02}
  handover_r2l: {slip_threshold: 0.02}
  pick_zone: {target_xy: [0.05, -0.25], zone_radius: 0.06}
  pick_offhand: {target_xy: [0.05, -0.25], zone_radius: 0.06}
  pick_bin: {bin_xy: [0.05, -0.28], bin_inner: [0.2, 0.2], bin_height: 0.06, num_clutter: 3, clutter_split: heldout}
  ingrasp: {slip_threshold: 0.02, transition_steps: 5}
save_episodes: 1          # per protocol and object: plan + possession + transition rows for replays
strips: 1                 # PNG strip per protocol (first saved episode) under <out_dir>/strips
out_dir: outputs/task-eval
seed: 0
workers: 1
executor: local
threads: 1
overwrite: false
device: cpu
