"""Validation of TSP tours and single-depot MTSP route sets, lengths, known optima and gaps.

A solution is a list of routes of 0-based city ids *without* the depot; a TSP tour is the one
route of all other cities, closed through the depot.  Every route's length is
``d(depot, r[0]) + sum d(r[k], r[k+1]) + d(r[-1], depot)``; min-sum is the total, min-max the
longest route.

Inputs accepted by :func:`read_solution`: TSPLIB ``.tour`` files (1-based, ``-1`` terminated),
LKH-3 MTSP tours (``DIMENSION = n + m - 1``; ids ``n+1 .. n+m-1`` are copies of the depot) and
JSON ``{"routes": [[...], ...]}`` (1-based; a route may start and/or end with the depot).

Known values: the published TSPLIB 95 optima (Reinelt) and the LKH-3 best-known MTSP values
(Helsgaun; TSPLIB integer distances, depot = node 1, every salesman visits >= 1 city) for the
instances of ``../shared``; they are heuristic best-known values for MTSP, not proven optima.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from kernel.files import InputError
from planner.tours.tsplib import Instance, parse_tour

__all__ = [
    "Validation",
    "validate_routes",
    "validate_tour",
    "read_solution",
    "route_lengths",
    "tour_length",
    "tour_lengths",
    "known_value",
    "gap_percent",
    "split_at_depots",
    "TSP_OPTIMA",
    "MTSP_BEST_KNOWN",
]

TSP_OPTIMA = {
    "burma14": 3323,
    "ulysses16": 6859,
    "ulysses22": 7013,
    "bayg29": 1610,
    "bays29": 2020,
    "dantzig42": 699,
    "att48": 10628,
    "eil51": 426,
    "berlin52": 7542,
    "st70": 675,
    "eil76": 538,
    "pr76": 108159,
    "rat99": 1211,
    "kroA100": 21282,
    "eil101": 629,
    "lin105": 14379,
    "ch130": 6110,
    "ch150": 6528,
    "kroA200": 29368,
    "a280": 2579,
    "pcb442": 50778,
    "pr1002": 259045,
    "vm1084": 239297,
    "rl1304": 252948,
    "pr2392": 378032,
    "pcb3038": 137694,
}

# LKH-3 best-known values, (minsum m=3, 5, 10, 20), (minmax m=3, 5, 10, 20); None = not given.
_LKH3 = {
    "burma14": ((3547, 3987, 7417, None), (1932, 1932, 1932, None)),
    "ulysses16": ((7112, 7682, 12308, None), (None, 4628, 4628, None)),
    "ulysses22": ((7259, 7843, 11206, 23532), (4628, 4628, 4628, 4628)),
    "bayg29": ((1718, 1870, 2518, 4679), (663, 547, 532, 532)),
    "bays29": ((2139, 2350, 3230, 5984), (838, 698, 684, 684)),
    "dantzig42": ((703, 768, 1162, 2439), (381, 367, 367, 367)),
    "att48": ((11014, 11729, 14950, 25319), (4636, 4324, 4324, 4324)),
    "eil51": ((443, 468, 577, 886), (159, 118, 112, None)),
    "berlin52": ((7735, 8124, 9345, 13045), (3070, 2440, 2440, 2440)),
    "st70": ((689, 729, 887, 1372), (281, 223, 210, 210)),
    "eil76": ((555, 575, 660, 928), (193, 142, 126, 126)),
    "pr76": ((111056, 120294, 156861, 259777), (44775, 38144, 37972, 37972)),
    "rat99": ((1269, 1355, 1689, 2740), (516, 448, 435, 435)),
    "kroA100": ((22059, 23139, 27136, 40134), (8040, 6178, 5396, 5396)),
    "eil101": ((646, 674, 762, 1020), (224, 147, 113, 113)),
    "lin105": ((14741, 15652, 19662, 32297), (6960, 6378, 6378, 6378)),
    "ch130": ((6296, 6568, 7412, 9831), (2217, 1528, 1184, 1178)),
    "ch150": ((6571, 6652, 7327, 9506), (2402, 1742, 1554, 1554)),
    "kroA200": ((29538, 29916, 32612, 41439), (10693, 7413, 6224, 6224)),
    "a280": ((2645, 2748, 3095, 4050), (968, 726, 609, 612)),
    "pcb442": ((50966, 51373, 53351, 61079), (17418, 11564, 8815, 8808)),
}
_M_COLUMNS = (3, 5, 10, 20)
MTSP_BEST_KNOWN = {
    (name, m, obj): vals[o][k]
    for name, vals in _LKH3.items()
    for o, obj in enumerate(("minsum", "minmax"))
    for k, m in enumerate(_M_COLUMNS)
    if vals[o][k] is not None
}

OBJECTIVES = ("minsum", "minmax")


def known_value(name: str, salesmen: int = 1, objective: str = "minsum") -> int | None:
    """The published optimum (TSP) or LKH-3 best-known value (MTSP), or None."""
    if salesmen == 1:
        return TSP_OPTIMA.get(name)
    return MTSP_BEST_KNOWN.get((name, salesmen, objective))


def gap_percent(value: float, reference: float | None) -> float | None:
    """``100 (value - reference) / reference``, None without a reference."""
    if reference is None or reference == 0:
        return None
    return 100.0 * (value - reference) / reference


def tour_length(D: np.ndarray, tour) -> int:
    """Closed length of one 0-based tour ``(n,)``."""
    t = np.asarray(tour, dtype=np.intp)
    return int(D[t, np.roll(t, -1)].sum())


def tour_lengths(D: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Closed lengths of a population of 0-based tours.

    Parameters
    ----------
    D : ndarray, shape (n, n)
    P : ndarray of int, shape (S, n)

    Returns
    -------
    ndarray, shape (S,)
    """
    P = np.asarray(P, dtype=np.intp)
    return D[P, np.roll(P, -1, axis=1)].sum(axis=1)


