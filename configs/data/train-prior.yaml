# python -m synmandex_data train-prior [corpus=outputs/corpus]   (a corpus directory or a records npz)
corpus: outputs/corpus
object_dir: null        # mesh folder the records' objects come from (null: manifest ids)
checkpoint: outputs/human_prior/prior.pt
frame: object           # object: mesh + records in the object frame (the prior never sees the table); table: the
                        #   object at its rest pose, table top at z = -0.05 m (human_prior/frames.py), records
                        #   carried there; stored in the checkpoint, sample-prior / generate follow it
yaw_augment: 8          # table frame: copies of each object + its records turned about the table's up axis
                        #   (evenly spaced from a random offset; 1 = the rest pose only)
device: cpu
threads: 1              # torch threads (null: torch's default, one per core)
bps: {n_points: 1024, radius: 0.2, seed: 0}
model:                  # synmandex_data.human_prior.diffusion.DiffusionConfig (bps_dim comes from bps.n_points)
  hidden: 512
  n_blocks: 4
  cond_dim: 256
  timesteps: 100
  schedule: cosine
  label_drop: 0.1
train:                  # synmandex_data.human_prior.train.TrainConfig
  # Measured (644 records / 72 objects, one thread): ~0.36-0.40 s/step on a 2-core box shared with other
  # jobs (0.44-0.48 before the per-object BPS MLP + fused AdamW), nearly all of it the MLP's forward +
  # backward (batch 256); 20000 steps ~ 2 h of a free core. /work/runs/prior/prior.pt: 2500 steps in
  # 2062 s (0.82 s/step wall at load ~7), loss 10.6 -> 1.65 (still falling).
  steps: 20000
  batch_size: 256
  lr: 0.001
  seed: 0
  log_every: 500
