"""Hostile inputs against every command, as a new user would try them (issue 13).

Each case runs ``python -m ibso ...`` in a fresh process (timeout 120 s) in a scratch folder
holding valid files to mutate, and is *handled* when: the exit code is the expected kind
(non-zero for bad input; 1 for an invalid tour), stderr ends in exactly one line
``ibso: error: ...`` (or, for a verdict, the command's own report), there is no traceback and no
"internal error", and nothing was left behind at the output path the case names (no file, no
``.tmp``).  Writes ``results/trust/hostile.json`` and ``hostile.md`` (the table in
docs/trust.md is generated from it).

Usage: ``nice python scripts/hostile_inputs.py [--out results/trust] [--only SUBSTRING]``
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from kernel.files import atomic_write_json, atomic_write_text  # noqa: E402

SHARED = next((p / "shared" / "tsplib" for p in ([Path(os.environ["IBSO_SHARED"]).parent]
               if "IBSO_SHARED" in os.environ else []) + list(REPO.parents)
               if (p / "shared" / "tsplib").is_dir()), REPO.parent / "shared" / "tsplib")


def setup(tmp: Path) -> dict:
    """Valid files to mutate: a world, a plan, a TSPLIB instance and tours."""
    from worlds import case, save

    save(case("case1"), tmp / "case1.json")
    w = json.loads((tmp / "case1.json").read_text())
    files = {"world": tmp / "case1.json"}
    subprocess.run([sys.executable, "-m", "ibso", "plan", "path3d", "--world", "case1",
                    "--evals", "300", "--seed", "1", "--no-plots", "--out", str(tmp / "p"),
                    "--quiet"], cwd=tmp, check=True, capture_output=True)
    plan = json.loads((tmp / "p" / "plan.json").read_text())
    files["plan"] = tmp / "p" / "plan.json"

    def dump(name, obj):
        (tmp / name).write_text(json.dumps(obj) if not isinstance(obj, str) else obj)
        return str(tmp / name)

    files["world_1e308"] = dump("w1e308.json", {**w, "bounds": {"min": [0, 0, 0],
                                                                 "max": [1e308, 1e308, 1e308]}})
    files["world_bigint"] = dump("wbig.json", json.dumps(w).replace(
        '"safe_distance_m": 10.0', '"safe_distance_m": 12345678901234567890123456789012345678901'))
    files["world_deep"] = dump("wdeep.json", "[" * 100_000 + "]" * 100_000)
    ter = w["terrain"]
    files["world_peak_string"] = dump("wpstr.json", {**w, "terrain": {
        **ter, "peaks": [{**ter["peaks"][0], "h": "60"}] + ter["peaks"][1:]}})
    files["plan_degree_str"] = dump("pdeg.json", {**plan, "degree": "3"})
    files["plan_world_str"] = dump("pws.json", {**plan, "world": "case1"})
    files["plan_world_list"] = dump("pwl.json", {**plan, "world": [1, 2, 3]})
    files["plan_huge_ctrl"] = dump("phuge.json", {**plan, "control_points": [
        [1e300, 1e300, 1e300]] + plan["control_points"][1:]})
    files["plan_nan"] = dump("pnan.json", json.dumps(plan).replace(
        str(plan["control_points"][1][0]), "NaN", 1))
    tsp = (SHARED / "burma14.tsp").read_text()
    files["tsp"] = SHARED / "burma14.tsp"
    files["tsp_1e308"] = dump("c1e308.tsp", tsp.replace("16.47", "1e308", 1))
    n = 30_000
    files["tsp_30000"] = dump("big.tsp", "NAME: big\nTYPE: TSP\nDIMENSION: %d\nEDGE_WEIGHT_TYPE: "
                              "EUC_2D\nNODE_COORD_SECTION\n" % n
                              + "".join(f"{i + 1} {i % 173} {i // 173}\n" for i in range(n)) + "EOF\n")
    explicit = ("NAME: m4\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
                "EDGE_WEIGHT_FORMAT: UPPER_ROW\nEDGE_WEIGHT_SECTION\n{w} 2 3\n4 5\n6\nEOF\n")
    for tag, wgt in (("1e400", "1e400"), ("inf", "inf"), ("40digit", "1" * 40)):
        files[f"tsp_w_{tag}"] = dump(f"m4_{tag}.tsp", explicit.format(w=wgt))
    files["tour_m4"] = dump("m4.tour", "NAME: m4.tour\nTYPE: TOUR\nDIMENSION: 4\nTOUR_SECTION\n"
                            "1\n2\n3\n4\n-1\nEOF\n")
    tour = "NAME: t\nTYPE: TOUR\nDIMENSION: 14\nTOUR_SECTION\n{}\n-1\nEOF\n"
    files["tour_repeat"] = dump("rep.tour", tour.format("\n".join(map(str, [1, 2, 2] + list(range(4, 15))))))
    files["tour_missing"] = dump("miss.tour", tour.format("\n".join(map(str, range(1, 14)))))
    files["tour_range"] = dump("range.tour", tour.format("\n".join(map(str, list(range(1, 14)) + [99]))))
    files["tour_ok"] = dump("ok.tour", tour.format("\n".join(map(str, range(1, 15)))))
    files["tour_garbage"] = dump("garbage.tour", "NAME t\nTOUR_SECTION\nx y z\n")
    files["tour_other"] = SHARED / "ulysses16.opt.tour"
    files["routes_bigint"] = dump("rbig.json", '{"routes": [[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, '
                                  + "1" * 41 + "]]}")
    files["routes_deep"] = dump("rdeep.json", '{"routes": ' + "[" * 50_000 + "]" * 50_000 + "}")
    (tmp / "afile").write_text("x")
    files["afile"] = tmp / "afile"
    (tmp / "adir").mkdir()
    files["adir"] = tmp / "adir"
    (tmp / "badman").mkdir()
    (tmp / "badman" / "manifest.json").mkdir()
    files["badman"] = tmp / "badman"
    return {k: str(v) for k, v in files.items()}


# (command, kind, description, argv with {placeholders}, expected exit: "bad" | "invalid",
#  output path that must not exist afterwards or None)
CASES = [
    ("world check", "overflow", "bounds of 1e308", ["world", "check", "{world_1e308}"], "bad", None),
    ("plan path3d", "overflow", "world with bounds of 1e308",
     ["plan", "path3d", "--world", "{world_1e308}", "--evals", "100", "--out", "{tmp}/o1"], "bad", "{tmp}/o1"),
    ("world check", "overflow", "41-digit integer field", ["world", "check", "{world_bigint}"], "bad", None),
    ("world check", "recursion", "JSON nested 100,000 deep", ["world", "check", "{world_deep}"], "bad", None),
    ("world check", "type", "a string peak height", ["world", "check", "{world_peak_string}"], "bad", None),
    ("world export", "resource", "--spacing 0.001",
     ["world", "export", "{world}", "--format", "obj", "--spacing", "0.001", "--out", "{tmp}/e1"], "bad", "{tmp}/e1"),
    ("world export", "resource", "--spacing 1e-300",
     ["world", "export", "{world}", "--format", "stl", "--spacing", "1e-300", "--out", "{tmp}/e2"], "bad", "{tmp}/e2"),
    ("world export", "non-finite", "--spacing nan",
     ["world", "export", "{world}", "--format", "obj", "--spacing", "nan", "--out", "{tmp}/e3"], "bad", "{tmp}/e3"),
    ("world export", "out", "--out is an existing file",
     ["world", "export", "{world}", "--format", "obj", "--out", "{afile}"], "bad", None),
    ("world generate", "resource", "--peaks 100000",
     ["world", "generate", "--peaks", "100000", "--seed", "1", "--out", "{tmp}/g1.json"], "bad", "{tmp}/g1.json"),
    ("world generate", "absurd", "--safe-distance inf",
     ["world", "generate", "--seed", "1", "--safe-distance", "inf", "--out", "{tmp}/g2.json"], "bad", "{tmp}/g2.json"),
    ("world generate", "argparse", "missing --seed", ["world", "generate", "--out", "{tmp}/g3.json"], "bad", "{tmp}/g3.json"),
    ("verify", "resource", "--speed 1e-6", ["verify", "{plan}", "--speed", "1e-6", "--out", "{tmp}/v1"], "bad", "{tmp}/v1"),
    ("verify", "resource", "--spacing 0.01", ["verify", "{plan}", "--spacing", "0.01", "--out", "{tmp}/v2"], "bad", "{tmp}/v2"),
    ("verify", "non-finite", "--speed inf", ["verify", "{plan}", "--speed", "inf"], "bad", None),
    ("verify", "non-finite", "--accel nan", ["verify", "{plan}", "--accel", "nan"], "bad", None),
    ("verify", "out", "--out is an existing file", ["verify", "{plan}", "--out", "{afile}"], "bad", None),
    ("verify", "type", "plan with a NaN control point", ["verify", "{plan_nan}"], "bad", None),
    ("verify", "overflow", "plan with a 1e300 control point", ["verify", "{plan_huge_ctrl}"], "bad", None),
    ("run", "out", "--out is an existing file", ["run", "--out", "{afile}", "--evals", "50"], "bad", None),
    ("run", "resource", "--evals 1e9", ["run", "--evals", "1e9", "--out", "{tmp}/r1"], "bad", "{tmp}/r1"),
    ("run", "argparse", "--followers ,", ["run", "--followers", ",", "--out", "{tmp}/r2"], "bad", "{tmp}/r2"),
    ("plan export", "type", "a string degree",
     ["plan", "export", "{plan_degree_str}", "--format", "csv", "--out", "{tmp}/x1.csv"], "bad", "{tmp}/x1.csv"),
    ("plan export", "type", "world is a string",
     ["plan", "export", "{plan_world_str}", "--format", "csv", "--out", "{tmp}/x2.csv"], "bad", "{tmp}/x2.csv"),
    ("plan export", "type", "world is a list",
     ["plan", "export", "{plan_world_list}", "--format", "csv", "--out", "{tmp}/x3.csv"], "bad", "{tmp}/x3.csv"),
    ("plan export", "overflow", "a 1e300 control point",
     ["plan", "export", "{plan_huge_ctrl}", "--format", "csv", "--out", "{tmp}/x4.csv"], "bad", "{tmp}/x4.csv"),
    ("plan export", "resource", "--spacing 1e-9",
     ["plan", "export", "{plan}", "--format", "csv", "--spacing", "1e-9", "--out", "{tmp}/x5.csv"], "bad", "{tmp}/x5.csv"),
    ("plan export", "out", "manifest.json in the target folder is a folder",
     ["plan", "export", "{plan}", "--format", "csv", "--out", "{badman}/x.csv"], "bad", "{badman}/x.csv"),
    ("plan path3d", "resource", "--n-ctrl 5000",
     ["plan", "path3d", "--world", "case1", "--n-ctrl", "5000", "--evals", "100", "--out", "{tmp}/o2"], "bad", "{tmp}/o2"),
    ("plan path3d", "resource", "--evals 1e9",
     ["plan", "path3d", "--world", "case1", "--evals", "1e9", "--out", "{tmp}/o3"], "bad", "{tmp}/o3"),
    ("plan path3d", "out", "--out is an existing file",
     ["plan", "path3d", "--world", "case1", "--evals", "100", "--out", "{afile}"], "bad", None),
    ("plan path2d", "resource", "--n-lines 100000",
     ["plan", "path2d", "--world", "2d-a", "--n-lines", "100000", "--evals", "100", "--out", "{tmp}/o4"], "bad", "{tmp}/o4"),
    ("plan path2d", "resource", "--evals 1e9",
     ["plan", "path2d", "--world", "2d-a", "--evals", "1e9", "--out", "{tmp}/o5"], "bad", "{tmp}/o5"),
    ("plan function", "resource", "--evals 1e9",
     ["plan", "function", "--name", "sphere", "--dim", "5", "--evals", "1e9"], "bad", None),
    ("tour validate", "overflow", "an edge weight of 1e400", ["tour", "validate", "{tsp_w_1e400}", "{tour_m4}"], "bad", None),
    ("tour validate", "non-finite", "an edge weight of inf", ["tour", "validate", "{tsp_w_inf}", "{tour_m4}"], "bad", None),
    ("tour validate", "overflow", "a 40-digit edge weight", ["tour", "validate", "{tsp_w_40digit}", "{tour_m4}"], "bad", None),
    ("tour validate", "overflow", "coordinates of 1e308", ["tour", "validate", "{tsp_1e308}", "{tour_repeat}"], "bad", None),
    ("tour validate", "invalid tour", "a repeated city", ["tour", "validate", "{tsp}", "{tour_repeat}"], "invalid", None),
    ("tour validate", "invalid tour", "a missing city", ["tour", "validate", "{tsp}", "{tour_missing}"], "invalid", None),
    ("tour validate", "invalid tour", "an out-of-range city", ["tour", "validate", "{tsp}", "{tour_range}"], "invalid", None),
    ("tour validate", "invalid tour", "another instance's tour (ulysses16 on burma14)",
     ["tour", "validate", "{tsp}", "{tour_other}"], "invalid", None),
    ("tour validate", "unreadable", "a tour file that does not parse", ["tour", "validate", "{tsp}", "{tour_garbage}"], "bad", None),
    ("tour validate", "non-finite", "--optimum nan", ["tour", "validate", "{tsp}", "{tour_ok}", "--optimum", "nan"], "bad", None),
    ("tour validate", "overflow", "a 41-digit city id in a routes file", ["tour", "validate", "{tsp}", "{routes_bigint}"], "invalid", None),
    ("tour validate", "recursion", "routes nested 50,000 deep", ["tour", "validate", "{tsp}", "{routes_deep}"], "bad", None),
    ("tour solve", "absurd", "--seed -1", ["tour", "solve", "{tsp}", "--seed", "-1", "--evals", "100", "--out", "{tmp}/t1.tour"], "bad", "{tmp}/t1.tour"),
    ("tour solve", "non-finite", "--time-limit inf", ["tour", "solve", "{tsp}", "--time-limit", "inf", "--out", "{tmp}/t2.tour"], "bad", "{tmp}/t2.tour"),
    ("tour solve", "resource", "--evals 1e9", ["tour", "solve", "{tsp}", "--evals", "1e9", "--out", "{tmp}/t3.tour"], "bad", "{tmp}/t3.tour"),
    ("tour solve", "resource", "a 30,000-city instance", ["tour", "solve", "{tsp_30000}", "--evals", "100", "--out", "{tmp}/t4.tour"], "bad", "{tmp}/t4.tour"),
    ("tour solve", "out", "--out is an existing folder", ["tour", "solve", "{tsp}", "--evals", "100", "--out", "{adir}"], "bad", None),
    ("ibso", "argparse", "an unknown group", ["nosuch"], "bad", None),
]


def run_case(case, files, tmp: Path, timeout_s: float) -> dict:
    cmd, kind, what, argv, expect, out = case
    subs = {**files, "tmp": str(tmp)}
    argv = [a.format(**subs) for a in argv]
    out_path = Path(out.format(**subs)) if out else None
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("IBSO_DEBUG", None)
    t = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "ibso", *argv], cwd=tmp, env=env,
                           capture_output=True, text=True, timeout=timeout_s)
        rc, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired as exc:
        rc, err = None, (exc.stderr or b"").decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
    dt = time.perf_counter() - t
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    last = lines[-1] if lines else ""
    left = bool(out_path and out_path.exists())
    tmp_left = [str(q) for q in tmp.rglob("*.tmp")]
    problems = []
    if rc is None:
        problems.append(f"ran > {timeout_s:g} s")
    elif expect == "bad" and rc == 0:
        problems.append("exit 0")
    elif expect == "invalid" and rc != 1:
        problems.append(f"exit {rc}, expected 1 (invalid tour)")
    if "Traceback" in err:
        problems.append("traceback")
    if "internal error" in err:
        problems.append("internal error")
    if expect == "bad" and rc not in (None, 0):  # progress lines may come first, one error line
        errs = [ln for ln in lines if ln.startswith("ibso: ")]
        if len(errs) != 1 or not last.startswith("ibso: error: "):
            problems.append("not one 'ibso: error:' line last")
    if left:
        problems.append("output left behind")
    if tmp_left:
        problems.append(".tmp left behind")
    return {"command": cmd, "kind": kind, "input": what, "argv": argv, "exit": rc,
            "message": last[:300], "seconds": round(dt, 2), "handled": not problems,
            "problems": problems}


def to_markdown(rows, meta) -> str:
    n_ok = sum(r["handled"] for r in rows)
    out = [f"# hostile inputs\n\n{meta['date_utc']} UTC, commit {meta['commit']}: {len(rows)} "
           f"tried, {n_ok} handled, {len(rows) - n_ok} not\n",
           "## by command and kind\n", "| command | kind | tried | handled |", "|---|---|---|---|"]
    keys = sorted({(r["command"], r["kind"]) for r in rows})
    for c, k in keys:
        sel = [r for r in rows if r["command"] == c and r["kind"] == k]
        out.append(f"| {c} | {k} | {len(sel)} | {sum(r['handled'] for r in sel)} |")
    out += ["\n## every case\n", "| command | kind | input | exit | handled | what it says |",
            "|---|---|---|---|---|---|"]
    for r in rows:
        msg = r["message"].replace("|", "\\|")
        if len(msg) > 160:
            msg = msg[:157] + "..."
        ok = "yes" if r["handled"] else "**no**: " + ", ".join(r["problems"])
        out.append(f"| {r['command']} | {r['kind']} | {r['input']} | {r['exit']} | {ok} | {msg} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "results" / "trust")
    ap.add_argument("--only", default=None, help="run the cases whose command or input has this")
    ap.add_argument("--timeout", type=float, default=120.0)
    args = ap.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                            text=True).stdout.strip()
    rows = []
    with tempfile.TemporaryDirectory(prefix="ibso-hostile-") as d:
        tmp = Path(d)
        files = setup(tmp)
        for case in CASES:
            if args.only and args.only not in case[0] and args.only not in case[2]:
                continue
            r = run_case(case, files, tmp, args.timeout)
            rows.append(r)
            print(("ok  " if r["handled"] else "BAD ") + f"{r['command']:<14} {r['input']:<45} "
                  f"exit {r['exit']} {r['problems']} {r['message'][:120]}", flush=True)
    meta = {"date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "commit": commit}
    if not args.only:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(args.out / "hostile.json", {**meta, "cases": rows})
        atomic_write_text(args.out / "hostile.md", to_markdown(rows, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
