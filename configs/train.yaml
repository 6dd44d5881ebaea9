# python train.py policy=pointnet|scene_only|pooled dataset.root=PATH [train.epochs=...] [out_dir=...]
# Paper Table 14: AdamW lr 1e-4, weight decay 1e-4, grad clip 1.0, AMP, 50 epochs, 2048 points, H = 16.
defaults:
  - policy: pointnet
  - _self_

dataset:
  root: null              # a SynManDex LeRobot dataset folder
  repo_id: null           # or a repo id already in the LeRobot cache (HF_LEROBOT_HOME/<repo_id>); no download
  episodes: null          # optional list of episode indices to train on
  default_root: outputs/datasets/default   # with no root/repo_id: reused if present, else generated first

train:
  epochs: 50
  batch_size: 64
  lr: 1.0e-4              # Table 14; the CPU runs of docs/policy_summary.md used 1e-3 (544 steps, batch 32)
  weight_decay: 1.0e-4
  grad_clip: 1.0
  amp: true               # autocast on CUDA only
  amp_dtype: bfloat16     # or float16 (adds a GradScaler)
  device: auto            # auto: cuda:<local rank> when available, else cpu
  num_workers: 0
  seed: 0
  checkpoint_every: 1     # epochs
  keep_epoch_checkpoints: false
  resume: false           # continue from <out_dir>/checkpoints/last.pt
  max_steps: null         # stop after this many optimizer steps (smoke runs, or a fixed step budget)
  lr_schedule: constant   # constant | cosine (linear warm-up, cosine decay to lr * min_lr_frac at the last step)
  warmup_steps: 0
  min_lr_frac: 0.1
  ema_decay: null         # null/0: off; in (0, 1): EMA of the weights (warm-up min(decay, (1+t)/(10+t))), saved and used by eval.py
                          # measured (docs/policy_summary.md L, 0.995, 600 cosine steps): pointnet 6+10 vs 6+13 of 28: off
  loader: memory          # memory: columns read once into RAM; lerobot: LeRobotDataset.__getitem__ per sample
  stats_point_frames: 256 # frames whose clouds give the point normalization statistics
  num_threads: auto       # torch CPU threads: auto = half the cores; null = torch's default
  progress: true          # tqdm bar on rank 0

wandb:
  mode: disabled          # disabled | offline | online
  project: synmandex-policy

out_dir: outputs/train/${policy.type}

hydra:
  run:
    dir: ${out_dir}
  output_subdir: .hydra   # the composed config is kept beside the checkpoints
  job:
    chdir: false
