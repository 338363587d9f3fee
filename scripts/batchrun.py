"""A small reusable batch runner for the benchmark scripts.

Benchmark scripts import it (``scripts/`` is on ``sys.path`` when a script runs)::

    from batchrun import add_batch_arguments, make_tasks, run_batch

    tasks = make_tasks([(key, run_one, kwargs, stream), ...], seed=2026)
    records = run_batch(tasks, out_dir / "runs", jobs=args.jobs, scheduler=args.scheduler)

* Each task carries an explicit integer seed: the child ``stream`` of one
  ``numpy.random.SeedSequence(seed)`` (its spawn key is stored too), so no two
  tasks are identical calls (Dask would otherwise merge them) and a task's seed
  does not depend on which other tasks were selected.
* A task runs as ``func(seed=<int>, **kwargs)`` and returns a JSON-able dict.
* One JSON file per task, ``out_dir/<key>.json``, written atomically by the
  parent process: an interrupted batch resumes, skipping the tasks whose file
  exists with the same seed and arguments.
* ``jobs > 1`` runs tasks in a ``concurrent.futures.ProcessPoolExecutor``;
  ``scheduler="tcp://host:8786"`` submits them to a Dask cluster (the ``dask``
  extra).  Results do not depend on where a task ran.
"""
from __future__ import annotations

import importlib
import json
import logging
import re
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from kernel.files import InputError, atomic_write_json

__all__ = ["Task", "make_tasks", "run_batch", "run_task", "add_batch_arguments", "load_records"]

log = logging.getLogger("batchrun")

_KEY = re.compile(r"^[A-Za-z0-9_.=+-]+$")


@dataclass(frozen=True)
class Task:
    """One run: ``func(seed=seed, **kwargs)`` stored as ``<key>.json``.

    Attributes
    ----------
    key : str
        Unique, file-name safe (letters, digits, ``_ . = + -``).
    func : callable or str
        A module-level function, or ``"module:function"``.
    kwargs : dict
        JSON-able keyword arguments.
    seed : int
        Explicit integer seed passed to ``func``.
    stream : int
        Index of the ``SeedSequence`` child the seed came from.
    spawn_key : tuple of int
        That child's spawn key.
    """

    key: str
    func: Callable[..., dict] | str
    kwargs: dict = field(default_factory=dict)
    seed: int = 0
    stream: int = 0
    spawn_key: tuple = ()

    @property
    def func_name(self) -> str:
        if isinstance(self.func, str):
            return self.func
        return f"{self.func.__module__}:{self.func.__qualname__}"


def make_tasks(specs: Iterable[tuple], seed: int) -> list[Task]:
    """Tasks with explicit child seeds of ``SeedSequence(seed)``.

    Parameters
    ----------
    specs : iterable of (key, func, kwargs) or (key, func, kwargs, stream)
        ``stream`` picks the child seed (default: the spec's position), so that,
        e.g., run ``r`` of every optimizer can share stream ``r`` and a subset of
        the tasks keeps the seeds it has in the full batch.
    seed : int
        Root entropy of the batch.

    Returns
    -------
    list of Task
    """
    specs = list(specs)
    streams = [spec[3] if len(spec) > 3 else i for i, spec in enumerate(specs)]
    if any(int(s) != s or s < 0 for s in streams):
        raise InputError("batchrun: streams must be integers >= 0")
    root = np.random.SeedSequence(seed)
    children = root.spawn(max(streams) + 1) if streams else []
    tasks, seen = [], set()
    for spec, stream in zip(specs, streams):
        key, func, kwargs = spec[0], spec[1], dict(spec[2])
        if not _KEY.match(key):
            raise InputError(f"batchrun: task key {key!r} is not file-name safe")
        if key in seen:
            raise InputError(f"batchrun: task key {key!r} appears twice")
        seen.add(key)
        child = children[stream]
        task_seed = int(child.generate_state(1, dtype=np.uint32)[0])
        tasks.append(Task(key, func, kwargs, task_seed, int(stream), tuple(child.spawn_key)))
    return tasks


