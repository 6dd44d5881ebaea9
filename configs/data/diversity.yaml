# python -m synmandex_data diversity rows=[<out_dir>/<tag>, ...] anchors_dir=... corpus_dir=... [key=value ...]
# Table 10-style rows (synmandex_data/metrics/commands.py): entropy, HMC, DPP, PCD and the offline
# human-likeness proxy, with the Table 2 physical columns, for each refine result folder.
defaults:
  - metrics@metrics            # hyper-parameters: configs/data/metrics.yaml (override as metrics.sigma=0.5)
  - _self_
rows: []                       # refine result folders (<refine out_dir>/<tag>), or {label: folder}
anchors_dir: null              # PCD/HMC anchors: <object_id>.json RobotSeed lists = the held-out human
                               #   pre-grasp corpus retargeted (retarget records=<corpus> out_dir=<anchors>,
                               #   align.relax=0 keeps the human contact posture); never a row's outputs
corpus_dir: null               # human pre-grasp corpus (<object_id>.npz) for the human-likeness proxy
object_ids: null               # null: every object of each row
out: null                      # output stem (.json, .md); null: <parent of the first row>/diversity
sdf: {resolution: 40, padding: 0.03, tolerance: 1.0}   # ObjectSDF of each object (refine's default)
