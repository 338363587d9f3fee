"""Exports of a 3D plan: CSV waypoints, GeoJSON LineString, QGroundControl ``.plan`` and
``QGC WPL 110``.

References: QGroundControl plan file format (https://docs.qgroundcontrol.com, "Plan File
Format", mission ``SimpleItem`` items) and the MAVLink mission protocol (``MAV_CMD_NAV_WAYPOINT``
= 16; frames ``MAV_FRAME_GLOBAL`` = 0, altitude above mean sea level, and
``MAV_FRAME_GLOBAL_RELATIVE_ALT`` = 3, altitude above home); RFC 7946 (GeoJSON, positions are
``[longitude, latitude, altitude]`` in WGS84).

Local frame -> WGS84 (documented approximation)
    World coordinates are local ENU metres: ``x`` east, ``y`` north, ``z`` up, with the world
    origin ``(0, 0, 0)`` at the geodetic ``origin = (lat0, lon0, alt0)`` (``alt0`` metres above
    mean sea level of the world's ``z = 0``).  A flat-earth (local tangent plane) map is used::

        lat = lat0 + y / M(lat0)            (radians)
        lon = lon0 + x / (N(lat0) cos lat0)
        alt = alt0 + z

    with the WGS84 meridional and prime-vertical radii of curvature ``M``, ``N``.  Over a
    500 m world the horizontal error against an exact ENU -> geodetic conversion is below 1 mm
    and the neglected earth curvature drops the horizon by ``d^2 / (2 R)`` ~ 2 cm at 500 m:
    far below GPS accuracy.  The default origin is PX4 SITL's home (47.397742 N, 8.545594 E,
    488 m), so that a mission loads directly in a simulator.

Altitudes: frame 3 (default) writes ``z`` (metres above the world's ``z = 0``, i.e. above home
when home is the world origin); frame 0 writes ``alt0 + z`` (AMSL).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from kernel.files import InputError, atomic_write_text
from kernel.limits import MAX_EXPORT_POINTS
from planner.paths.plan import BSplinePlan

__all__ = [
    "DEFAULT_ORIGIN",
    "FORMATS",
    "sample_waypoints",
    "enu_to_wgs84",
    "wgs84_to_enu",
    "to_csv",
    "to_geojson",
    "to_qgc_plan",
    "to_qgc_wpl",
    "export_plan",
    "parse_origin",
]

#: PX4 SITL default home: latitude, longitude (degrees), altitude AMSL (m)
DEFAULT_ORIGIN = (47.397742, 8.545594, 488.0)
FORMATS = ("csv", "geojson", "qgc-plan", "qgc-wpl")
_A = 6378137.0  # WGS84 semi-major axis (m)
_E2 = 6.69437999014e-3  # WGS84 first eccentricity squared
MAV_CMD_NAV_WAYPOINT = 16
FRAMES = {0: "MAV_FRAME_GLOBAL (AMSL)", 3: "MAV_FRAME_GLOBAL_RELATIVE_ALT"}


def _radii(lat0_deg: float) -> tuple[float, float]:
    s = math.sin(math.radians(lat0_deg))
    w = 1.0 - _E2 * s * s
    return _A * (1.0 - _E2) / w**1.5, _A / math.sqrt(w)  # M (meridional), N (prime vertical)


def parse_origin(text: str) -> tuple[float, float, float]:
    """``"LAT,LON,ALT"`` -> floats, checked (raises InputError naming ``--origin``)."""
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--origin: expected LAT,LON,ALT (degrees, degrees, metres), got {text!r}") from None
    return check_origin((lat, lon, alt))


def check_origin(origin) -> tuple[float, float, float]:
    lat, lon, alt = (float(v) for v in origin)
    if not all(math.isfinite(v) for v in (lat, lon, alt)):
        raise InputError("origin: latitude, longitude and altitude must be finite")
    if not -89.0 <= lat <= 89.0:
        raise InputError(f"origin: latitude must lie in [-89, 89] degrees for the flat-earth map, got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise InputError(f"origin: longitude must lie in [-180, 180] degrees, got {lon}")
    return lat, lon, alt


def enu_to_wgs84(points, origin=DEFAULT_ORIGIN) -> np.ndarray:
    """Local ENU metres -> (lat deg, lon deg, alt m AMSL) by the flat-earth map.

    Parameters
    ----------
    points : array_like, shape (m, 3)
    origin : (lat0, lon0, alt0)

    Returns
    -------
    geo : ndarray, shape (m, 3)
    """
    lat0, lon0, alt0 = check_origin(origin)
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    M, N = _radii(lat0)
    lat = lat0 + np.degrees(p[:, 1] / M)
    lon = lon0 + np.degrees(p[:, 0] / (N * math.cos(math.radians(lat0))))
    lon = (lon + 180.0) % 360.0 - 180.0
    return np.column_stack([lat, lon, alt0 + p[:, 2]])


def wgs84_to_enu(geo, origin=DEFAULT_ORIGIN) -> np.ndarray:
    """Inverse of :func:`enu_to_wgs84` (same approximation), ``(m, 3) -> (m, 3)``."""
    lat0, lon0, alt0 = check_origin(origin)
    g = np.asarray(geo, dtype=float).reshape(-1, 3)
    M, N = _radii(lat0)
    dlon = (g[:, 1] - lon0 + 180.0) % 360.0 - 180.0
    return np.column_stack(
        [np.radians(dlon) * N * math.cos(math.radians(lat0)), np.radians(g[:, 0] - lat0) * M, g[:, 2] - alt0]
    )


def sample_waypoints(plan: BSplinePlan, spacing_m: float = 25.0) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints at (nearly) equal arc-length spacing along the plan's curve, ends included.

    Parameters
    ----------
    plan : BSplinePlan
        Its knots must be valid (clamped, non-decreasing, the right count): an exported
        mission of a curve that does not start and end where the plan says is refused.
    spacing_m : float
        Target spacing; the curve is split into ``ceil(L / spacing)`` equal arc-length pieces.

    Returns
    -------
    s : ndarray, shape (m,)
        Arc length of each waypoint from the start (m).
    points : ndarray, shape (m, 3)
    """
    if not isinstance(plan, BSplinePlan):
        raise InputError(f"plan: exports take a 3D plan (path3d), got {type(plan).__name__}")
    problem = plan.knot_problem()
    if problem:
        raise InputError(f"plan: field 'knots': {problem}")
    if not (isinstance(spacing_m, (int, float)) and math.isfinite(spacing_m) and spacing_m > 0):
        raise InputError(f"--spacing must be a positive number of metres, got {spacing_m!r}")
    dense = plan.curve(np.linspace(0.0, 1.0, 20001))
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    pieces = cum[-1] / spacing_m
    if not pieces <= MAX_EXPORT_POINTS:
        raise InputError(
            f"--spacing {spacing_m:g}: {pieces:.3g} waypoints is above the limit of "
            f"{MAX_EXPORT_POINTS:,} (kernel.limits)"
        )
    n = max(1, int(math.ceil(pieces)))
    s = np.linspace(0.0, cum[-1], n + 1)
    pts = np.column_stack([np.interp(s, cum, dense[:, k]) for k in range(3)])
    pts[0], pts[-1] = dense[0], dense[-1]
    return s, pts