def _resolve(func) -> Callable[..., dict]:
    if callable(func):
        return func
    module, _, name = str(func).partition(":")
    return getattr(importlib.import_module(module), name)


def run_task(task: Task) -> dict[str, Any]:
    """Run one task here; the record that :func:`run_batch` stores."""
    t0 = time.perf_counter()
    result = _resolve(task.func)(seed=task.seed, **task.kwargs)
    return {"key": task.key, "func": task.func_name, "seed": task.seed, "stream": task.stream,
            "spawn_key": list(task.spawn_key), "kwargs": task.kwargs, "result": result,
            "task_seconds": time.perf_counter() - t0}


def _is_done(task: Task, path: Path) -> bool:
    if not path.is_file():
        return False
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return False
    same = rec.get("seed") == task.seed and rec.get("kwargs") == json.loads(json.dumps(task.kwargs))
    if not same:
        log.warning("batchrun: %s was made with other settings; running it again", path.name)
    return same


def load_records(out_dir, tasks: Iterable[Task] | None = None) -> list[dict]:
    """The stored records: of ``tasks`` (in order) or every ``*.json`` in ``out_dir``."""
    out_dir = Path(out_dir)
    if tasks is None:
        paths = sorted(p for p in out_dir.glob("*.json") if p.name != "manifest.json")
    else:
        paths = [out_dir / f"{t.key}.json" for t in tasks]
    return [json.loads(p.read_text(encoding="utf-8")) for p in paths]


def run_batch(tasks: list[Task], out_dir, jobs: int = 1, scheduler=None,
              progress_every: int = 50) -> list[dict]:
    """Run the tasks whose result file is missing, then return every record in task order.

    Parameters
    ----------
    tasks : list of Task
    out_dir : path
        Folder for the ``<key>.json`` files (created).
    jobs : int
        Worker processes (1: run here, in order).
    scheduler : str or None
        A Dask scheduler address (``tcp://...``); needs ``distributed``.
    progress_every : int
        Log a progress line every this many finished tasks.

    Returns
    -------
    list of dict
        One record per task: ``key``, ``seed``, ``stream``, ``spawn_key``,
        ``kwargs``, ``result``, ``task_seconds``.
    """
    if int(jobs) != jobs or jobs < 1:
        raise InputError(f"batchrun: --jobs must be a positive integer, got {jobs!r}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    todo = [t for t in tasks if not _is_done(t, out_dir / f"{t.key}.json")]
    log.info("batchrun: %d tasks, %d done before, %d to run", len(tasks), len(tasks) - len(todo),
             len(todo))
    n_done = 0

    def store(record):
        nonlocal n_done
        atomic_write_json(out_dir / f"{record['key']}.json", record)
        n_done += 1
        if n_done % progress_every == 0 or n_done == len(todo):
            log.info("batchrun: %d/%d", n_done, len(todo))

    if not todo:
        pass
    elif scheduler:
        _run_dask(todo, scheduler, store)
    elif jobs == 1:
        for task in todo:
            store(run_task(task))
    else:
        with ProcessPoolExecutor(max_workers=int(jobs)) as pool:
            futures = [pool.submit(run_task, t) for t in todo]
            for fut in as_completed(futures):
                store(fut.result())
    return load_records(out_dir, tasks)


def _run_dask(todo: list[Task], scheduler, store) -> None:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise InputError("batchrun: --scheduler needs the dask extra "
                         "(pip install 'ibso-planner[dask]')") from exc
    with Client(scheduler) as client:
        # explicit, distinct keys: Dask must not merge two runs that look alike
        futures = [client.submit(run_task, t, key=f"{t.key}-{t.seed}", pure=False) for t in todo]
        for fut in dask_completed(futures):
            store(fut.result())


def add_batch_arguments(parser) -> None:
    """``--jobs`` and ``--scheduler`` for a benchmark script's parser."""
    parser.add_argument("--jobs", type=int, default=1,
                        help="worker processes (default 1; the machine is shared: keep it small)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on a Dask cluster at this scheduler address (dask extra)")
