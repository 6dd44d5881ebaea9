# Full point-cloud chunk policy (paper Sec. 3.3, App. J, Table 14): scene + robot points,
# PointNet++ set abstraction, H action queries with one-way attention, truncated-normal head.
# Units: metres for radii (the encoder sees metric, centred world-frame points), rad for actions.
type: pointnet
horizon: 16
action_dim: 36
state_dim: 36
num_points: 2048          # points the encoder consumes (the dataset's clouds are resampled to this)
use_robot_points: true
readout: queries
use_state: true           # proprioception: the 36-D joint state as one more token (paper: "visual geometry and proprioception")
loc_param: state          # state: TN location = normalized current joints + learned offset; absolute: the head alone
loc_margin: 0.1           # state + loc_in_box: location softly bounded to the joint box widened by 10 % of each range
state_in_queries: false   # also add the state feature to every action query (overfit 150 steps: 0.29 vs 0.35 rad)
pool_in_queries: false    # add Linear(LayerNorm(max-pooled point tokens)) to every query; measured (policy_summary L): 7+11 vs 6+13 of 28
# Measured (docs/policy_summary.md): absolute loc, no state: 0 % closed loop; state loc + state token, 4 epochs on
# 33 demos (544 steps, batch 32, lr 1e-3, 34 min on 2 CPU cores): 38.5 % seen (26 episodes), 25 % held-out (8).
# Session 2 (state_in_queries=true, cosine lr, 82 human-prior demos): 1200 steps 45 % seen (20), 25 % held-out (28);
# Table 5 human_prior vs random not separated (11/56 each over 600 + 1200 steps); overfit 32 frames: 0.066 rad.
d_model: 128
levels:                   # set-abstraction levels: FPS centres, ball radius (m), neighbours, shared MLP
  - {npoint: 256, radius: 0.06, nsample: 16, mlp: [32, 32, 64]}
  - {npoint: 64, radius: 0.15, nsample: 16, mlp: [64, 64, 128]}
fps_backend: auto         # auto: fpsample on CPU tensors when installed, torch otherwise (always torch on CUDA)
readout_layers: 2
num_heads: 4
pooled_hidden: 512        # used by the pooled variant only
min_scale: 0.05           # floor of the predicted sigma, in units of the training actions' std
loc_in_box: true          # the TN location stays inside the joint limits (targets sit at limits, e.g. open fingers)
action_std_floor: 0.05    # rad: joints that barely move are normalized by at least this std