def to_csv(plan: BSplinePlan, spacing_m: float = 25.0, origin=DEFAULT_ORIGIN) -> str:
    """CSV text: ``index, s_m, x_m, y_m, z_m, lat_deg, lon_deg, alt_amsl_m``."""
    s, pts = sample_waypoints(plan, spacing_m)
    geo = enu_to_wgs84(pts, origin)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["index", "s_m", "x_m", "y_m", "z_m", "lat_deg", "lon_deg", "alt_amsl_m"])
    for i in range(len(s)):
        w.writerow(
            [
                i,
                f"{s[i]:.3f}",
                *(f"{v:.3f}" for v in pts[i]),
                f"{geo[i, 0]:.8f}",
                f"{geo[i, 1]:.8f}",
                f"{geo[i, 2]:.3f}",
            ]
        )
    return buf.getvalue()


def to_geojson(plan: BSplinePlan, spacing_m: float = 25.0, origin=DEFAULT_ORIGIN) -> dict:
    """A GeoJSON Feature with a LineString ``[lon, lat, alt AMSL]`` (RFC 7946)."""
    s, pts = sample_waypoints(plan, spacing_m)
    geo = enu_to_wgs84(pts, origin)
    return {
        "type": "Feature",
        "geometry": {
            "type": "LineString",
            "coordinates": [[round(g[1], 9), round(g[0], 9), round(g[2], 3)] for g in geo],
        },
        "properties": {
            "name": plan.world.name or "path3d",
            "kind": "path3d",
            "length_m": plan.length_m,
            "feasible": plan.feasible,
            "min_clearance_m": plan.min_clearance_m,
            "optimizer": plan.optimizer,
            "seed": plan.seed,
            "origin_lat_lon_alt": list(check_origin(origin)),
            "altitude": "metres above mean sea level",
            "waypoint_spacing_m": spacing_m,
        },
    }


