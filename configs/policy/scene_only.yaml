# Ablation (Tables 5 / 11 "scene-only"): no robot awareness: robot points (segment ROBOT) removed before
# encoding, no joint-state token, absolute TN location (a state-relative one would hand it the joints).
# Measured (docs/policy_summary.md, 544 steps on 33 demos): 0 % seen (26 ep.), 0 % held-out (8) vs pointnet 38.5 / 25.
defaults:
  - pointnet
  - _self_
type: scene_only
use_robot_points: false
use_state: false
loc_param: absolute
