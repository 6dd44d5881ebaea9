# python -m synmandex_data diversity rows=[<out_dir>/<tag>, ...] anchors_dir=... corpus_dir=... [key=value ...]
# Table 10-style rows (synmandex_data/metrics/commands.py): entropy, HMC, DPP, PCD and the offline
# human-likeness proxy, with the Table 2 physical columns, for each refine result folder.
defaults:
  - metrics@metrics            # hyper-parameters: configs/data/metrics.yaml (override as metrics.sigma=0.5)
  - _self_
rows: []                       # refine result folders (<refine out_dir>/<tag>), or {label: folder}
corpus_dir: null               # held-out human pre-grasp corpus (<object_id>.npz): the human-likeness proxy's
                               #   references and, without anchors_dir, the HMC/PCD anchors (its records in
                               #   metrics.human_frame retargeted to each row's hands with retarget.yaml and
                               #   align.relax=0, fixed per object before any row is read; never a row's outputs)
anchors_dir: null              # or: <object_id>.json RobotSeed lists to use as the anchors instead
retarget_overrides: []         # extra retarget.yaml overrides for the corpus-built anchors
object_ids: null               # null: every object of each row
out: null                      # output stem (.json, .md); null: <parent of the first row>/diversity
sdf: {resolution: 40, padding: 0.03, tolerance: 1.0}   # ObjectSDF of each object (refine's default)
