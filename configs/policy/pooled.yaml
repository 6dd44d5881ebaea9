# Ablation (Tables 5 / 11 "pooled-feature"): max-pooled global point feature + MLP, no action queries;
# robot-aware like pointnet (robot points, joint-state feature beside the pooled one, state-relative location).
defaults:
  - pointnet
  - _self_
type: pooled
readout: pooled