def route_lengths(D: np.ndarray, routes, depot: int = 0) -> np.ndarray:
    """Length of each route closed through ``depot`` (0-based ids; empty route = 0)."""
    out = np.zeros(len(routes), dtype=D.dtype)
    for k, r in enumerate(routes):
        if len(r):
            seq = np.concatenate(([depot], np.asarray(r, dtype=np.intp), [depot]))
            out[k] = D[seq[:-1], seq[1:]].sum()
    return out


def split_at_depots(seq, is_depot) -> list[list[int]]:
    """Cut a cyclic sequence at its depot entries: the routes between consecutive depots."""
    seq = list(seq)
    starts = [k for k, v in enumerate(seq) if is_depot(v)]
    if not starts:
        return [seq]
    rot = seq[starts[0] :] + seq[: starts[0]]
    routes, cur = [], None
    for v in rot:
        if is_depot(v):
            if cur is not None:
                routes.append(cur)
            cur = []
        else:
            cur.append(v)
    routes.append(cur)
    return routes


@dataclass
class Validation:
    """The verdict on one solution; ``routes`` and ids in messages are 1-based."""

    valid: bool
    errors: list[str]
    routes: list[list[int]]
    route_lengths: list[int]
    length: int | None
    longest: int | None
    objective: str
    salesmen: int
    depot: int
    optimum: float | None
    gap_percent: float | None
    instance: str = ""
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(d.pop("extra"))
        return d


def _ranges(ids) -> str:
    ids = sorted(ids)
    shown = ", ".join(str(i) for i in ids[:20])
    return shown + (f", ... ({len(ids)} in all)" if len(ids) > 20 else "")


