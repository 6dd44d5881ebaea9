# python -m synmandex_data train-prior [corpus=outputs/corpus]   (a corpus directory or a records npz)
corpus: outputs/corpus
object_dir: null        # mesh folder the records' objects come from (null: manifest ids)
checkpoint: outputs/human_prior/prior.pt
device: cpu
bps: {n_points: 1024, radius: 0.2, seed: 0}
model:                  # synmandex_data.human_prior.diffusion.DiffusionConfig (bps_dim comes from bps.n_points)
  hidden: 512
  n_blocks: 4
  cond_dim: 256
  timesteps: 100
  schedule: cosine
  label_drop: 0.1
train:                  # synmandex_data.human_prior.train.TrainConfig
  steps: 20000
  batch_size: 256
  lr: 0.001
  seed: 0
  log_every: 500
