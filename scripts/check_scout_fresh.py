"""Min-max ``scout_fresh`` (0.3, chosen on the shared TSPLIB cases) against 0 on generated
instances nobody tuned on -> results/tours/scout_generated/{scout_fresh.csv,scout_fresh.md}.

Fixed evaluation budgets (the machine's load does not change a run), paired by seed; the gap is
to the best longest route any run found on the case.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from bench_tours import _instance  # noqa: E402

from kernel.cli import write_manifest  # noqa: E402
from kernel.files import atomic_write_text  # noqa: E402
from planner.tours.solve import solve  # noqa: E402

INSTANCES = (
    "gen-uniform-60-s41,gen-uniform-100-s42,gen-uniform-150-s43,"
    "gen-clustered-80-s44,gen-clustered-120-s45,gen-clustered-150-s46"
)


def run(task):
    name, m, fresh, seed, evals = task
    r = solve(
        _instance("", name), "ibso", salesmen=m, objective="minmax", rng=seed, evals=evals, scout_fresh=fresh
    )
    return name, m, fresh, seed, int(r.longest)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "results/tours/scout_generated")
    p.add_argument("--instances", default=INSTANCES)
    p.add_argument("--m", default="3,5")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--evals", type=int, default=2000)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args(argv)
    tasks = [
        (n, int(m), f, s, a.evals)
        for n in a.instances.split(",")
        for m in a.m.split(",")
        for f in (0.0, 0.3)
        for s in range(a.seeds)
    ]
    with ProcessPoolExecutor(a.jobs) as ex:
        res = list(ex.map(run, tasks))
    val = {(n, m, f, s): v for n, m, f, s, v in res}
    rows, pairs = [], []
    for n in a.instances.split(","):
        for m in map(int, a.m.split(",")):
            best = min(v for (n2, m2, _, _), v in val.items() if (n2, m2) == (n, m))
            g = {f: [100 * (val[(n, m, f, s)] / best - 1) for s in range(a.seeds)] for f in (0.0, 0.3)}
            pairs += [np.sign(x - y) for x, y in zip(g[0.3], g[0.0])]
            rows.append(
                f"| {n} | {m} | {np.median(g[0.0]):.2f} | {max(g[0.0]):.2f} | "
                f"{np.median(g[0.3]):.2f} | {max(g[0.3]):.2f} |"
            )
    pairs = np.array(pairs)
    csv = "instance,m,scout_fresh,seed,longest\n" + "".join(f"{n},{m},{f},{s},{v}\n" for n, m, f, s, v in res)
    md = (
        "### scout_fresh 0.3 against 0 on generated min-max instances\n\n"
        f"IBSO, {a.evals} evaluations per run, {a.seeds} seeds, gap (%) of the longest route over "
        "the best any run found on the case; paired by seed.\n\n"
        "| instance | m | 0: median | 0: worst | 0.3: median | 0.3: worst |\n|---|---|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\nPaired runs: 0.3 shorter in {int((pairs < 0).sum())}, equal in "
        f"{int((pairs == 0).sum())}, longer in {int((pairs > 0).sum())} of {pairs.size}.\n"
    )
    a.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(a.out / "scout_fresh.csv", csv)
    atomic_write_text(a.out / "scout_fresh.md", md)
    write_manifest(a.out, "scripts/check_scout_fresh.py", {k: str(v) for k, v in vars(a).items()})
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
