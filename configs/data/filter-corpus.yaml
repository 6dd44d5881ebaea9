# python -m synmandex_data filter-corpus corpus=/work/runs/corpus out_dir=/work/runs/s5/prior11/corpus_fc
# Robot-feasible corpus (synmandex_data/human_prior/corpus_filter.py): every record's human pre-grasp is
# retargeted to the XHand of its side, seed-filtered and refined exactly as the full pipeline treats a prior
# sample (retarget.yaml + refine.yaml defaults, no SAPIEN check), and kept when the refined grasp is in force
# closure. Writes <out_dir>/<object_id>.npz (kept records; `train-prior corpus=<out_dir>` reads it),
# <object_id>.json (every record's outcome: FC, G1, penetration, palm move, ...; marks the object done) and
# summary.json (kept / total per grasp type, role, side, class). Units: m, rad (outcomes in mm / deg).
corpus: outputs/corpus        # corpus directory (one <object_id>.npz per object, the `corpus` command's output)
out_dir: outputs/corpus_fc
object_ids: null              # null: every object of the corpus; a list narrows it
n_objects: null               # null: all; an int: that many spread evenly over the corpus's sorted ids
object_dir: null              # the mesh folder the corpus was made from (null: manifest ids)
allow_heldout: false          # false: a corpus holding held-out objects is refused (evaluation leakage)
seed: 0                       # per object SeedSequence([seed, *object_id bytes]), refine's rule (contact draws)
workers: 1                    # objects judged at once in spawned processes
threads: 1                    # torch threads per process
executor: local
overwrite: false              # false: objects with a finished <id>.json are skipped (resumable)
rekeep_from: null             # a finished run's out_dir: apply filter.keep to its outcomes, refine nothing
progress: true                # tqdm bar over objects
filter:                       # CorpusFilterConfig
  hands: {left: xhand_left, right: xhand_right}   # side -> hand a record is retargeted to and refined with (alone)
  pairs: one_hand             # hands of bimanual pairs: one_hand (judged alone, like single records) | keep | drop
  refine: []                  # overrides of configs/data/refine.yaml, e.g. [optimizer.steps=100]
  retarget: []                # overrides of configs/data/retarget.yaml
  keep:                       # KeepRule: kept when all hold
    min_g1: 0.02              # refined Q1 above this (0: any force closure, Q1 > 0). 250-object corpus, priors of 7500
                              #   steps, full row on all 62 held-out objects x 32 (benchmarks/seed_quality.py): 0.0 (1230
                              #   records kept) FC 63.7 % / G1 0.0508, 0.02 (1039) 66.3 % / 0.0526, Optimization-only 59.6 % /
                              #   0.0507 (docs/refine_heldout_summary.md "Re-keeping the filtered corpus by G1")
    max_palm_move: null       # m, refined palm centre from the retargeted human pose (repair + refinement; null: any)
    seed_filter: true         # the retargeted seed passed retarget.seed_filter (as given or repaired)
  device: cpu
