# python eval.py checkpoint=PATH split=heldout|seen [num_objects=N] [reference_dataset=PATH open_loop=true]
# Closed-loop receding-horizon rollouts in SynManDex-Lift-v0 (paper App. J.3, Tables 5 and 11).
checkpoint: ???
split: heldout            # heldout | seen (= the manifest's train objects)
objects: null             # a mesh folder: evaluate its entries instead of manifest objects
object_ids: null          # explicit object ids (of the split, or entries of `objects`)
num_objects: null         # first N objects: of reference_dataset's objects in the split when given, else of the split
yaws: null                # table yaws (rad) per object; null: the reference demos' yaws, else [0.0]
episodes_per_yaw: 1
num_envs: 2               # parallel worker envs (one process each on physx_cpu)
execute_steps: 8          # actions executed from each 16-step chunk before re-observing
max_steps: 200            # control steps per episode (20 Hz)
action_mode: mode         # mode | mean | sample of the truncated normal
weights: auto             # auto: the EMA weights when the checkpoint has them (train.ema_decay), else the trained ones | raw | ema
reference_dataset: null   # dataset with demos of the evaluated objects: L2 action error, drift, open loop
open_loop: false          # also replay the reference demos' actions (Table 11 diagnostic row)
closed_loop: true         # false (with open_loop=true): the replay diagnostic only, no policy rollouts
open_loop_hold_steps: 20
object_xy_noise: 0.0      # m, uniform, per episode
object_yaw_noise: 0.0     # rad, uniform, per episode
robot_init_qpos_noise: 0.0  # rad, Gaussian
seed: 0
device: auto
num_threads: auto         # torch CPU threads for the policy (auto: half the cores)
strips: 2                 # PNG frame strips of up to this many successes and this many failures
strip_every: 10           # control steps between strip frames
env_id: SynManDex-Lift-v0
env_kwargs: {}
out_dir: outputs/eval/${split}

hydra:
  run:
    dir: ${out_dir}
  output_subdir: .hydra
  job:
    chdir: false
