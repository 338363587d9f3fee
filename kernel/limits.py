"""Resource limits: inputs whose memory or time would exceed what one machine can do are refused
before any work starts, with a one-line error naming the limit (issue 13).

The values are generous for this project's worlds and instances (500 m boxes, a few dozen peaks,
TSPLIB up to a few thousand cities) and sized for a laptop-class machine (a few GB of memory):
each is the largest input whose run still fits in about that memory or an hour.
"""

from __future__ import annotations

from kernel.files import InputError

__all__ = [
    "MAX_EVALS",
    "MAX_GRID_CELLS",
    "MAX_TIGHT_MESH_CELLS",
    "MAX_PEAKS",
    "MAX_THREATS",
    "MAX_OBSTACLES",
    "MAX_COORD_M",
    "MAX_FLIGHT_STEPS",
    "MAX_EXPORT_POINTS",
    "MAX_N_CTRL",
    "MAX_N_LINES",
    "MAX_SOLVE_CITIES",
    "MAX_VALIDATE_CITIES",
    "MAX_TSP_VALUE",
    "MAX_TIME_S",
    "MAX_JSON_DEPTH",
    "check_limit",
]

MAX_EVALS = 10_000_000  # objective evaluations of one run (hours for a 3D path)
MAX_GRID_CELLS = 4_000_000  # cells of a regular terrain grid (about 0.5 GB of vertices, faces)
MAX_TIGHT_MESH_CELLS = 250_000  # base cells of the tight adaptive mesh (1 km^2 at 2 m)
MAX_PEAKS = 1_000  # peaks of a world (every clearance query is O(peaks))
MAX_THREATS = 1_000
MAX_OBSTACLES = 1_000
MAX_COORD_M = 1e7  # |coordinate| of a world (10,000 km)
MAX_FLIGHT_STEPS = 5_000_000  # physics steps of one flight (5.8 h of flight at 240 Hz)
MAX_EXPORT_POINTS = 1_000_000  # points of an exported path
MAX_N_CTRL = 200  # B-spline control points of a 3D path
MAX_N_LINES = 5_000  # SE lines of the 2D model
MAX_SOLVE_CITIES = 10_000  # cities a tour solver takes (a full distance matrix: 0.8 GB)
MAX_VALIDATE_CITIES = 10_000  # cities of a TSPLIB file: it is read into a full distance matrix
MAX_TSP_VALUE = 1e15  # |coordinate| or edge weight of a TSPLIB file (sums stay exact)
MAX_TIME_S = 86_400.0  # a wall-clock limit (one day)
MAX_JSON_DEPTH = 200  # nesting of a JSON input file


def check_limit(value, limit, field: str, what: str) -> None:
    """Refuse ``value > limit`` with one line naming ``field`` and the limit."""
    if value > limit:
        lim = f"{limit:,}" if isinstance(limit, int) else f"{limit:g}"
        val = f"{value:,}" if isinstance(value, int) else f"{value:.6g}"
        raise InputError(
            f"{field}: {val} {what} is above the limit of {lim} (kernel.limits; refused before any work)"
        )
