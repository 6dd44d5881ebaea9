# python -m synmandex_data sample-prior checkpoint=outputs/human_prior/prior.pt split=heldout
# Writes <out_dir>/<object_id>.npz (HumanPreGrasp records, read by `retarget records=<out_dir>`) + summary.json.
checkpoint: outputs/human_prior/prior.pt
split: heldout
n_objects: null         # null: the whole split; an int: that many, spread evenly over the split
object_ids: null        # explicit list (overrides split / n_objects)
object_dir: null        # a mesh folder instead of the manifest (one object per sub-folder or mesh file)
out_dir: outputs/human_prior/samples_${split}
n: 32                   # candidates per object refinement gets (refine init=seeds n_seeds=n)
seed_oversample: 4      # records written = n x this: retarget's seed_filter (retarget.yaml) orders the robot
                        #   seeds passing first, refine reads the first n (1: exactly n records, no headroom)
ddim_steps: 20          # 0 = full ancestral DDPM
temperature: 1.0        # scale of the sampler's noise (start + injected): 1 = the model's distribution, 0 = noise-free;
                        #   0.5 on 8 held-out objects (seed_quality, refine n_contacts 5): FC 64.5 -> 64.5 %, G1 0.0471 -> 0.0436
side: null              # null = any; or left / right
grasp_type: null
hand_role: null
oversample: 8           # draw oversample x n, keep the first n whose keypoints clear the table (the prior does not see it)
frames: 4               # draws split over the object as is and turned half about z, x, y (samples turned back);
                        #   a table-frame checkpoint (train-prior frame=table) turns the rested object about
                        #   the table's up axis instead (0, 180, 90, 270 deg). The frame comes from the checkpoint
table_clearance: 0.008  # m, lowest keypoint above the table at the object's rest pose
seed: 0                 # per object SeedSequence([seed, *object_id bytes]) seeds labels and noise
device: cpu
workers: 1              # objects sampled at once in spawned processes
threads: null           # torch threads per process (null: torch's default)
executor: local
overwrite: false        # false: objects with an existing <id>.npz are skipped (resumable)
bps: {n_points: 1024, radius: 0.2, seed: 0}
