"""``ibso plan function``: one optimizer on one benchmark function.

    ibso plan function --name rastrigin --dim 30 --optimizer ibso --evals 80000 --seed 1 --json

prints one JSON object (``best``, ``x``, ``n_evals``, ``n_iter``, ``wall_time_s``, ``seed``,
``optimizer``, ``function``, ...); without ``--json`` a short human summary.  The budget is
``--evals`` (exact), ``--iters`` and/or ``--time-limit``, whichever stops first (80,000
evaluations when none is given).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from kernel.files import InputError
from kernel.limits import MAX_EVALS, check_limit

DEFAULT_EVALS = 80_000


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--name", required=True, help="function: sphere .. griewank or f1 .. f10")
    p.add_argument("--dim", default="30", help="number of variables (default 30)")
    p.add_argument("--optimizer", default="ibso", help="registry name (default ibso)")
    p.add_argument(
        "--evals",
        default=None,
        help=f"exact evaluation budget (default {DEFAULT_EVALS:,} when no budget is given)",
    )
    p.add_argument("--iters", default=None, help="iteration budget")
    p.add_argument("--time-limit", default=None, help="wall-clock budget in seconds")
    p.add_argument("--seed", default="0", help="integer seed (default 0); f7's noise uses it too")
    p.add_argument("--preset", default=None, help="optimizer preset (ibso: hybrid, the default, or paper)")
    p.add_argument("--pop-size", default=None, help="population size")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help='hyper-parameter, repeatable (values parsed as JSON: 0.5, true, "clip")',
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def parse_int(text, field: str, low: int = 1, high: int | None = None) -> int:
    """A command-line integer ``>= low``; raises :class:`InputError` naming ``field``."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected an integer, got {text!r}") from None
    if not math.isfinite(value) or value != int(value):
        raise InputError(f"{field}: expected an integer, got {text!r}")
    if value < low:
        raise InputError(f"{field}: must be >= {low}, got {text!r}")
    if high is not None:
        check_limit(int(value), high, field, "evaluations")
    return int(value)


def parse_positive(text, field: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{field}: must be a positive finite number, got {text!r}")
    return value


def parse_sets(items) -> dict:
    """``["step0=0.1", "levy=false"]`` -> ``{"step0": 0.1, "levy": False}``."""
    hyper = {}
    for item in items:
        key, sep, raw = str(item).partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key.isidentifier():
            raise InputError(f"--set: expected KEY=VALUE, got {item!r}")
        raw = raw.strip()
        lowered = {"true": "true", "false": "false", "none": "null", "null": "null"}.get(raw.lower())
        try:
            value = json.loads(lowered or raw)
        except json.JSONDecodeError:
            value = raw  # a bare word is a string
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"--set {key}: value must be finite, got {raw!r}")
        hyper[key] = value
    return hyper


def budget_from_args(args, pop_size: int | None = None):
    """The :class:`~planner.core.termination.Termination` the arguments ask for (validated)."""
    from planner.core.termination import Termination

    evals = None if args.evals is None else parse_int(args.evals, "--evals", high=MAX_EVALS)
    iters = None if args.iters is None else parse_int(args.iters, "--iters")
    time_s = None if args.time_limit is None else parse_positive(args.time_limit, "--time-limit")
    if evals is None and iters is None and time_s is None:
        evals = DEFAULT_EVALS
    if evals is not None and pop_size is not None and pop_size > evals:
        raise InputError(
            f"--pop-size: {pop_size} beetles/particles cannot be evaluated within --evals {evals}"
        )
    return Termination(max_evals=evals, max_iter=iters, max_time_s=time_s)


def make_optimizer(name: str, preset, pop_size, sets):
    """An optimizer by name with its hyper-parameters; bad names and options -> InputError."""
    from planner.optimizers.registry import create, get

    hyper = dict(sets)
    if preset is not None:
        hyper["preset"] = preset
    if pop_size is not None:
        hyper["pop_size"] = pop_size
    try:
        get(name)
    except KeyError as exc:
        raise InputError(f"--optimizer: {exc.args[0]}") from None
    try:
        return create(name, **hyper)
    except TypeError as exc:  # an option the optimizer does not take
        raise InputError(f"--optimizer {name}: bad hyper-parameter ({exc})") from None
    except ValueError as exc:
        raise InputError(f"--optimizer {name}: {exc}") from None


def run(args) -> int:
    from planner.core.functions import get_function

    try:
        fn = get_function(args.name)
    except KeyError as exc:
        raise InputError(f"--name: {exc.args[0]}") from None
    dim = parse_int(args.dim, "--dim", low=fn.min_dim)
    seed = parse_int(args.seed, "--seed", low=0)
    pop = None if args.pop_size is None else parse_int(args.pop_size, "--pop-size")
    opt = make_optimizer(args.optimizer, args.preset, pop, parse_sets(args.set))
    budget = budget_from_args(args, pop)
    problem = fn.problem(dim, noise_seed=seed)
    res = opt.run(problem, budget, rng=seed)
    out = {
        "function": fn.name,
        "alias": fn.alias,
        "dim": dim,
        "optimizer": args.optimizer,
        "preset": getattr(opt, "preset", None),
        "seed": seed,
        "best": res.f if math.isfinite(res.f) else None,
        "x": res.x.tolist(),
        "n_evals": res.n_evals,
        "n_iter": res.n_iter,
        "wall_time_s": res.wall_time_s,
        "stop_reason": res.stop_reason,
        "evals_to_best": res.evals_to_best,
        "optimum": fn.optimum,
        "budget": {
            "max_evals": budget.max_evals,
            "max_iter": budget.max_iter,
            "max_time_s": budget.max_time_s,
        },
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{args.optimizer} on {fn.name} ({fn.alias}, D={dim}, seed {seed}): best {res.f:.6g} "
            f"after {res.n_evals} evaluations, {res.n_iter} iterations, "
            f"{res.wall_time_s:.2f} s ({res.stop_reason})"
        )
    sys.stdout.flush()
    return 0
