"""TSPLIB 95 files of our own: symmetric TSP instances and TOUR files, read and written.

Reference: G. Reinelt, "TSPLIB 95", Universitaet Heidelberg (1995), sections 1-2 (file format)
and 2.1-2.4 (distance functions).  The integer conventions are reproduced exactly:

* ``EUC_2D``: ``nint(sqrt(dx^2 + dy^2))`` with ``nint(x) = (int)(x + 0.5)``;
* ``CEIL_2D``: ``ceil(sqrt(dx^2 + dy^2))``;
* ``GEO``: the degree part is *truncated* (``deg = (int) x``), ``PI = 3.141592``,
  ``RRR = 6378.388``, ``d = (int)(RRR * acos(...) + 1.0)``;
* ``ATT``: pseudo-Euclidean ``r = sqrt((dx^2 + dy^2) / 10)``, ``t = nint(r)``, ``d = t + 1 if t < r``;
* ``EXPLICIT`` with ``FULL_MATRIX``, ``UPPER_ROW``, ``LOWER_ROW``, ``UPPER_DIAG_ROW``,
  ``LOWER_DIAG_ROW``.

Malformed files raise :class:`TsplibError` (an :class:`~kernel.files.InputError`) whose one-line
message is ``<file>:<line>: <what>``.  ``EOF`` is required at the end of a TSP file; a TOUR file whose
``TOUR_SECTION`` ends with ``-1`` may omit it (TSPLIB 95's own ``ulysses22.opt.tour`` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, overload

import numpy as np

from kernel.files import InputError, atomic_write_text
from kernel.limits import MAX_TSP_VALUE, MAX_VALIDATE_CITIES

__all__ = [
    "Instance",
    "TsplibError",
    "read_tsp",
    "read_tour",
    "write_tsp",
    "write_tour",
    "parse_tsp",
    "parse_tour",
    "distance_matrix",
    "EDGE_WEIGHT_TYPES",
    "EDGE_WEIGHT_FORMATS",
]

EDGE_WEIGHT_TYPES = ("EUC_2D", "CEIL_2D", "GEO", "ATT", "EXPLICIT")
EDGE_WEIGHT_FORMATS = (
    "FUNCTION",
    "FULL_MATRIX",
    "UPPER_ROW",
    "LOWER_ROW",
    "UPPER_DIAG_ROW",
    "LOWER_DIAG_ROW",
)
_HEADER_KEYS = {
    "NAME",
    "TYPE",
    "COMMENT",
    "DIMENSION",
    "EDGE_WEIGHT_TYPE",
    "EDGE_WEIGHT_FORMAT",
    "DISPLAY_DATA_TYPE",
    "NODE_COORD_TYPE",
    "CAPACITY",
}
_SECTIONS = {
    "NODE_COORD_SECTION",
    "EDGE_WEIGHT_SECTION",
    "DISPLAY_DATA_SECTION",
    "TOUR_SECTION",
    "FIXED_EDGES_SECTION",
}
_GEO_PI = 3.141592
_GEO_RRR = 6378.388


class TsplibError(InputError):
    """A malformed TSPLIB file; the message is ``<file>:<line>: <what>``."""

    def __init__(self, source: str, line: int | None, message: str):
        self.source, self.line = source, line
        where = f"{source}:{line}" if line else source
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class Instance:
    """A symmetric TSP instance.

    Attributes
    ----------
    name : str
    dimension : int
        Number of cities ``n``; cities are ``0 .. n-1`` here and ``1 .. n`` in files.
    edge_weight_type : str
        One of :data:`EDGE_WEIGHT_TYPES`.
    edge_weight_format : str or None
        The matrix layout for ``EXPLICIT`` (else ``None``).
    coords : ndarray, shape (n, 2), or None
        ``NODE_COORD_SECTION`` (or ``DISPLAY_DATA_SECTION`` for explicit instances, display only).
    weights : ndarray of int64, shape (n, n)
        The TSPLIB integer distance matrix, symmetric, zero diagonal.
    comment : str
    source : str
        Where it was read from.
    """

    name: str
    dimension: int
    edge_weight_type: str
    edge_weight_format: str | None
    coords: np.ndarray | None
    weights: np.ndarray = field(repr=False)
    comment: str = ""
    source: str = "<memory>"

    @property
    def n(self) -> int:
        return self.dimension

    @classmethod
    def from_coords(
        cls, coords, edge_weight_type: str = "EUC_2D", name: str = "instance", comment: str = ""
    ) -> Instance:
        """Build an instance from ``(n, 2)`` coordinates and a TSPLIB distance function."""
        coords = np.asarray(coords, dtype=float)
        if coords.ndim != 2 or coords.shape[1] != 2 or len(coords) < 2:
            raise InputError(f"{name}: coords must have shape (n >= 2, 2), got {coords.shape}")
        return cls(
            name,
            len(coords),
            edge_weight_type,
            None,
            coords,
            distance_matrix(coords, edge_weight_type),
            comment,
        )

    @classmethod
    def from_matrix(
        cls, weights, name: str = "instance", fmt: str = "FULL_MATRIX", comment: str = "", coords=None
    ) -> Instance:
        """Build an ``EXPLICIT`` instance from a symmetric ``(n, n)`` integer matrix."""
        W = np.asarray(weights)
        if W.ndim != 2 or W.shape[0] != W.shape[1] or len(W) < 2:
            raise InputError(f"{name}: weights must be a square matrix, got shape {W.shape}")
        if not np.array_equal(W, W.T):
            raise InputError(f"{name}: weights must be symmetric")
        W = W.astype(np.int64)
        np.fill_diagonal(W, 0)
        return cls(
            name, len(W), "EXPLICIT", fmt, None if coords is None else np.asarray(coords, float), W, comment
        )


# ---------------------------------------------------------------------------------- distances


def _nint(x: np.ndarray) -> np.ndarray:
    return np.floor(x + 0.5).astype(np.int64)


def distance_matrix(coords: np.ndarray, edge_weight_type: str) -> np.ndarray:
    """TSPLIB integer distances between all pairs of ``coords``.

    Parameters
    ----------
    coords : ndarray, shape (n, 2)
    edge_weight_type : {"EUC_2D", "CEIL_2D", "GEO", "ATT"}

    Returns
    -------
    ndarray of int64, shape (n, n)
        Symmetric, zero diagonal.
    """
    c = np.asarray(coords, dtype=float)
    if edge_weight_type == "GEO":
        deg = np.trunc(c)
        rad = _GEO_PI * (deg + 5.0 * (c - deg) / 3.0) / 180.0
        lat, lon = rad[:, 0], rad[:, 1]
        q1 = np.cos(lon[:, None] - lon[None, :])
        q2 = np.cos(lat[:, None] - lat[None, :])
        q3 = np.cos(lat[:, None] + lat[None, :])
        arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
        D = np.trunc(_GEO_RRR * np.arccos(arg) + 1.0).astype(np.int64)
    else:
        diff = c[:, None, :] - c[None, :, :]
        sq = np.einsum("ijk,ijk->ij", diff, diff)
        if edge_weight_type == "EUC_2D":
            D = _nint(np.sqrt(sq))
        elif edge_weight_type == "CEIL_2D":
            D = np.ceil(np.sqrt(sq)).astype(np.int64)
        elif edge_weight_type == "ATT":
            r = np.sqrt(sq / 10.0)
            t = _nint(r)
            D = np.where(t < r, t + 1, t)
        else:
            raise InputError(
                f"EDGE_WEIGHT_TYPE {edge_weight_type!r} is not a coordinate distance; "
                f"choose from EUC_2D, CEIL_2D, GEO, ATT"
            )
    D = np.minimum(D, D.T)  # exact symmetry against rounding of (i, j) vs (j, i)
    np.fill_diagonal(D, 0)
    return D


def _explicit_count(n: int, fmt: str) -> int:
    return {
        "FULL_MATRIX": n * n,
        "UPPER_ROW": n * (n - 1) // 2,
        "LOWER_ROW": n * (n - 1) // 2,
        "UPPER_DIAG_ROW": n * (n + 1) // 2,
        "LOWER_DIAG_ROW": n * (n + 1) // 2,
    }[fmt]


def _explicit_index(n: int, fmt: str) -> tuple[np.ndarray, np.ndarray]:
    """Row and column of each value of an explicit section, in file order."""
    if fmt == "FULL_MATRIX":
        i, j = np.divmod(np.arange(n * n), n)
        return i, j
    if fmt in ("UPPER_ROW", "UPPER_DIAG_ROW"):
        k = 0 if fmt == "UPPER_DIAG_ROW" else 1
        return np.triu_indices(n, k)  # row-major order = file order
    k = 0 if fmt == "LOWER_DIAG_ROW" else -1
    return np.tril_indices(n, k)


def matrix_from_values(values: np.ndarray, n: int, fmt: str) -> np.ndarray:
    """Fill an ``(n, n)`` symmetric matrix from an explicit section's values (file order)."""
    i, j = _explicit_index(n, fmt)
    W = np.zeros((n, n), dtype=np.int64)
    W[i, j] = values
    if fmt != "FULL_MATRIX":
        W[j, i] = values
    return W


