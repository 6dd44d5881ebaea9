# Ablation (Tables 5 / 11 "pooled-feature"): max-pooled global point feature + MLP, no action queries.
defaults:
  - pointnet
  - _self_
type: pooled
readout: pooled
