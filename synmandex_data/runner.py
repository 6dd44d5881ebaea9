"""The one runner of per-object generator stages (corpus, sample-prior, retarget, refine, generate).

A stage is a picklable ``job(ref: ObjectRef, seed: int) -> result`` that loads its object with
``ref.load()``, does its work, writes its per-object files with :func:`atomic_write` (so a run
killed at any moment leaves only whole files) and returns a small picklable result.
:func:`run_objects` gives every stage the same contract:

* **objects**: :class:`ObjectSelection` (manifest split / count / ids, or a mesh folder, see
  :func:`synmandex_envs.objects.source.select_objects`) resolves to :class:`ObjectRef` s;
* **skip-if-done**: ``is_done(ref)`` (e.g. :class:`FilesDone`) is asked in the calling process;
  finished objects are not redone unless ``overwrite``;
* **one seed rule**: the job gets :func:`object_seed` ``(cfg.seed, object_id)``, so an object's
  output never depends on which other objects run, in which order or in which worker;
* **skipped objects**: a job that raises one of ``skip_errors`` (:class:`SkipObject`, a mesh that
  cannot be imported, an unknown id, ...) is reported with its reason and the run goes on; any
  other exception is a bug and stops the run;
* **executors**: ``cfg.executor`` names a registered executor (:func:`register_executor`);
  ``local`` runs inline (``workers=1``) or in spawned processes (``workers>1``). An executor is a
  function ``(fn, tasks, cfg) -> iterator of (task index, fn(*task))`` in any order.
"""
from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synmandex_data.config import known_fields
from synmandex_envs.runtime import atomic_write

__all__ = ["RunnerError", "SkipObject", "ObjectRef", "ObjectSelection", "RunConfig", "RunReport", "FilesDone",
           "object_seed", "run_objects", "register_executor", "EXECUTORS", "SKIP_ERRORS", "atomic_write",
           "write_json"]


class RunnerError(RuntimeError):
    """A run that cannot start (bad runner config, unknown executor)."""


class SkipObject(Exception):
    """Raised by a job when its object cannot be used (the message is the reason); the run goes on."""


def _skip_errors() -> tuple[type[BaseException], ...]:
    from synmandex_envs.objects import AssetError, ConvexDecompositionError, ManifestError, MeshImportError

    return (SkipObject, MeshImportError, AssetError, ConvexDecompositionError, ManifestError)


# Errors that mean "this object cannot be imported or used", not "the code is wrong".
SKIP_ERRORS: tuple[type[BaseException], ...] = _skip_errors()


def object_seed(seed: int, object_id: str) -> int:
    """The per-object RNG seed of every stage: ``SeedSequence([seed, *object_id bytes])``, 32 bits."""
    return int(np.random.SeedSequence([int(seed), *str(object_id).encode()]).generate_state(1)[0])


def write_json(path: str | Path, obj: Any, **dumps_kw: Any) -> Path:
    """``json.dumps(obj, **dumps_kw)`` written atomically to ``path``."""
    return atomic_write(path, json.dumps(obj, **dumps_kw))


@dataclass(frozen=True)
class ObjectRef:
    """A picklable handle on one object: a manifest id (``object_dir`` None) or an entry of a mesh folder."""

    object_id: str
    object_dir: str | None = None

    def load(self):
        """The ``ObjectAsset`` (cached per process), see :func:`synmandex_envs.objects.source.load_object`."""
        from synmandex_envs.objects.source import load_object

        return load_object(self.object_id, self.object_dir)


@dataclass
class ObjectSelection:
    """Which objects a stage runs on (config keys ``split``, ``n_objects``, ``object_ids``, ``object_dir``)."""

    split: str | None = "train"
    n_objects: int | None = None
    object_ids: list[str] | None = None
    object_dir: str | None = None

    @classmethod
    def from_config(cls, c: Mapping[str, Any]) -> "ObjectSelection":
        """The four selection keys of a (plain) command config; other keys are ignored."""
        ids = c.get("object_ids")
        return cls(split=c.get("split", "train"), n_objects=None if c.get("n_objects") is None else int(c["n_objects"]),
                   object_ids=None if ids is None else [str(o) for o in ids],
                   object_dir=None if not c.get("object_dir") else str(c["object_dir"]))

    def resolve(self) -> tuple[list[ObjectRef], dict[str, str]]:
        """``(refs, {skipped id: reason})``, see :func:`synmandex_envs.objects.source.select_objects`."""
        from synmandex_envs.objects.source import select_objects

        ids, skipped = select_objects(self.split, self.n_objects, self.object_ids, self.object_dir)
        return [ObjectRef(o, self.object_dir) for o in ids], skipped


@dataclass
class RunConfig:
    """How objects are run: base ``seed``, ``workers`` (processes), ``executor`` name, torch
    ``threads`` per worker (None: leave as is), ``overwrite`` finished objects, ``progress`` bar."""

    seed: int = 0
    workers: int = 1
    executor: str = "local"
    threads: int | None = None
    overwrite: bool = False
    progress: bool = True

    def __post_init__(self):
        if int(self.workers) < 1:
            raise RunnerError(f"workers must be >= 1, got {self.workers}")
        if self.threads is not None and int(self.threads) < 1:
            raise RunnerError(f"threads must be >= 1 or null, got {self.threads}")

    @classmethod
    def from_config(cls, c: Mapping[str, Any]) -> "RunConfig":
        """The runner keys present in a (plain) command config; other keys are ignored."""
        keys = {f for f in cls.__dataclass_fields__ if f in c}
        return cls(**known_fields(cls, {k: c[k] for k in keys}, RunnerError, "runner keys"))