def matrix_to_values(W: np.ndarray, fmt: str) -> np.ndarray:
    """The inverse of :func:`matrix_from_values`."""
    i, j = _explicit_index(len(W), fmt)
    return W[i, j]


# ---------------------------------------------------------------------------------- parsing


class _Lines:
    """Non-blank lines with their 1-based numbers."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.items = [(k + 1, ln.strip()) for k, ln in enumerate(text.splitlines()) if ln.strip()]
        self.i = 0
        self.last_line = len(text.splitlines())

    def peek(self):
        return self.items[self.i] if self.i < len(self.items) else None

    def next(self):
        item = self.peek()
        self.i += 1
        return item

    def error(self, line, message) -> TsplibError:
        return TsplibError(self.source, line, message)


def _split_key(line: str) -> tuple[str, str | None]:
    """``"KEY : value"`` -> ("KEY", "value"); ``"SECTION"`` -> ("SECTION", None)."""
    if ":" in line:
        key, value = line.split(":", 1)
        return key.strip().upper(), value.strip()
    parts = line.split(None, 1)
    return parts[0].upper(), (parts[1].strip() if len(parts) > 1 else None)


def _is_keyword(line: str) -> bool:
    key = _split_key(line)[0]
    return key in _HEADER_KEYS or key in _SECTIONS or key == "EOF"


def _number_tokens(lines: _Lines, count: int | None, what: str, kind=float, stop_at: int | None = None):
    """Read numeric tokens up to the next keyword: ``count`` of them, or up to ``stop_at``.

    Returns the values and the line number of each.
    """
    vals: list[float] = []
    where: list[int] = []
    while True:
        item = lines.peek()
        if item is None or _is_keyword(item[1]):
            break
        lineno, text = item
        for tok in text.split():
            if stop_at is not None and vals and vals[-1] == stop_at:
                raise lines.error(lineno, f"{what}: value {tok!r} after the terminating {stop_at}")
            try:
                v = kind(tok)
            except ValueError:
                try:
                    fv = float(tok)
                except ValueError:
                    raise lines.error(lineno, f"{what}: {tok!r} is not a number") from None
                if kind is int and fv.is_integer():
                    v = int(fv)
                else:
                    raise lines.error(lineno, f"{what}: {tok!r} is not an integer") from None
            if kind is float and not math.isfinite(v):
                raise lines.error(lineno, f"{what}: {tok!r} is not a finite number")
            if abs(v) > MAX_TSP_VALUE:  # sums of such values stay exact in int64 and float
                raise lines.error(
                    lineno,
                    f"{what}: {tok[:30]!r} is above the limit of "
                    f"{MAX_TSP_VALUE:g} in magnitude (kernel.limits)",
                )
            vals.append(v)
            where.append(lineno)
        lines.next()
        if count is not None and len(vals) > count:
            raise lines.error(where[count], f"{what}: more values than expected ({count})")
        if stop_at is not None and vals and vals[-1] == stop_at:
            break
    return vals, where


def _read_header(lines: _Lines) -> dict:
    header: dict = {}
    while True:
        item = lines.peek()
        if item is None:
            return header
        lineno, text = item
        key, value = _split_key(text)
        if key in _SECTIONS or key == "EOF":
            return header
        if key not in _HEADER_KEYS:
            raise lines.error(lineno, f"unknown keyword {key!r}")
        if value is None or (value == "" and key != "COMMENT"):
            raise lines.error(lineno, f"{key} has no value")
        if key == "COMMENT":
            header[key] = (header.get(key, "") + " " + value).strip()
        else:
            header[key] = (value, lineno)
        lines.next()


@overload
def _dimension(lines: _Lines, header: dict, required: Literal[True] = ...) -> int: ...
@overload
def _dimension(lines: _Lines, header: dict, required: bool) -> int | None: ...
def _dimension(lines: _Lines, header: dict, required: bool = True) -> int | None:
    if "DIMENSION" not in header:
        if required:
            raise lines.error(lines.peek()[0] if lines.peek() else lines.last_line, "missing DIMENSION")
        return None
    value, lineno = header["DIMENSION"]
    try:
        n = int(value)
    except ValueError:
        raise lines.error(lineno, f"DIMENSION {value!r} is not an integer") from None
    if n < 2:
        raise lines.error(lineno, f"DIMENSION must be >= 2, got {n}")
    if n > MAX_VALIDATE_CITIES:
        raise lines.error(
            lineno, f"DIMENSION {n:,} is above the limit of {MAX_VALIDATE_CITIES:,} cities (kernel.limits)"
        )
    return n


def _read_nodes(lines: _Lines, n: int, section: str, start_line: int) -> np.ndarray:
    vals, where = _number_tokens(lines, 3 * n, section)
    if len(vals) % 3:
        raise lines.error(where[-1], f"{section}: a node line needs 'id x y'")
    if len(vals) < 3 * n:
        last = where[-1] if where else start_line
        raise lines.error(last, f"{section} has {len(vals) // 3} nodes but DIMENSION is {n}")
    arr = np.asarray(vals, dtype=float).reshape(n, 3)
    ids = arr[:, 0]
    for k, node in enumerate(ids):
        if not float(node).is_integer() or not 1 <= node <= n:
            raise lines.error(where[3 * k], f"{section}: node id {node:g} outside 1..{n}")
    order = ids.astype(int) - 1
    if len(np.unique(order)) != n:
        dup = int(np.bincount(order, minlength=n).argmax()) + 1
        raise lines.error(
            where[3 * int(np.flatnonzero(order == dup - 1)[1])], f"{section}: node {dup} given twice"
        )
    coords = np.empty((n, 2))
    coords[order] = arr[:, 1:]
    return coords


def _expect_eof(lines: _Lines) -> None:
    """The optional EOF line (TSPLIB makes it optional: pr1002.tsp ends without one)."""
    item = lines.next()
    if item is None:
        return
    lineno, text = item
    if _split_key(text)[0] != "EOF":
        raise lines.error(lineno, f"unexpected {text.split()[0]!r}")
    if lines.peek() is not None:
        raise lines.error(lines.peek()[0], "data after EOF")


def parse_tsp(text: str, source: str = "<text>") -> Instance:
    """Parse the text of a TSPLIB ``TYPE : TSP`` file (see :func:`read_tsp`)."""
    lines = _Lines(text, source)
    header = _read_header(lines)
    if "TYPE" not in header:
        raise lines.error(lines.peek()[0] if lines.peek() else lines.last_line, "missing TYPE")
    typ, tline = header["TYPE"]
    if typ.upper() != "TSP":
        raise lines.error(tline, f"unsupported TYPE {typ!r} (only TSP)")
    n = _dimension(lines, header)
    if "EDGE_WEIGHT_TYPE" not in header:
        raise lines.error(lines.peek()[0] if lines.peek() else lines.last_line, "missing EDGE_WEIGHT_TYPE")
    ewt, eline = header["EDGE_WEIGHT_TYPE"]
    ewt = ewt.upper()
    if ewt not in EDGE_WEIGHT_TYPES:
        raise lines.error(
            eline, f"unknown EDGE_WEIGHT_TYPE {ewt!r} (supported: {', '.join(EDGE_WEIGHT_TYPES)})"
        )
    fmt = None
    if "EDGE_WEIGHT_FORMAT" in header:
        fmt, fline = header["EDGE_WEIGHT_FORMAT"]
        fmt = fmt.upper()
        if fmt not in EDGE_WEIGHT_FORMATS:
            raise lines.error(
                fline, f"unknown EDGE_WEIGHT_FORMAT {fmt!r} (supported: {', '.join(EDGE_WEIGHT_FORMATS)})"
            )
        if ewt == "EXPLICIT" and fmt == "FUNCTION":
            raise lines.error(fline, "EDGE_WEIGHT_FORMAT FUNCTION needs a coordinate EDGE_WEIGHT_TYPE")
    explicit_fmt = ""  # the matrix layout, set (and used) only for EXPLICIT
    if ewt == "EXPLICIT":
        if fmt is None:
            raise lines.error(eline, "EXPLICIT needs an EDGE_WEIGHT_FORMAT")
        explicit_fmt = fmt
    coords = display = values = None
    while True:
        item = lines.peek()
        if item is None or _split_key(item[1])[0] == "EOF":
            break
        lineno, text_ = item
        key = _split_key(text_)[0]
        if key in _HEADER_KEYS:
            raise lines.error(lineno, f"{key} after the data sections")
        if key not in _SECTIONS:
            raise lines.error(lineno, f"unknown keyword {key!r}")
        lines.next()
        if key == "NODE_COORD_SECTION":
            coords = _read_nodes(lines, n, key, lineno)
        elif key == "DISPLAY_DATA_SECTION":
            display = _read_nodes(lines, n, key, lineno)
        elif key == "EDGE_WEIGHT_SECTION":
            if ewt != "EXPLICIT":
                raise lines.error(lineno, f"EDGE_WEIGHT_SECTION with EDGE_WEIGHT_TYPE {ewt}")
            want = _explicit_count(n, explicit_fmt)
            vals, where = _number_tokens(lines, want, key, kind=int)
            if len(vals) < want:
                raise lines.error(
                    where[-1] if where else lineno,
                    f"EDGE_WEIGHT_SECTION has {len(vals)} values, {fmt} with DIMENSION {n} needs {want}",
                )
            values = np.asarray(vals, dtype=np.int64)
        elif key == "FIXED_EDGES_SECTION":
            _number_tokens(lines, None, key, kind=int, stop_at=-1)
        else:
            raise lines.error(lineno, f"{key} in a TSP file")
    if ewt == "EXPLICIT":
        if values is None:
            raise lines.error(
                lines.peek()[0] if lines.peek() else lines.last_line, "missing EDGE_WEIGHT_SECTION"
            )
        W = matrix_from_values(values, n, explicit_fmt)
        if fmt == "FULL_MATRIX" and not np.array_equal(W, W.T):
            i, j = np.argwhere(W != W.T)[0]
            raise lines.error(
                header["EDGE_WEIGHT_FORMAT"][1], f"FULL_MATRIX is not symmetric at ({i + 1}, {j + 1})"
            )
        np.fill_diagonal(W, 0)
        xy = coords if coords is not None else display
    else:
        if coords is None:
            raise lines.error(
                lines.peek()[0] if lines.peek() else lines.last_line, "missing NODE_COORD_SECTION"
            )
        W = distance_matrix(coords, ewt)
        xy = coords
    _expect_eof(lines)
    name = header.get("NAME", (Path(source).stem, 0))[0]
    if name.endswith(".tsp"):
        name = name[:-4]
    return Instance(
        name, n, ewt, fmt if ewt == "EXPLICIT" else None, xy, W, header.get("COMMENT", ""), source
    )


def read_tsp(path) -> Instance:
    """Read a TSPLIB ``TYPE : TSP`` file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Instance

    Raises
    ------
    TsplibError
        ``<path>:<line>: <what>`` for malformed files; FileNotFoundError when absent.
    """
    path = Path(path)
    return parse_tsp(path.read_text(encoding="utf-8", errors="replace"), str(path))


def parse_tour(
    text: str, source: str = "<text>", dimension: int | None = None, strict: bool = True
) -> list[np.ndarray]:
    """Parse a TSPLIB ``TYPE : TOUR`` file (see :func:`read_tour`).  ``strict=False`` leaves
    the node count and range to the caller (a tour validator reports them as an invalid tour,
    not as an unreadable file)."""
    lines = _Lines(text, source)
    header = _read_header(lines)
    if "TYPE" in header and header["TYPE"][0].upper() != "TOUR":
        raise lines.error(header["TYPE"][1], f"unsupported TYPE {header['TYPE'][0]!r} (expected TOUR)")
    n = _dimension(lines, header, required=False)
    if n is None:
        n = dimension
    item = lines.next()
    if item is None or _split_key(item[1])[0] != "TOUR_SECTION":
        raise lines.error(item[0] if item else lines.last_line, "missing TOUR_SECTION")
    tours = []
    while True:
        vals, where = _number_tokens(lines, None, "TOUR_SECTION", kind=int, stop_at=-1)
        if not vals:
            break
        if vals[-1] != -1:
            raise lines.error(where[-1], "TOUR_SECTION is not terminated by -1")
        tour = np.asarray(vals[:-1], dtype=np.int64)
        if strict and n is not None and len(tour) != n:
            raise lines.error(where[-1], f"tour has {len(tour)} nodes but DIMENSION is {n}")
        if strict and n is not None and tour.size and (tour.min() < 1 or tour.max() > n):
            bad = int(tour[(tour < 1) | (tour > n)][0])
            raise lines.error(where[int(np.flatnonzero(tour == bad)[0])], f"node {bad} outside 1..{n}")
        tours.append(tour)
        item = lines.peek()
        if item is None or _is_keyword(item[1]):
            break
    if not tours:
        raise lines.error(lines.peek()[0] if lines.peek() else lines.last_line, "TOUR_SECTION is empty")
    _expect_eof(lines)
    return tours


def read_tour(path, dimension: int | None = None) -> list[np.ndarray]:
    """Read a TSPLIB ``TYPE : TOUR`` file.

    Parameters
    ----------
    path : str or Path
    dimension : int, optional
        Expected tour length when the file has no ``DIMENSION``.

    Returns
    -------
    list of ndarray of int64, each shape (DIMENSION,)
        The tours as written in the file (1-based ids).  LKH-3 MTSP tours have
        ``DIMENSION = n + m - 1`` with ids above ``n`` as depot copies.
    """
    path = Path(path)
    return parse_tour(path.read_text(encoding="utf-8", errors="replace"), str(path), dimension)


# ---------------------------------------------------------------------------------- writing


def format_tsp(inst: Instance) -> str:
    """The TSPLIB text of ``inst`` (coordinates, or the explicit matrix in its own layout)."""
    out = [f"NAME : {inst.name}"]
    if inst.comment:
        out.append(f"COMMENT : {inst.comment}")
    out += ["TYPE : TSP", f"DIMENSION : {inst.dimension}", f"EDGE_WEIGHT_TYPE : {inst.edge_weight_type}"]
    if inst.edge_weight_type == "EXPLICIT":
        fmt = inst.edge_weight_format or "FULL_MATRIX"
        out += [f"EDGE_WEIGHT_FORMAT : {fmt}", "EDGE_WEIGHT_SECTION"]
        vals = matrix_to_values(inst.weights, fmt)
        out += [" ".join(str(int(v)) for v in vals[k : k + 16]) for k in range(0, len(vals), 16)]
        if inst.coords is not None:
            out.append("DISPLAY_DATA_SECTION")
            out += [f"{k + 1} {x!r} {y!r}" for k, (x, y) in enumerate(inst.coords.tolist())]
    else:
        if inst.coords is None:
            raise InputError(f"{inst.name}: a {inst.edge_weight_type} instance needs coords")
        out.append("NODE_COORD_SECTION")
        out += [f"{k + 1} {x!r} {y!r}" for k, (x, y) in enumerate(inst.coords.tolist())]
    out.append("EOF")
    return "\n".join(out) + "\n"


def write_tsp(inst: Instance, path) -> Path:
    """Write ``inst`` as a TSPLIB TSP file (atomically)."""
    return atomic_write_text(path, format_tsp(inst))


def format_tour(tours, name: str = "tour", comment: str = "") -> str:
    """TSPLIB TOUR text of one or more 1-based tours (``-1`` terminated, then ``EOF``)."""
    tours = [
        np.asarray(t, dtype=np.int64)
        for t in (tours if isinstance(tours, (list, tuple)) and np.ndim(tours[0]) == 1 else [tours])
    ]
    out = [f"NAME : {name}"]
    if comment:
        out.append(f"COMMENT : {comment}")
    out += ["TYPE : TOUR", f"DIMENSION : {len(tours[0])}", "TOUR_SECTION"]
    for t in tours:
        out += [str(int(v)) for v in t] + ["-1"]
    out.append("EOF")
    return "\n".join(out) + "\n"


def write_tour(path, tours, name: str = "tour", comment: str = "") -> Path:
    """Write 1-based tour(s) as a TSPLIB TOUR file (atomically)."""
    return atomic_write_text(path, format_tour(tours, name, comment))
