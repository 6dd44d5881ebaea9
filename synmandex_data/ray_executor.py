"""``executor=ray``: the runner's per-object jobs as Ray tasks, for users who outgrow one machine.

The job, its object ref and seed travel to a Ray worker exactly as to a local pool process, and
every job writes its own per-object files, so a Ray run produces the same files as a local one.
Connects to ``RAY_ADDRESS`` (or the ``address`` given) when set; otherwise starts a local instance
with ``workers`` CPUs. Each task asks for one CPU. Results arrive in completion order; a task's
exception is re-raised here with its traceback (``ray.get``).
"""
from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from synmandex_data.runner import RunConfig, register_executor, set_threads


def _call(fn: Callable[..., Any], task: tuple, threads: int | None) -> Any:
    set_threads(threads)
    return fn(*task)


def ray_executor(fn: Callable[..., Any], tasks: Sequence[tuple], cfg: RunConfig) -> Iterator[tuple[int, Any]]:
    """Run ``fn(*task)`` for every task on Ray; yields ``(task index, result)`` as tasks finish."""
    import ray

    started_here = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(num_cpus=int(cfg.workers), include_dashboard=False, log_to_driver=False)
        started_here = True
    remote = ray.remote(num_cpus=1)(_call)
    try:
        refs = {remote.remote(fn, task, cfg.threads): i for i, task in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield refs[done[0]], ray.get(done[0])
    finally:
        if started_here:
            ray.shutdown()


register_executor("ray", ray_executor)
