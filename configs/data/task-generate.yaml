# python -m synmandex_data task-generate protocols=[handover_l2r] [key=value ...]
# Task demonstrations: the task-eval run (configs/data/task-eval.yaml) with point-cloud recording;
# every successful trial (grasp-and-lift + scripted transition) becomes one episode of a LeRobot v3
# dataset at <out_dir>/dataset (per-object shards in <out_dir>/shards; resumable per object).
defaults:
  - task-eval
  - _self_

record: true
execute: {num_points: 1024}   # points per frame of the recorded cloud
trials_per_object: 4
save_episodes: 0
strips: 0
repo_id: synmandex/tasks
out_dir: outputs/task-generate
