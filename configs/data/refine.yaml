# python -m synmandex_data refine split=heldout n_objects=3 hands=[xhand_right] n_seeds=240 init=random
# Force-closure refinement (paper Sec. 3.2, Eq. 4-5; Table 2; App. B.3, H.1). Units: m, rad.
# Objects (synmandex_envs.objects.source.select_objects): manifest split / count / ids, or a mesh folder.
split: heldout
n_objects: 3              # null = every object of the split (spread evenly over the manifest otherwise)
object_ids: null          # explicit list overrides split / n_objects
object_dir: null          # a mesh folder (one object per sub-folder or mesh file, e.g. ../shared/objects/dexycb);
                          #   ids are the entry names; objects that cannot be imported are skipped with their reason
hands: [xhand_right]      # one spec (unimanual) or [xhand_left, xhand_right] (bimanual)
n_seeds: 240
init: random              # random (Optimization-only baseline) | seeds (RobotSeed json per object)
seeds_dir: null           # for init=seeds: <seeds_dir>/<object_id>.json
seed: 0                   # base seed; each object's RNG seed is SeedSequence([seed, *object_id bytes])
table: true               # false: the object floats at its rest pose (no table term; results tagged _notable)
device: cpu
threads: 1                # torch threads per process (2 shared cores here: 1 avoids oversubscription)
workers: 1                # objects refined at once in separate processes (2 uses both cores here)
executor: local           # synmandex_data.runner executor (local: inline or a process pool)
overwrite: false          # false: objects with a finished <tag>/<id>.npz + .json are skipped (resumable)
out_dir: outputs/refine
object_points: 256        # object surface samples for the object-in-hand term
sdf: {resolution: 40, padding: 0.03, tolerance: 1.0}   # grid SDF; exact fallback off (tolerance >> voxel)
init_random: {distance_min: 0.02, distance_max: 0.05, jitter_deg: 20.0, joint_noise: 0.15, min_point_height: 0.01,
              oversample: 16, table_clearance: 0.0,
              # arm-aware draws (grasp/init.py; generate pairing.arm_seeds sets reach_from / side_halves): wrist rolled
              # toward reach_from[side] (table frame, m) +- roll_jitter_deg; side_cone_deg: hull normals within it of +-y
              reach_from: null, roll_jitter_deg: 45.0, side_halves: false, side_cone_deg: null}
# init_seeds: how given seeds (init=seeds, generate source=human_prior / taxonomy) are treated before
# refinement (grasp/init.py SeedPrepConfig): joints blended toward the open pose by `open`, wrist slid
# (orientation kept) along the palm normal (slide: normal) or toward the nearest surface sample
# (slide: nearest) to a clear palm stand-off in [distance_min, distance_max] m. Random seeds never pass here.
# init_seeds.reg: Eq. 4's w_r ||q - q_init||^2 weight while given seeds refine (null: energy.weights.reg),
# applied with or without `enabled`. Prior row, 8 objects, n_contacts 5 (baseline 64.5 % FC / G1 0.0471):
# reg 2 -> 60.9 / 0.0456, reg 10 -> 55.5 / 0.0387 (joints held near the human's: dq 0.33 -> 0.22 rad), so null.
init_seeds: {enabled: false, open: 1.0, slide: normal, distance_min: 0.02, distance_max: 0.05, clearance: 0.0,
             max_shift: 0.08, shift_samples: 65, reg: null}
energy:
  # Collision terms weigh ~2.7x the contact pull (an L1 distance, so pads reach the surface
  # instead of stalling mm away); measured on 8 train objects x 60 seeds: FC 20.7 -> 41.7 %,
  # contact 57.2 -> 90.0 %, penetration 0.83 -> 0.46 mm against the earlier weights; 300 steps
  # instead of 200 then gave FC 42.1 -> 45.2 % (500 steps: no further gain on the hard objects).
  weights: {penetration: 4000.0, object_in_hand: 1200.0, self_collision: 4000.0, table: 4000.0, contact: 1500.0,
            align: 1.0, force_closure: 30.0, joint_limits: 100.0, reg: 0.0, inter_hand: 4000.0, closure: 0.0}
  options: {table_margin: 0.0, near_margin: 0.005, fc_model: friction, mu: 0.5, min_force: 0.2, fc_iters: 30,
            closure_cap: 0.01, penetration_knee: 0.0}
  # penetration_knee 0.005 (depth x costs x (1 + x / 0.005)) halves thin-wall penetration (vase,
  # pitcher, mug, bowl: 1.99 -> 0.90 mm) but costs 2-6 points of FC, so it is off by default.
# proposals: contact sets tried per seed at each resampling (the best of them and the current set
# is kept). On 40 train objects x 60 seeds: FC 55.5 % (1) -> 58.3 % (4) / 58.9 % (8) / 58.0 % (16),
# contact 97.0 -> 97.8 %; 4 costs ~3 % of the throughput (within run-to-run noise).
# n_contacts 6 (the thumb + every other region, a random pad of each) instead of 5, held-out XHand, 32
# candidates/object (benchmarks/seed_quality.py, docs/refine_heldout_summary.md "Seed-aware refinement"):
# FC % / G1, random -> prior rows: 8 objects 62.5 / 0.0514, 64.5 / 0.0471 -> 65.2 / 0.0609, 66.8 / 0.0546;
# 16 objects 52.9 / 0.0369, 48.6 / 0.0309 -> 54.3 / 0.0438, 53.7 / 0.0406; bimanual 8 objects 80.5 / 0.1078,
# 84.4 / 0.0998 -> 84.8 / 0.1232, 87.9 / 0.1114 (penetration +0.02-0.08 mm).
# contact_init: the first contact set, random, nearest (the pads the seed brings nearest the surface) or
# regions (the nearest regions, random pads); keep_regions: proposals only swap pads within the chosen
# regions; seeded: overrides of optimizer keys for given (retargeted human) seeds, never applied to random
# seeds (grasp/optimizer.py OptimizerConfig). For the prior row (8 objects, n_contacts 5; baseline 64.5 % /
# G1 0.0471): seeded.contact_init=nearest 50.4 / 0.0312, regions 59.4 / 0.0429, so both stay off.
optimizer: {steps: 300, lr_pos: 0.002, lr_rot: 0.01, lr_joint: 0.03, lr_final_frac: 0.05, collision_start: 0.1,
            ramp_frac: 0.3, n_contacts: 6, resample_every: 10, resample_until: 0.6, patience: 25, tol: 0.001,
            close_frac: 0.3, close_weight: 100.0, seed: 0, proposals: 4, contact_init: random, keep_regions: false,
            seeded: {contact_init: random, keep_regions: false}}
metrics: {mu: 0.5, n_edges: 8, contact_threshold: 0.005, min_regions: 3, exact_band: 0.003, workers: 1}
admission: {max_penetration: 0.002, max_table: 0.001, max_self: 0.001}
stability: {enabled: false, top_k: 3, slip_threshold: 0.02, squeeze: 0.15, accel: 9.81, steps: 120, timestep: 0.004167}
gallery: {enabled: true, top_k: 4}