def validate_routes(
    inst: Instance,
    routes,
    salesmen: int | None = None,
    depot: int = 1,
    objective: str = "minsum",
    min_size: int | None = None,
    max_size: int | None = None,
    optimum: float | None = None,
) -> Validation:
    """Check a route set against ``inst`` and measure it.

    Parameters
    ----------
    inst : Instance
    routes : list of list of int
        1-based city ids per route; the depot may open and/or close a route (it is stripped).
    salesmen : int, optional
        Expected number of routes (default: as many as given).
    depot : int
        1-based depot id.
    objective : {"minsum", "minmax"}
        Which value the gap refers to.
    min_size, max_size : int, optional
        Bounds on the number of cities per route (depot excluded).
    optimum : float, optional
        Reference value; default :func:`known_value` for the instance name.

    Returns
    -------
    Validation
        ``valid`` False with every reason in ``errors``; lengths are computed when all ids are
        in range.
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    n = inst.dimension
    if not 1 <= depot <= n:
        raise InputError(f"depot {depot} outside 1..{n}")
    errors: list[str] = []
    clean: list[list[int]] = []
    for k, r in enumerate(routes, 1):
        r = [int(v) for v in r]
        if len(r) > 1 and r[0] == depot and r[-1] == depot:
            r = r[1:-1]
        elif r and r[0] == depot:
            r = r[1:]
        elif r and r[-1] == depot:
            r = r[:-1]
        if depot in r:
            if len(routes) == 1 and r.count(depot) == 1:  # a TSP tour starting elsewhere
                i = r.index(depot)
                r = r[i + 1 :] + r[:i]
            else:
                errors.append(f"route {k} visits the depot {depot} inside the route")
                r = [v for v in r if v != depot]
        clean.append(r)
    m = len(clean)
    if salesmen is not None and m != salesmen:
        errors.append(f"{m} routes, expected {salesmen}")
    flat = [v for r in clean for v in r]
    out_of_range = sorted({v for v in flat if not 1 <= v <= n})
    if out_of_range:
        errors.append(f"ids outside 1..{n}: {_ranges(out_of_range)}")
    counts = np.bincount([v for v in flat if 1 <= v <= n], minlength=n + 1)
    dups = [int(v) for v in np.flatnonzero(counts > 1) if v != depot]
    if dups:
        errors.append(
            "cities visited more than once: "
            + ", ".join(f"{v} ({counts[v]}x)" for v in dups[:20])
            + (" ..." if len(dups) > 20 else "")
        )
    missing = [int(v) for v in np.flatnonzero(counts[1:] == 0) + 1 if v != depot]
    if missing:
        errors.append(f"cities never visited: {_ranges(missing)}")
    for k, r in enumerate(clean, 1):
        if not r and (m > 1 or n > 1):
            errors.append(f"route {k} is empty")
        if min_size is not None and r and len(r) < min_size:
            errors.append(f"route {k} has {len(r)} cities, fewer than --min-size {min_size}")
        if max_size is not None and len(r) > max_size:
            errors.append(f"route {k} has {len(r)} cities, more than --max-size {max_size}")
    lengths: list[int] = []
    length = longest = None
    if not out_of_range:
        lens = route_lengths(inst.weights, [np.asarray(r, dtype=np.intp) - 1 for r in clean], depot - 1)
        lengths = [int(v) for v in lens]
        length = int(sum(lengths))
        longest = int(max(lengths)) if lengths else 0
    if optimum is None:
        optimum = known_value(inst.name, salesmen if salesmen is not None else m, objective)
    value = length if objective == "minsum" else longest
    gap = gap_percent(value, optimum) if value is not None else None
    return Validation(
        not errors,
        errors,
        clean,
        lengths,
        length,
        longest,
        objective,
        salesmen if salesmen is not None else m,
        depot,
        optimum,
        gap,
        inst.name,
    )


def validate_tour(inst: Instance, tour, optimum: float | None = None) -> Validation:
    """Validate a 1-based TSP tour (a permutation of ``1 .. n``)."""
    return validate_routes(inst, [[int(v) for v in tour]], salesmen=1, depot=1, optimum=optimum)


def solution_problems(path, inst: Instance) -> list[str]:
    """What makes a readable tour file wrong for ``inst`` beyond its routes: a TSPLIB tour whose
    ``NAME`` names another instance (``ulysses16.opt.tour`` given for ``burma14``)."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        return []
    m = re.search(r"^\s*NAME\s*:?\s*(\S+)", path.read_text(encoding="utf-8", errors="replace"), re.M)
    if m:
        a, b = m.group(1).split(".")[0].lower(), inst.name.split(".")[0].lower()
        if not (a.startswith(b) or b.startswith(a)):  # m4.tour fits m4_upper_row
            return [f"the tour's NAME {m.group(1)!r} is for another instance than {inst.name!r}"]
    return []


def read_solution(path, inst: Instance, salesmen: int | None = None, depot: int = 1) -> list[list[int]]:
    """Read a tour or route set for ``inst`` as 1-based routes (depot stripped or kept).

    Parameters
    ----------
    path : str or Path
        ``.json`` with ``{"routes": [...]}`` (or ``{"tour": [...]}``), else a TSPLIB TOUR file.
    inst : Instance
    salesmen : int, optional
        For TSPLIB files: the number of salesmen when the file is an LKH-3 MTSP tour; inferred
        from its ``DIMENSION`` (``n + m - 1``) when omitted.
    depot : int

    Returns
    -------
    list of list of int
        For a TSP tour, one route with the whole permutation.

    Raises
    ------
    InputError
        Unreadable file or wrong structure (message names the file).
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8", errors="replace")
    n = inst.dimension
    if path.suffix.lower() == ".json" or text.lstrip().startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        except RecursionError:
            raise InputError(f"{path}: JSON nested too deeply to read") from None
        if isinstance(data, dict) and "routes" in data:
            routes = data["routes"]
        elif isinstance(data, dict) and "tour" in data:
            routes = [data["tour"]]
        else:
            raise InputError(f"{path}: JSON needs a 'routes' list of lists")
        if not isinstance(routes, list) or not all(isinstance(r, list) for r in routes):
            raise InputError(f"{path}: 'routes' must be a list of lists of city ids")
        for k, r in enumerate(routes, 1):
            for v in r:
                if (
                    isinstance(v, bool)
                    or not isinstance(v, (int, float))
                    or (isinstance(v, float) and not (math.isfinite(v) and v == int(v)))
                ):
                    raise InputError(f"{path}: routes[{k - 1}] holds a non-integer id {v!r}")
        return [[int(v) for v in r] for r in routes]
    tours = parse_tour(text, str(path), strict=False)
    seq = [int(v) for v in tours[0]]
    dim = len(seq)
    if salesmen is None:
        salesmen = max(1, dim - n + 1)
    if salesmen == 1 and dim == n:
        return [seq]
    # LKH-3 MTSP form: depot copies are n+1 .. n+m-1
    copies = range(n + 1, n + salesmen)
    return split_at_depots(seq, lambda v: v == depot or v in copies)
