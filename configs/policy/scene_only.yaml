# Ablation (Tables 5 / 11 "scene-only"): robot points (segment ROBOT) removed before encoding.
defaults:
  - pointnet
  - _self_
type: scene_only
use_robot_points: false
