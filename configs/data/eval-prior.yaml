# python -m synmandex_data eval-prior reference=<held-out corpus dir, e.g. from: corpus split=heldout out_dir=outputs/corpus_heldout>
checkpoint: outputs/human_prior/prior.pt
corpus: outputs/corpus
object_dir: null        # mesh folder the records' objects come from (null: manifest ids)
reference: outputs/corpus_heldout
n: 32
ddim_steps: 20
seed: 0
device: cpu
bps: {n_points: 1024, radius: 0.2, seed: 0}
