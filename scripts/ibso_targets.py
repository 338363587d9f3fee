#!/usr/bin/env python
"""Issue 14's targets for the default IBSO, read from the benchmark results files.

    .venv/bin/python scripts/ibso_targets.py            # writes results/ibso/targets.md

Reads ``results/bbob/summary.json`` (``scripts/bench_bbob.py``), the ``summary.json`` of
``results/functions/rotated``, ``rotated5k`` and ``rotated20k`` (``scripts/bench_functions.py
--protocol rotated``) and ``results/speed/speed.json`` (``scripts/bench_speed.py``), and writes
one table, target by target, each stated as met or missed, with the figures it rests on, so
that docs/ibso.md and docs/functions.md take it through ``scripts/make_docs.py`` instead of
pasting numbers.  Runs nothing: it costs well under a second.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from kernel.cli import guarded  # noqa: E402
from kernel.files import InputError, atomic_write_text  # noqa: E402

RIVALS = ("pso", "abc", "stoa", "alo", "de")
SMALL = ("pso", "de")


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"ibso_targets: {path}: cannot read ({exc})") from None


def _verdict(ok: bool) -> str:
    return "**met**" if ok else "**missed**"


def bbob_rows(summary: dict, before: str) -> list[tuple[str, str, str]]:
    rows = []
    for dim in ("10", "20"):
        tg = summary.get("targets", {}).get(dim)
        ck = summary.get("checkpoints", {}).get(dim, {})
        if not tg or "ibso" not in ck:
            raise InputError(f"ibso_targets: results/bbob/summary.json: field targets.{dim}: missing")
        ahead = tg["ahead_of"]
        ok = all(ahead.get(r, {}).get("ahead", False) for r in RIVALS)
        lead = ", ".join(f"{r} {v['min_gap']:+.3f}" for r, v in ahead.items())

        def solved(o, m, ck=ck):
            return ck[o]["all"].get(m, {}).get("solved") if o in ck else None

        fig = (
            f"smallest lead over 10^3 D-10^4 D: {lead}; solved at 10^3 D / 10^4 D: "
            f"ibso {solved('ibso', '1000'):.3f} / {solved('ibso', '10000'):.3f}"
        )
        if before in ck:
            fig += f", {before} {solved(before, '1000'):.3f} / {solved(before, '10000'):.3f}"
        rows.append(
            (
                f"bbob D = {dim}: ECDF ahead of PSO, ABC, STOA, ALO, DE at every budget past 10^3 D",
                fig,
                _verdict(ok),
            )
        )
    for dim in ("10", "20"):
        ck = summary["checkpoints"][dim]
        groups = summary["targets"][dim].get("groups_ibso_ahead_of_cma", {})
        won = {m: g for m, g in groups.items() if g}
        fig = "; ".join(f"at {int(m):g} D: {', '.join(g) or 'none'}" for m, g in groups.items())
        if "ipop-cma-es" in ck:
            fig += (
                f" (all functions at 10^4 D: ibso {ck['ibso']['all']['10000']['solved']:.3f}, "
                f"ipop-cma-es {ck['ipop-cma-es']['all']['10000']['solved']:.3f})"
            )
        rows.append(
            (f"bbob D = {dim}: ahead of IPOP-CMA-ES on at least one function group", fig, _verdict(bool(won)))
        )
    return rows


def rotated_rows(root: Path) -> list[tuple[str, str, str]]:
    rows = []
    s = _load(root / "rotated" / "summary.json").get("rotated", {})
    tg = s.get("targets")
    if not tg:
        raise InputError(f"ibso_targets: {root / 'rotated' / 'summary.json'}: field rotated.targets: missing")
    fig = (
        f"{tg['n_first']}/{tg['n_functions']} ({', '.join(tg['ibso_first_among_rivals']) or 'none'}); "
        f"mean rank ibso {s['mean_ranks']['ibso']:.2f}, best rival "
        + min(((r, s["mean_ranks"][r]) for r in tg["rivals"] if r in s["mean_ranks"]), key=lambda t: t[1])[0]
        + f" {min(s['mean_ranks'][r] for r in tg['rivals'] if r in s['mean_ranks']):.2f}"
    )
    rows.append(
        (
            "rotated ten, 80,000 evaluations: first by median among "
            + ", ".join(tg["rivals"])
            + " on >= 8/10",
            fig,
            _verdict(tg["n_first"] >= 8),
        )
    )
    for sub, evals in (("rotated5k", "5,000"), ("rotated20k", "20,000")):
        ranks = _load(root / sub / "summary.json").get("rotated", {}).get("mean_ranks", {})
        if "ibso" not in ranks or any(o not in ranks for o in SMALL):
            raise InputError(
                f"ibso_targets: {root / sub / 'summary.json'}: field rotated.mean_ranks: "
                f"needs ibso, {', '.join(SMALL)}"
            )
        ok = all(ranks["ibso"] < ranks[o] for o in SMALL)
        fig = "mean rank ibso " + f"{ranks['ibso']:.2f}, " + ", ".join(f"{o} {ranks[o]:.2f}" for o in SMALL)
        rows.append((f"rotated ten, {evals} evaluations: mean rank ahead of PSO and DE", fig, _verdict(ok)))
    return rows


def speed_row(speed: dict) -> tuple[str, str, str]:
    try:
        ours, theirs = speed["ibso"]["cpu_us_median"], speed["mealpy-pso"]["cpu_us_median"]
    except KeyError as exc:
        raise InputError(f"ibso_targets: results/speed/speed.json: field {exc}: missing") from None
    ratio = theirs / ours
    fig = (
        f"{ratio:.1f}x (CPU us per evaluation, medians: ibso {ours:.2f}, p95 "
        f"{speed['ibso']['cpu_us_p95']:.2f}; mealpy-pso {theirs:.1f}); final best median ibso "
        f"{speed['ibso']['best_median']:.2e}"
    )
    return ("speed: >= 25x mealpy's PSO per evaluation, side by side", fig, _verdict(ratio >= 25))


def targets_markdown(results: Path, before: str = "ibso-no-local") -> str:
    rows = bbob_rows(_load(results / "bbob" / "summary.json"), before)
    rows += rotated_rows(results / "functions")
    rows.append(speed_row(_load(results / "speed" / "speed.json")))
    lines = [
        "# IBSO against issue 14's targets",
        "",
        "From results/bbob/summary.json, results/functions/{rotated,rotated5k,rotated20k}/"
        "summary.json and results/speed/speed.json (`scripts/ibso_targets.py`); "
        f"`{before}` is the swarm alone (`local=0`), kept for comparison.",
        "",
        "| target (issue 14) | figures | result |",
        "|---|---|---|",
    ]
    lines += [f"| {t} | {f} | {v} |" for t, f, v in rows]
    return "\n".join(lines) + "\n"


@guarded
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", type=Path, default=REPO / "results", help="the results folder")
    ap.add_argument("--out", type=Path, default=None, help="default: RESULTS/ibso/targets.md")
    args = ap.parse_args(argv)
    out = args.out or args.results / "ibso" / "targets.md"
    text = targets_markdown(args.results)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