def _frame_alt(pts: np.ndarray, geo: np.ndarray, frame: int) -> np.ndarray:
    if frame not in FRAMES:
        raise InputError(f"--frame must be 0 (AMSL) or 3 (relative to home), got {frame!r}")
    return geo[:, 2] if frame == 0 else pts[:, 2]


def to_qgc_plan(
    plan: BSplinePlan,
    spacing_m: float = 25.0,
    origin=DEFAULT_ORIGIN,
    frame: int = 3,
    cruise_speed_mps: float = 10.0,
) -> dict:
    """A QGroundControl ``.plan`` mission: one ``SimpleItem`` NAV_WAYPOINT per waypoint."""
    _, pts = sample_waypoints(plan, spacing_m)
    geo = enu_to_wgs84(pts, origin)
    alt = _frame_alt(pts, geo, frame)
    lat0, lon0, alt0 = check_origin(origin)
    items = [
        {
            "type": "SimpleItem",
            "autoContinue": True,
            "command": MAV_CMD_NAV_WAYPOINT,
            "doJumpId": i + 1,
            "frame": frame,
            "Altitude": round(float(a), 3),
            "AltitudeMode": 1 if frame == 3 else 2,
            "AMSLAltAboveTerrain": None,
            "params": [0, 0, 0, None, round(float(g[0]), 9), round(float(g[1]), 9), round(float(a), 3)],
        }
        for i, (g, a) in enumerate(zip(geo, alt))
    ]
    return {
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": cruise_speed_mps,
            "hoverSpeed": cruise_speed_mps,
            "globalPlanAltitudeMode": 1 if frame == 3 else 2,
            "plannedHomePosition": [lat0, lon0, alt0],
            "items": items,
        },
    }


def to_qgc_wpl(plan: BSplinePlan, spacing_m: float = 25.0, origin=DEFAULT_ORIGIN, frame: int = 3) -> str:
    """``QGC WPL 110`` text: line 0 is home (frame 0, AMSL), then one NAV_WAYPOINT per line.

    Columns (tab separated): index, current, frame, command, param1..param4, lat, lon, alt,
    autocontinue.
    """
    _, pts = sample_waypoints(plan, spacing_m)
    geo = enu_to_wgs84(pts, origin)
    alt = _frame_alt(pts, geo, frame)
    lat0, lon0, alt0 = check_origin(origin)
    rows = [
        "QGC WPL 110",
        "\t".join(
            [
                "0",
                "1",
                "0",
                str(MAV_CMD_NAV_WAYPOINT),
                "0",
                "0",
                "0",
                "0",
                f"{lat0:.8f}",
                f"{lon0:.8f}",
                f"{alt0:.3f}",
                "1",
            ]
        ),
    ]
    for i, (g, a) in enumerate(zip(geo, alt), start=1):
        rows.append(
            "\t".join(
                [
                    str(i),
                    "0",
                    str(frame),
                    str(MAV_CMD_NAV_WAYPOINT),
                    "0",
                    "0",
                    "0",
                    "0",
                    f"{g[0]:.8f}",
                    f"{g[1]:.8f}",
                    f"{a:.3f}",
                    "1",
                ]
            )
        )
    return "\n".join(rows) + "\n"


def export_plan(
    plan: BSplinePlan, fmt: str, out_file, spacing_m: float = 25.0, origin=DEFAULT_ORIGIN, frame: int = 3
) -> Path:
    """Write one export format atomically to ``out_file``; returns its path."""
    if fmt not in FORMATS:
        raise InputError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if fmt == "csv":
        text = to_csv(plan, spacing_m, origin)
    elif fmt == "geojson":
        text = json.dumps(to_geojson(plan, spacing_m, origin), indent=1) + "\n"
    elif fmt == "qgc-plan":
        text = json.dumps(to_qgc_plan(plan, spacing_m, origin, frame), indent=1) + "\n"
    else:
        text = to_qgc_wpl(plan, spacing_m, origin, frame)
    return atomic_write_text(out_file, text)
