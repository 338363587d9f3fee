"""The batch runner: explicit seeds, one file per run, resume, jobs and Dask give equal results."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def _load(name):
    if name not in sys.modules:  # scripts/ is not a package: load the file as a module
        spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


batchrun = _load("batchrun")

CALLS = []


def noisy_sum(seed, n, scale=1.0):
    """A task whose result depends on its seed and arguments only."""
    CALLS.append(seed)
    x = np.random.default_rng(seed).normal(size=n) * scale
    return {"sum": float(x.sum()), "first": float(x[0])}


def specs(n_tasks=6):
    return [(f"t{i}", noisy_sum, {"n": 3 + i, "scale": 2.0}) for i in range(n_tasks)]


def results(records):
    return [(r["key"], r["seed"], r["result"]) for r in records]


def test_tasks_get_distinct_explicit_child_seeds():
    tasks = batchrun.make_tasks(specs(), seed=42)
    seeds = [t.seed for t in tasks]
    assert len(set(seeds)) == len(seeds)
    assert [t.spawn_key for t in tasks] == [(i,) for i in range(6)]
    child = np.random.SeedSequence(42).spawn(6)[3]
    assert tasks[3].seed == int(child.generate_state(1, dtype=np.uint32)[0])
    assert [t.seed for t in batchrun.make_tasks(specs(), seed=42)] == seeds
    assert [t.seed for t in batchrun.make_tasks(specs(), seed=43)] != seeds


def test_streams_keep_seeds_stable_under_selection():
    full = batchrun.make_tasks([(f"a{r}", noisy_sum, {"n": 2}, r) for r in range(4)]
                               + [(f"b{r}", noisy_sum, {"n": 5}, r) for r in range(4)], seed=7)
    part = batchrun.make_tasks([(f"b{r}", noisy_sum, {"n": 5}, r) for r in (2, 3)], seed=7)
    by_key = {t.key: t.seed for t in full}
    assert [t.seed for t in part] == [by_key["b2"], by_key["b3"]]
    assert by_key["a1"] == by_key["b1"]  # common random numbers across optimizers


@pytest.mark.parametrize("bad", [[("same", noisy_sum, {}), ("same", noisy_sum, {})],
                                 [("a/b", noisy_sum, {})], [("k", noisy_sum, {}, -1)]])
def test_bad_specs_are_refused(bad):
    with pytest.raises(batchrun.InputError, match="batchrun"):
        batchrun.make_tasks(bad, seed=1)


def test_one_file_per_run_and_resume_skips_done_runs(tmp_path):
    tasks = batchrun.make_tasks(specs(), seed=1)
    CALLS.clear()
    first = batchrun.run_batch(tasks[:4], tmp_path)
    assert len(CALLS) == 4 and len(first) == 4
    assert sorted(p.name for p in tmp_path.glob("*.json")) == [f"t{i}.json" for i in range(4)]
    stored = json.loads((tmp_path / "t2.json").read_text())
    assert stored["seed"] == tasks[2].seed and stored["kwargs"] == {"n": 5, "scale": 2.0}
    assert stored["spawn_key"] == [2]
    CALLS.clear()
    again = batchrun.run_batch(tasks, tmp_path)  # an "interrupted" batch resumed
    assert sorted(CALLS) == sorted([tasks[4].seed, tasks[5].seed])
    assert results(again[:4]) == results(first)
    assert [r["key"] for r in again] == [t.key for t in tasks]
    assert not list(tmp_path.glob("*.tmp"))


def test_a_file_made_with_other_settings_is_run_again(tmp_path):
    batchrun.run_batch(batchrun.make_tasks(specs(2), seed=1), tmp_path)
    CALLS.clear()
    other = batchrun.make_tasks([("t0", noisy_sum, {"n": 9, "scale": 2.0})], seed=1)
    rec = batchrun.run_batch(other, tmp_path)
    assert len(CALLS) == 1 and rec[0]["kwargs"]["n"] == 9


def test_same_results_with_one_and_two_jobs(tmp_path):
    tasks = batchrun.make_tasks(specs(), seed=5)
    one = batchrun.run_batch(tasks, tmp_path / "one", jobs=1)
    two = batchrun.run_batch(tasks, tmp_path / "two", jobs=2)
    assert results(one) == results(two)


def test_jobs_must_be_positive(tmp_path):
    with pytest.raises(batchrun.InputError, match="jobs"):
        batchrun.run_batch([], tmp_path, jobs=0)


def test_string_functions_are_resolved(tmp_path):
    tasks = batchrun.make_tasks([("s", "math:gcd", {})], seed=1)
    # math.gcd(seed=...) is not valid: the task function gets its seed by keyword
    with pytest.raises(TypeError):
        batchrun.run_batch(tasks, tmp_path)
    tasks = batchrun.make_tasks([("s", f"{__name__}:noisy_sum", {"n": 2})], seed=1)
    rec = batchrun.run_task(tasks[0])
    assert rec["result"] == noisy_sum(seed=tasks[0].seed, n=2)


def test_local_dask_cluster_gives_the_same_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks = batchrun.make_tasks(specs(4), seed=9)
    local = batchrun.run_batch(tasks, tmp_path / "local")
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        dask = batchrun.run_batch(tasks, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert results(dask) == results(local)