@dataclass
class RunReport:
    """What a run did: ``results`` (object id -> job result, in input order), ``skipped`` (id ->
    reason, selection and job skips), ``done_before`` (finished by an earlier run), ``seconds``
    (id -> wall time of its job)."""

    results: dict[str, Any] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    done_before: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary (no job results): ids run, done before, skipped with reasons, seconds."""
        return {"ran": list(self.results), "done_before": list(self.done_before), "skipped": dict(self.skipped),
                "seconds": {k: round(v, 3) for k, v in self.seconds.items()}}


@dataclass(frozen=True)
class FilesDone:
    """``is_done`` for stages whose finished object is ``<out_dir>/<object_id><suffix>`` for every suffix."""

    out_dir: str
    suffixes: tuple[str, ...] = (".json",)

    def __call__(self, ref: ObjectRef) -> bool:
        return all((Path(self.out_dir) / f"{ref.object_id}{s}").is_file() for s in self.suffixes)


# ----------------------------------------------------------------------------------------- executors
Executor = Callable[[Callable[..., Any], Sequence[tuple], RunConfig], Iterator[tuple[int, Any]]]
EXECUTORS: dict[str, Executor] = {}


def register_executor(name: str, executor: Executor) -> None:
    """Make ``executor`` available as ``RunConfig.executor = name`` (e.g. ``ray``)."""
    EXECUTORS[name] = executor


def set_threads(threads: int | None) -> None:
    """Torch (and OpenMP) threads of this process; None leaves them as they are."""
    if threads is None:
        return
    os.environ["OMP_NUM_THREADS"] = str(int(threads))  # for libraries loaded after this call
    import torch

    torch.set_num_threads(int(threads))


def local_executor(fn: Callable[..., Any], tasks: Sequence[tuple], cfg: RunConfig) -> Iterator[tuple[int, Any]]:
    """Inline for ``workers=1`` (or one task), else a pool of ``workers`` spawned processes
    (spawn: no forked torch / SAPIEN state), each with ``cfg.threads`` torch threads."""
    if int(cfg.workers) == 1 or len(tasks) <= 1:
        set_threads(cfg.threads)
        for i, task in enumerate(tasks):
            yield i, fn(*task)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(int(cfg.workers), mp_context=mp.get_context("spawn"), initializer=set_threads,
                             initargs=(cfg.threads,)) as pool:
        futures = {pool.submit(fn, *task): i for i, task in enumerate(tasks)}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()  # re-raises a worker's error with its traceback
        finally:
            for fut in futures:
                fut.cancel()


register_executor("local", local_executor)


def _guarded(job: Callable[[ObjectRef, int], Any], ref: ObjectRef, seed: int,
             skip_errors: tuple[type[BaseException], ...]) -> tuple[str, Any, float]:
    """Run one job where it is executed; a skip error becomes ``("skipped", reason)`` there, so
    no exception object has to travel back between processes."""
    t0 = time.perf_counter()
    try:
        return "ok", job(ref, seed), time.perf_counter() - t0
    except skip_errors as err:
        return "skipped", f"{type(err).__name__}: {err}", time.perf_counter() - t0


def run_objects(job: Callable[[ObjectRef, int], Any], objects: Sequence[ObjectRef | str], cfg: RunConfig, *,
                is_done: Callable[[ObjectRef], bool] | None = None, skipped: Mapping[str, str] | None = None,
                on_result: Callable[[ObjectRef, Any], None] | None = None, desc: str = "objects",
                skip_errors: tuple[type[BaseException], ...] = SKIP_ERRORS) -> RunReport:
    """Run ``job(ref, object_seed(cfg.seed, ref.object_id))`` for every object not done yet.

    ``objects``: refs (or manifest ids); ``is_done``: asked per object unless ``cfg.overwrite``;
    ``skipped``: objects the selection already excluded (id -> reason), carried into the report;
    ``on_result(ref, result)``: called in this process as each object finishes (completion
    order). Prints one line of counts first and one line per skipped object at the end.
    """
    if cfg.executor not in EXECUTORS:
        raise RunnerError(f"unknown executor {cfg.executor!r}; registered: {sorted(EXECUTORS)}")
    refs = [o if isinstance(o, ObjectRef) else ObjectRef(str(o)) for o in objects]
    report = RunReport(skipped=dict(skipped or {}))
    todo = []
    for ref in refs:
        if not cfg.overwrite and is_done is not None and is_done(ref):
            report.done_before.append(ref.object_id)
        else:
            todo.append(ref)
    print(f"{desc}: {len(refs)} objects, {len(report.done_before)} already done, {len(report.skipped)} skipped, "
          f"{len(todo)} to run ({cfg.executor}, {cfg.workers} worker{'s' if int(cfg.workers) > 1 else ''})",
          flush=True)
    tasks = [(job, ref, object_seed(cfg.seed, ref.object_id), tuple(skip_errors)) for ref in todo]
    done: dict[int, Any] = {}
    bar = _progress(len(tasks), desc, cfg.progress)
    for i, (status, value, seconds) in EXECUTORS[cfg.executor](_guarded, tasks, cfg):
        ref = todo[i]
        report.seconds[ref.object_id] = seconds
        if status == "ok":
            done[i] = value
            if on_result is not None:
                on_result(ref, value)
        else:
            report.skipped[ref.object_id] = value
            print(f"{desc}: skipped {ref.object_id}: {value}", flush=True)
        bar.update(1)
    bar.close()
    report.results = {todo[i].object_id: done[i] for i in sorted(done)}
    for oid, why in (skipped or {}).items():
        print(f"{desc}: skipped {oid}: {why}", flush=True)
    return report


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, desc: str, enabled: bool):
    if not enabled or total == 0:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="obj")

