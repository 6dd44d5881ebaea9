# Ablation (Tables 5 / 11 "pooled-feature"): max-pooled global point feature + MLP, no action queries;
# robot-aware like pointnet (robot points, joint-state feature beside the pooled one, state-relative location).
# Measured (docs/policy_summary.md, 544 steps on 33 demos): 42.3 % seen (26 ep.), 0 % held-out (8) vs pointnet 38.5 / 25.
defaults:
  - pointnet
  - _self_
type: pooled
readout: pooled
