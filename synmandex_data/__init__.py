"""SynManDex generator: object -> human pre-grasps -> robot seeds -> refined grasps -> rollouts -> dataset.

Commands of ``python -m synmandex_data`` are registered here (name -> "module:function"); each
function takes the composed config of ``configs/data/<name>.yaml``.
"""
from synmandex_data.cli import command

# Stage modules add their commands below as they land.
command("refine", "synmandex_data.grasp.refine:main")
command("corpus", "synmandex_data.human_prior.corpus:main")
command("train-prior", "synmandex_data.human_prior.commands:train_prior")
command("sample-prior", "synmandex_data.human_prior.commands:sample_prior")
command("eval-prior", "synmandex_data.human_prior.commands:eval_prior")
command("filter-corpus", "synmandex_data.human_prior.corpus_filter:main")
command("retarget", "synmandex_data.retarget.commands:main")
command("generate", "synmandex_data.pipeline:main")
command("task-eval", "synmandex_data.tasks.evaluate:main")
command("task-generate", "synmandex_data.tasks.evaluate:main")
command("diversity", "synmandex_data.metrics.commands:main")
