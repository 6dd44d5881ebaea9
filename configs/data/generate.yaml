# python -m synmandex_data generate [key=value ...]
# Object -> seeds -> refined grasps -> IK + planned approach + close/squeeze/lift rollouts in
# SynManDex-Lift-v0 -> LeRobot v3 dataset at <out_dir>/dataset (paper Sec. 3.2-3.3, Eq. 6-8, Alg. 1).
# Resumable: one shard per finished object in <out_dir>/shards; the dataset is rebuilt from all shards.
defaults:
  - refine@refine
  - retarget@retarget
  - _self_

objects: {split: train, n_objects: 3, object_ids: null, object_dir: null}   # object_dir: a mesh folder (one object per sub-folder / file)
source: random            # human_prior | random (Optimization-only) | retarget_only (seeds not refined) | taxonomy (corpus synthesizer, no checkpoint)
hands: [xhand_right]      # one hand (unimanual, the other arm stays home) or [xhand_left, xhand_right]
n_seeds: 48               # candidates per object (the paper's budget is 240)
prior: {checkpoint: outputs/human_prior/prior.pt, bps: {n_points: 1024, radius: 0.2, seed: 0}, ddim_steps: 20,
        taxonomy: null,   # taxonomy: CorpusConfig overrides for source=taxonomy (null: its defaults)
        grasp_type: null} # null: the checkpoint's label mix; or one of human_prior.records.GRASP_TYPES. power_wrap on 24
                          #   train objects x 48 (FC-filtered prior): palm touches 32 -> 100 % of demos, but 148 -> 66
                          #   episodes (lift 57.8 -> 26.9 % of executed); the pooled policy trained on them: 57/112 held-out
                          #   successes vs 55/112 from random demos, 23/56 from all labels (docs/policy_summary.md section M)
execute:
  object_xy: [0.0, 0.0]   # where the object rests on the table (world, m)
  yaws: [0.0, 0.5236, 1.0472, 1.5708, 2.0944, 2.618, 3.1416, -2.618, -2.0944, -1.5708, -1.0472, -0.5236]  # candidate table yaws (rad)
  ik_yaws: 3              # per grasp, IK tries the 3 yaws ranked first by closed-form UR5e reachability + collision, until one is valid
  max_rollouts: 12        # statically admitted grasps executed per object, best G1 first (null: all)
  num_points: 2048        # synthetic point cloud per frame
  record: true
  object_points: 512      # object surface points for the arm-object collision checks
  dt: 0.05                # s, control period (the env's 20 Hz)
  ik: {variant: full, num_seeds: 240}
  planner: {planner: RRTConnect, time_limit_s: 2.0, max_joint_vel: 1.0, max_joint_acc: 2.0, seed: 1}
  phases: {pregrasp_offset: 0.06, pregrasp_steps: 16, close_steps: 32, squeeze_steps: 12, squeeze_delta: 0.2,
           lift_steps: 32, lift_height: 0.15, hold_steps: 16,
           # as in task-eval.yaml: the open hands kept >= 1 cm off the object along the planned approach (the
           # sphere model's object check covers arm links only; knocked-over approaches measured hand
           # clearance -0.8 / -2.3 cm), and a pre-grasp too close for that retried 3 cm farther back, up to 12 cm
           approach_hand_clearance: 0.01, pregrasp_offset_max: 0.12, pregrasp_offset_step: 0.03}
  appearance: false       # Table 13 per-episode object HSV / table RGB / roughness randomization (visual only: the synthetic cloud ignores it)
  admission: {lift_threshold: 0.10, disturb_translation: 0.01, disturb_rotation: 0.1745, slip_rise: 0.02}
pairing:                  # arm-aware seed and keyframe choice (synmandex_data/execute/pairs.py): two-hand runs, and reach_seeds for one hand
  mode: joint             # joint: n_seeds bimanual seeds refined together (inter-hand term on; the paper's protocol) |
                          # arm_aware: n_seeds left + n_seeds right one-hand grasps, paired where BOTH arms reach them
                          # (closed-form branches per yaw, merged-configuration collision + hand clearance, then two-hand IK;
                          # held-out 8 x (16 + 16): 0 episodes, the one-hand grasps' fingers overlap on small objects)
  branches: 2             # closed-form UR5e branches per grasp and yaw tried in the pre-pairing (nearest home first)
  rounds: 2               # matching rounds (hands of pairs that IK rejects are matched again)
  hand_margin: 0.005      # m, least clearance between the two hands' collision spheres
  arm_seeds: true         # two-hand random seeds drawn toward their own arm: wrist rolled toward its UR5e shoulder +-
                          # refine.init_random.roll_jitter_deg, side jobs on their arm's y half (either mode; one-hand runs unchanged)
                          # (held-out 8 x 16, joint: IK 4.7 -> 25.8 % of executed, 1 -> 11 episodes; docs/generate_heldout_summary.md)
  seeds: arm_aware        # joint mode, human_prior seeds: index (i-th left + i-th right sample) | arm_aware
                          # (seed_oversample x n_seeds retargeted per side, paired where both arms reach, then refined together;
                          # held-out 8 x 16: IK 11.3 -> 35.3 % of executed, 5 -> 17 episodes)
  seed_oversample: 8      # prior draws per kept pair and side (replaces retarget.seed_filter.oversample for these seeds;
                          # held-out 8 x 16: 4 -> 8 gives IK 35.3 -> 59.3 %, lift 16.7 -> 28.3 % of executed, 17 -> 32 episodes,
                          # seed stage 69 -> 179 s, admitted episodes per wall hour unchanged; run P4)
  reach_seeds: true       # one-hand runs, human_prior / retarget_only seeds: seed_oversample x n_seeds drawn, the n_seeds
                          # whose own arm has a collision-free closed-form branch at some yaw kept first (held-out 8 x 32,
                          # runs H2 -> H3: IK 56.4 -> 87.0 %, lift 26.7 -> 46.9 % of executed, 44 -> 83 episodes,
                          # 309 -> 384 admitted episodes per wall hour at load ~5; random seeds: reach_random)
  reach_random: true      # one-hand runs, random seeds: the same reach choice (seed_oversample x n_seeds random draws), refined
                          # unprepared (held-out 8 x 32, G3 -> G4: IK 51.3 -> 80.5 %, lift 29.7 -> 53.0 % of executed,
                          # 47 -> 87 episodes, 319 -> 433 s); false = the paper's Optimization-only seeds (n_seeds drawn, refined)
out_dir: outputs/generate
repo_id: synmandex/generated
strips: 3                 # PNG frame strips of the first admitted episodes
seed: 0
workers: 1                # objects run at once in separate processes (2 uses both cores here)
executor: local           # local | ray
threads: 1
overwrite: false
device: cpu
