"""The record of one flight (:class:`FlightLog`): what :func:`sim.fly.fly` measured, step by step,
and what :func:`sim.judge.judge` needs to decide pass or fail without a simulator.

Saved as one ``.npz`` (numpy's zip of arrays, no pickles) with ``schema_version``
(:data:`SCHEMA_VERSION`); :func:`load_flight_log` checks every array's shape and raises
:class:`kernel.files.InputError` naming the file and the field.
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from kernel.files import InputError, atomic_write

__all__ = ["FlightLog", "SCHEMA_VERSION", "load_flight_log"]

SCHEMA_VERSION = 1
_SCALARS = (
    "follower",
    "plan_kind",
    "world",
    "speed_mps",
    "vehicle_radius_m",
    "dt_s",
    "probe_range_m",
    "spacing_m",
    "terrain_method",
    "mesh_error_bound_global_m",
    "build_time_s",
    "wall_time_s",
    "cpu_time_s",
    "n_ray_fallbacks",
    "path_length_m",
)
_STRINGS = ("follower", "plan_kind", "world", "terrain_method")


@dataclass(frozen=True)
class FlightLog:
    """Time series of one flight (K physics steps, M clearance measurements, C contacts).

    Attributes
    ----------
    follower, plan_kind, world : str
        The vehicle, the plan's kind and the name of the world flown in.
    speed_mps, vehicle_radius_m, dt_s, probe_range_m : float
        Cruise speed, safety radius r, physics step, closest-point distance cap (centre to
        surface).
    spacing_m : float
        Terrain mesh spacing (``nan``: no terrain mesh).
    terrain_method : str
        ``"vertices"``, ``"obj"``, ``"heightfield"`` or ``""``.
    mesh_error_bound_global_m, build_time_s, wall_time_s, cpu_time_s : float
    n_ray_fallbacks : int
        Measurements replaced by ray casts.
    path_length_m : float
        Length of the flown reference path.
    t : ndarray, shape (K,)
        Step times (s).
    position, reference : ndarray, shape (K, 3)
        Vehicle centre and its reference at each step (2D flights: z is the robot's height).
    contact_checked : ndarray of bool, shape (K,)
        Steps whose contacts were queried (a step is skipped only when the last measured
        surface distance minus the distance travelled since proves that nothing is touched).
    contact_step : ndarray of int, shape (C,)
        Steps with a contact of the vehicle with an obstacle body.
    contact_position : ndarray, shape (C, 3)
        A contact point of each of them.
    sample_step : ndarray of int, shape (M,)
        Steps at which the clearance was measured.
    clearance_sim : ndarray, shape (M,)
        Measured centre clearance (``inf``: nothing within the probe range).
    mesh_bound : ndarray, shape (M,)
        Terrain mesh height error bound that applies at each measurement.
    """

    follower: str
    plan_kind: str
    world: str
    speed_mps: float
    vehicle_radius_m: float
    dt_s: float
    probe_range_m: float
    spacing_m: float
    terrain_method: str
    mesh_error_bound_global_m: float
    build_time_s: float
    wall_time_s: float
    cpu_time_s: float
    n_ray_fallbacks: int
    path_length_m: float
    t: np.ndarray
    position: np.ndarray
    reference: np.ndarray
    contact_checked: np.ndarray
    contact_step: np.ndarray
    contact_position: np.ndarray
    sample_step: np.ndarray
    clearance_sim: np.ndarray
    mesh_bound: np.ndarray

    @property
    def n_steps(self) -> int:
        return int(self.t.size)

    @property
    def duration_s(self) -> float:
        return self.n_steps * self.dt_s

    @property
    def tracking_error(self) -> np.ndarray:
        """``|position - reference|`` at every step, shape (K,)."""
        return np.linalg.norm(self.position - self.reference, axis=1)

    @property
    def sample_t(self) -> np.ndarray:
        return self.t[self.sample_step]

    @property
    def sample_position(self) -> np.ndarray:
        return self.position[self.sample_step]

    def save(self, path) -> Path:
        """Write the log as ``.npz`` atomically; returns the path."""
        arrays: dict[str, Any] = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}
        arrays["schema_version"] = np.asarray(SCHEMA_VERSION)

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **arrays)

        return atomic_write(path, write)


def _check_shapes(a: dict[str, Any], source: str) -> None:
    K = a["t"].shape[0] if a["t"].ndim == 1 else -1
    M = a["sample_step"].shape[0] if a["sample_step"].ndim == 1 else -1
    C = a["contact_step"].shape[0] if a["contact_step"].ndim == 1 else -1
    want = {
        "t": (K,),
        "position": (K, 3),
        "reference": (K, 3),
        "contact_checked": (K,),
        "contact_step": (C,),
        "contact_position": (C, 3),
        "sample_step": (M,),
        "clearance_sim": (M,),
        "mesh_bound": (M,),
    }
    for name, shape in want.items():
        if -1 in shape or a[name].shape != shape:
            raise InputError(
                f"{source}: field {name!r}: shape {a[name].shape}, expected {shape} "
                f"(K = {K} steps, M = {M} samples, C = {C} contacts)"
            )
    if K < 1 or M < 1:
        raise InputError(
            f"{source}: field 't': a flight log needs at least one step and one clearance sample"
        )
    for name in ("t", "position", "reference", "mesh_bound"):
        if not np.all(np.isfinite(a[name])):
            raise InputError(f"{source}: field {name!r}: must be finite")
    if np.any(np.isnan(a["clearance_sim"])):
        raise InputError(f"{source}: field 'clearance_sim': NaN")
    for name, n in (("sample_step", K), ("contact_step", K)):
        idx = a[name]
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise InputError(f"{source}: field {name!r}: step index out of range [0, {n})")


def load_flight_log(path) -> FlightLog:
    """Read a log written by :meth:`FlightLog.save` (checked; InputError naming the field)."""
    path = Path(path)
    source = str(path)
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ValueError("a single array, not an .npz archive")
        with z:
            raw = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise InputError(f"{source}: cannot read the flight log: no such file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputError(f"{source}: not a flight log (.npz): {exc}") from None
    if "schema_version" not in raw:
        raise InputError(f"{source}: field 'schema_version': missing")
    version = raw["schema_version"]
    if version.shape != () or not np.issubdtype(version.dtype, np.integer) or int(version) != SCHEMA_VERSION:
        raise InputError(
            f"{source}: field 'schema_version': unsupported {version!r} (this reader knows {SCHEMA_VERSION})"
        )
    kw: dict[str, Any] = {}
    for f in fields(FlightLog):
        if f.name not in raw:
            raise InputError(f"{source}: field {f.name!r}: missing")
        v = raw[f.name]
        if f.name in _SCALARS:
            if v.shape != ():
                raise InputError(f"{source}: field {f.name!r}: must be a scalar")
            kw[f.name] = str(v) if f.name in _STRINGS else v.item()
            if f.name not in _STRINGS and not isinstance(kw[f.name], (int, float)):
                raise InputError(f"{source}: field {f.name!r}: must be a number")
        else:
            kw[f.name] = v
    for name in ("contact_step", "sample_step"):
        if not np.issubdtype(kw[name].dtype, np.integer):
            raise InputError(f"{source}: field {name!r}: must hold integers")
    for name in ("speed_mps", "vehicle_radius_m", "dt_s", "probe_range_m"):
        if not (math.isfinite(kw[name]) and kw[name] > 0):
            raise InputError(f"{source}: field {name!r}: must be a positive number")
    kw["contact_checked"] = kw["contact_checked"].astype(bool)
    for name in ("t", "position", "reference", "contact_position", "clearance_sim", "mesh_bound"):
        try:
            kw[name] = kw[name].astype(float)
        except (TypeError, ValueError):
            raise InputError(f"{source}: field {name!r}: must hold numbers") from None
    _check_shapes(kw, source)
    return FlightLog(**kw)
