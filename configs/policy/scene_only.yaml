# Ablation (Tables 5 / 11 "scene-only"): no robot awareness: robot points (segment ROBOT) removed before
# encoding, no joint-state token, absolute TN location (a state-relative one would hand it the joints).
defaults:
  - pointnet
  - _self_
type: scene_only
use_robot_points: false
use_state: false
loc_param: absolute
