# python -m synmandex_data corpus [key=value ...]
# Taxonomy pre-grasp corpus (synmandex_data/human_prior/corpus.py): one <object_id>.npz of
# HumanPreGrasp records per object (+ <object_id>.json statistics), summary.json, gallery.png.
# Read back with synmandex_data.human_prior.corpus.load_corpus(out_dir).
split: train            # manifest split the corpus covers
n_objects: null         # null: the whole split; an int: that many, spread evenly over the (class-sorted) split
object_ids: null        # explicit list of object ids (overrides split / n_objects)
object_dir: null        # a mesh folder instead of the manifest (one object per sub-folder or mesh file)
out_dir: outputs/corpus
seed: 0                 # per object SeedSequence([seed, *object_id bytes]): an object's records do not depend on the others
overwrite: false        # false: objects with a finished <id>.json are skipped (resumable)
workers: 1              # objects synthesized at once in spawned processes
threads: null           # torch threads per process (null: torch's default)
executor: local
gallery:
  enabled: true
  file: gallery.png
  per_type: 3           # panels per grasp type / bimanual role
synth:                  # CorpusConfig (SI units)
  singles_per_type: 6   # one-hand records kept per suitable grasp type and object
  candidates_per_type: 40
  pairs_per_role: 3     # bimanual pairs (two records each) kept per suitable role and object
  candidates_per_role: 16
  approach_speed: 0.15  # m/s: the pre-contact frame is approach_speed * pre_contact_time back along the approach
  pre_contact_time: 0.2 # s (paper Sec. 3.2)
  closing_time: 0.5     # s: fingers close open -> contact in this time; pre-contact re-opens by pre_contact_time / closing_time
  finger_radius: 0.008  # m, skin around finger keypoints (joint centres), scale 1
  palm_radius: 0.011
  contact_tol: 0.003    # m: touching = signed distance <= radius + contact_tol
  table_tol: 0.002      # m the skin may dip below the table plane
  tip_standoff_max: 0.02
  closure_levels: 24
  bisection_steps: 5
  slide_step: 0.006
  n_surface_samples: 20000
  scale_range: [0.92, 1.08]
  amplitude_range: [0.9, 1.1]
  cage_amplitude_range: [0.45, 0.75]
  approach_tilt_deg: 20.0
  roll_jitter_deg: 12.0
  max_approach_up: 0.3  # approach d with d.up above this (coming from under the table) is never drawn
  left_fraction: 0.5
  thumb_up_fraction: 0.8
  wrap_axis_weights: [0.6, 0.2, 0.2]
  min_hand_gap: 0.01    # m skin-to-skin between the two hands of a pair
  device: cpu
