# python -m synmandex_data retarget records=outputs/corpus out_dir=outputs/seeds [key=value ...]
# Human pre-grasps -> robot seeds (paper Sec. 3.2 "Mapping to Robot Pre-Grasps", Eq. 2-3, App. B.2):
# g_psi (GeoRT-style, trained once per hand spec and cached) + Eq. 3 wrist/joint alignment in the
# object frame + relaxation toward the open pose. Writes <out_dir>/<object_id>.json RobotSeed lists
# (read by `refine init=seeds seeds_dir=<out_dir>`) and summary.json. Units: m, rad.
records: outputs/corpus      # corpus directory (per-object npz) or one HumanPreGrasp records npz
object_ids: null             # null: every object in the records
n_objects: null              # null: all of them; an int: that many, spread evenly over the sorted ids
object_dir: null             # a mesh folder: only the records of its entries (ids = entry names)
out_dir: outputs/seeds
hands: [xhand_right]         # built-in specs, one per side, as refine's hands; records of other sides are dropped
bimanual: false              # false: one seed per hand; true: only left+right pairs as two-hand seeds
                             #   (needs hands=[xhand_left,xhand_right]); shadow_right works as a hand too
source: human_prior          # provenance source: human_prior | taxonomy | retarget_only | random
seed: 0                      # provenance rng_seed = SeedSequence([seed, *object_id bytes]) (retargeting is deterministic)
device: cpu
threads: 1                   # torch threads per process
workers: 1                   # objects retargeted at once in spawned processes
executor: local
overwrite: false             # false: objects with an existing json are skipped (resumable)
cache_dir: null              # g_psi checkpoints; null: $SYNMANDEX_CACHE_DIR/retarget
real_motion: null            # null: ../shared human keypoint motion when present; false: synthesized only
collision_tol: 0.005         # m, seed self-collision counted in the summary above this depth
geort:                       # GeoRTConfig (synmandex_data/retarget/geort.py)
  steps: 1600
  batch_size: 128
  hidden: [128, 128]         # per-finger MLP widths
  lr: 0.003
  delta_std: 0.05            # finite-difference nudge, palm lengths
  input_frame: mcp           # mcp: fingertip targets, wrist-fixed convention (retarget/tipmetric.py); palm: v1 canonical
  tip_scale: 1.2             # human hand -> robot size factor of the mcp convention
  real_frames: train         # real motion frames that train: train (held-out frames left out) | all | none
  w_tip: 200.0               # fingertip term (palm lengths^2)
  w_dir: 1.0
  w_cov: 20.0
  w_flat: 100.0
  w_pinch: 20000.0
  w_self: 2000.0
  tau_h: 0.03                # m: human thumb-finger tips closer than this are a pinch (Eq. 18)
  tau_r: 0.03                # m: ... and the robot tips are pulled within this
  seed: 0
align:                       # AlignConfig (synmandex_data/retarget/align.py), Eq. 3
  lambda_psi: 0.0005         # m^2/rad^2, pull toward g_psi
  lambda_self: 200.0
  fingertip_weight: 2.0
  palm_weight: 4.0
  scale_anchor: palm         # palm | wrist | none: where the human hand is resized to the robot's palm length
  relax: 0.5                 # blend toward the open pre-grasp pose (0 keeps theta^0)
  iters: 8
seed_filter:                 # SeedFilterConfig (synmandex_data/retarget/seedfilter.py): robot-side check after retargeting
  enabled: true              # the bigger robot hand at the human's pose can start inside the object / under the table
  oversample: 4              # generate / seed_quality draw oversample x n_seeds pre-grasps; n_seeds are kept:
                             #   passing as given first, then repaired, then the least failing
  max_penetration: 0.002     # m, deepest collision sphere inside the object (grid SDF) for a hand to pass
  table_clearance: 0.0       # m, lowest sphere surface above the table for a hand to pass
  repair: true               # top-up: move a failing hand by the smallest passing shift (joints kept) ...
  max_backoff: 0.06          # m, ... back along its palm normal (the approach) up to this
  max_lift: 0.04             # m, ... and up along the table normal up to this
  steps: 13                  # samples per shift axis (13 x 13 grid)
