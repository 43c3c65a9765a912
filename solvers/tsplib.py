"""TSPLIB reader (TSP and ATSP files, and TOUR files), distances exactly as TSPLIB95 defines.

Edge weight types: EXPLICIT (FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW,
LOWER_DIAG_ROW and their *_COL twins), EUC_2D, EUC_3D, CEIL_2D, MAN_2D, MAX_2D, ATT and GEO,
where (TSPLIB95, Reinelt 1995, section 2) with nint(x) = (int)(x + 0.5):

* EUC_2D: nint(sqrt(dx^2 + dy^2)); CEIL_2D: ceil(sqrt(dx^2 + dy^2)).
* ATT: r = sqrt((dx^2 + dy^2) / 10); t = nint(r); d = t + 1 if t < r else t.
* GEO: coordinates are DDD.MM (degrees, minutes); with PI = 3.141592,
  deg = (int) x, min = x - deg, rad = PI * (deg + 5 * min / 3) / 180; RRR = 6378.388;
  q1 = cos(lon_i - lon_j), q2 = cos(lat_i - lat_j), q3 = cos(lat_i + lat_j);
  d = (int)(RRR * acos(0.5 * ((1 + q1) * q2 - (1 - q1) * q3)) + 1).
  (The TSPLIB text writes nint for deg; its reference values, e.g. the published optima of
  burma14, ulysses16 and gr96, follow the truncation that every reference code uses.)

Node coordinates (or DISPLAY_DATA_SECTION coordinates of explicit files) become the problem's
features. Every malformed file raises ``TSPLIBError`` naming the file and line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import TSPLIBError
from .problem import Problem

_SECTIONS = {
    "NODE_COORD_SECTION", "EDGE_WEIGHT_SECTION", "DISPLAY_DATA_SECTION", "TOUR_SECTION",
    "FIXED_EDGES_SECTION", "DEPOT_SECTION", "DEMAND_SECTION", "EDGE_DATA_SECTION",
}
_KEYS = {
    "NAME", "TYPE", "COMMENT", "DIMENSION", "CAPACITY", "EDGE_WEIGHT_TYPE",
    "EDGE_WEIGHT_FORMAT", "EDGE_DATA_FORMAT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE",
}
_COORD_TYPES = {"EUC_2D": 2, "EUC_3D": 3, "CEIL_2D": 2, "MAN_2D": 2, "MAX_2D": 2,
                "ATT": 2, "GEO": 2}
#: the most nodes a file may have: its dense n x n cost matrix takes n^2 x 8 bytes (200 MB)
MAX_DIMENSION = 5_000
_FORMATS = {"FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
            "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL"}


@dataclass(frozen=True, eq=False)
class TSPLIBInstance:
    """A parsed TSPLIB file: its header fields and the problem it defines."""

    name: str
    type: str
    comment: str
    dimension: int
    edge_weight_type: str
    edge_weight_format: str | None
    problem: Problem
    source: str


def nint(x: np.ndarray) -> np.ndarray:
    """TSPLIB's nint: (int)(x + 0.5) for x >= 0."""
    return np.floor(np.asarray(x, dtype=float) + 0.5)


def coord_distances(xy: np.ndarray, kind: str) -> np.ndarray:
    """The TSPLIB distance matrix of coordinates ``xy`` (n x 2 or n x 3) for ``kind``."""
    xy = np.asarray(xy, dtype=float)
    if kind == "GEO":
        deg = np.trunc(xy)
        rad = 3.141592 * (deg + 5.0 * (xy - deg) / 3.0) / 180.0
        lat, lon = rad[:, 0], rad[:, 1]
        q1 = np.cos(lon[:, None] - lon[None, :])
        q2 = np.cos(lat[:, None] - lat[None, :])
        q3 = np.cos(lat[:, None] + lat[None, :])
        arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
        d = np.trunc(6378.388 * np.arccos(arg) + 1.0)
        np.fill_diagonal(d, 0.0)
        return d
    diff = xy[:, None, :] - xy[None, :, :]
    if kind == "MAN_2D":
        return nint(np.abs(diff).sum(axis=2))
    if kind == "MAX_2D":
        return np.maximum(nint(np.abs(diff[..., 0])), nint(np.abs(diff[..., 1])))
    sq = (diff ** 2).sum(axis=2)
    if kind in ("EUC_2D", "EUC_3D"):
        return nint(np.sqrt(sq))
    if kind == "CEIL_2D":
        return np.ceil(np.sqrt(sq))
    if kind == "ATT":
        r = np.sqrt(sq / 10.0)
        t = nint(r)
        return np.where(t < r, t + 1.0, t)
    raise ValueError(f"unsupported coordinate distance {kind}")


def explicit_matrix(values: np.ndarray, n: int, fmt: str) -> np.ndarray:
    """Assemble the n x n matrix from EDGE_WEIGHT_SECTION values in TSPLIB order."""
    if fmt == "FULL_MATRIX":
        return values.reshape(n, n).copy()
    col = fmt.endswith("_COL")
    base = fmt.replace("_COL", "_ROW")
    # a column-wise upper triangle is the row-wise lower triangle of the transpose
    if col:
        base = {"UPPER_ROW": "LOWER_ROW", "LOWER_ROW": "UPPER_ROW",
                "UPPER_DIAG_ROW": "LOWER_DIAG_ROW", "LOWER_DIAG_ROW": "UPPER_DIAG_ROW"}[base]
    k = {"UPPER_ROW": 1, "LOWER_ROW": -1, "UPPER_DIAG_ROW": 0, "LOWER_DIAG_ROW": 0}[base]
    if base.startswith("UPPER"):
        ii, jj = np.triu_indices(n, k=k)
    else:
        ii, jj = np.tril_indices(n, k=k)
    m = np.zeros((n, n))
    m[ii, jj] = values
    m[jj, ii] = values
    return m


def _expected_count(n: int, fmt: str) -> int:
    if fmt == "FULL_MATRIX":
        return n * n
    if "DIAG" in fmt:
        return n * (n + 1) // 2
    return n * (n - 1) // 2


def parse_tsplib(text: str, source: str = "<string>") -> TSPLIBInstance | tuple[int, ...]:
    """Parse TSPLIB text: a TSP/ATSP file gives a ``TSPLIBInstance``, a TOUR file a tuple."""
    header: dict[str, str] = {}
    comments: list[str] = []
    sections: dict[str, list[tuple[int, list[str]]]] = {}
    current: str | None = None

    def fail(line: int, msg: str) -> TSPLIBError:
        return TSPLIBError(f"{source}:{line}: {msg}")

    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        m = re.match(r"^([A-Z_][A-Z0-9_]*)\s*(?::\s*(.*))?$", line)
        word = m.group(1) if m else None
        if word == "EOF":
            break
        if word in _SECTIONS:
            current = word
            sections[current] = []
            continue
        if word in _KEYS or (m and m.group(2) is not None and current is None):
            if m.group(2) is None:
                raw_value = line[len(word):].strip()
            else:
                raw_value = m.group(2).strip()
            if word == "COMMENT":
                comments.append(raw_value)
            elif word not in _KEYS:
                raise fail(lineno, f"unknown specification keyword '{word}'")
            else:
                header[word] = raw_value
            current = None
            continue
        if current is None:
            raise fail(lineno, f"unexpected line {line[:40]!r} outside any section")
        sections[current].append((lineno, line.split()))

    kind = header.get("TYPE", "").split()[0].upper() if header.get("TYPE") else ""
    if kind not in ("TSP", "ATSP", "TOUR"):
        raise TSPLIBError(f"{source}: TYPE is {kind or 'missing'}; supported: TSP, ATSP, TOUR")
    try:
        n = int(header["DIMENSION"])
    except KeyError:
        raise TSPLIBError(f"{source}: DIMENSION is missing") from None
    except ValueError:
        raise TSPLIBError(
            f"{source}: DIMENSION {header['DIMENSION']!r} is not an integer") from None
    if n < 1:
        raise TSPLIBError(f"{source}: DIMENSION must be >= 1, got {n}")
    if n > MAX_DIMENSION:
        raise TSPLIBError(f"{source}: DIMENSION {n:,} is above the limit of {MAX_DIMENSION:,} "
                          "nodes (the cost matrix is dense)")
    fixed = [t for _, toks in sections.get("FIXED_EDGES_SECTION", ()) for t in toks if t != "-1"]
    if fixed:
        line = sections["FIXED_EDGES_SECTION"][0][0]
        raise fail(line, "FIXED_EDGES_SECTION is not supported: its edges would be ignored "
                         "(remove the section or fix the edges with large costs)")

    if kind == "TOUR":
        if "TOUR_SECTION" not in sections:
            raise TSPLIBError(f"{source}: TOUR file without TOUR_SECTION")
        tour: list[int] = []
        for lineno, toks in sections["TOUR_SECTION"]:
            for tok in toks:
                v = _int(tok, lineno, fail)
                if v == -1:
                    break
                if not 1 <= v <= n:
                    raise fail(lineno, f"tour node {v} out of range 1..{n}")
                tour.append(v - 1)
            else:
                continue
            break
        if sorted(tour) != list(range(n)):
            raise TSPLIBError(f"{source}: TOUR_SECTION does not visit each of the {n} nodes once")
        return tuple(tour)

    ewt = header.get("EDGE_WEIGHT_TYPE", "").upper()
    if not ewt:
        raise TSPLIBError(f"{source}: EDGE_WEIGHT_TYPE is missing")
    features = None
    fmt = None
    if ewt == "EXPLICIT":
        fmt = header.get("EDGE_WEIGHT_FORMAT", "").upper()
        if fmt not in _FORMATS:
            raise TSPLIBError(f"{source}: EDGE_WEIGHT_FORMAT {fmt or 'missing'} unsupported; "
                              f"supported: {', '.join(sorted(_FORMATS))}")
        if "EDGE_WEIGHT_SECTION" not in sections:
            raise TSPLIBError(f"{source}: EXPLICIT weights but no EDGE_WEIGHT_SECTION")
        rows = sections["EDGE_WEIGHT_SECTION"]
        vals = [(_num(t, ln, fail), ln) for ln, toks in rows for t in toks]
        want = _expected_count(n, fmt)
        if len(vals) != want:
            last = rows[-1][0] if rows else 0
            raise fail(last, f"EDGE_WEIGHT_SECTION has {len(vals)} values, {fmt} of "
                             f"dimension {n} needs {want}")
        if kind == "ATSP" and fmt != "FULL_MATRIX":
            raise TSPLIBError(f"{source}: ATSP needs EDGE_WEIGHT_FORMAT FULL_MATRIX, got {fmt}")
        cost = explicit_matrix(np.array([v for v, _ in vals]), n, fmt)
        if "DISPLAY_DATA_SECTION" in sections:
            features = _coords(sections["DISPLAY_DATA_SECTION"], n, 2, fail, source)
    elif ewt in _COORD_TYPES:
        if "NODE_COORD_SECTION" not in sections:
            raise TSPLIBError(f"{source}: EDGE_WEIGHT_TYPE {ewt} but no NODE_COORD_SECTION")
        features = _coords(sections["NODE_COORD_SECTION"], n, _COORD_TYPES[ewt], fail, source)
        cost = coord_distances(features, ewt)
    else:
        raise TSPLIBError(f"{source}: EDGE_WEIGHT_TYPE {ewt} unsupported; supported: "
                          f"EXPLICIT, {', '.join(_COORD_TYPES)}")
    if kind == "TSP" and not np.array_equal(cost, cost.T):
        raise TSPLIBError(f"{source}: TYPE TSP but the weights are not symmetric")
    off = ~np.eye(n, dtype=bool)
    if (cost[off] < 0).any():
        raise TSPLIBError(f"{source}: negative edge weights are not supported")
    name = header.get("NAME", Path(source).stem)
    problem = Problem(cost, closed=True, features=features, name=name)
    return TSPLIBInstance(name, kind, "\n".join(comments), n, ewt, fmt, problem, source)


def _num(tok: str, line: int, fail) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise fail(line, f"expected a number, got {tok!r}") from None
    if not math.isfinite(v):
        raise fail(line, f"expected a finite number, got {tok!r}")
    return v


def _int(tok: str, line: int, fail) -> int:
    try:
        return int(tok)
    except ValueError:
        raise fail(line, f"expected an integer node id, got {tok!r}") from None


def _coords(rows, n: int, dim: int, fail, source: str) -> np.ndarray:
    xy = np.full((n, dim), np.nan)
    for lineno, toks in rows:
        if len(toks) != dim + 1:
            raise fail(lineno, f"expected a node id and {dim} coordinates, got {len(toks)} "
                               f"field(s)")
        i = _int(toks[0], lineno, fail)
        if not 1 <= i <= n:
            raise fail(lineno, f"node id {i} out of range 1..{n}")
        if not np.isnan(xy[i - 1, 0]):
            raise fail(lineno, f"node id {i} given twice")
        xy[i - 1] = [_num(t, lineno, fail) for t in toks[1:]]
    missing = np.flatnonzero(np.isnan(xy[:, 0]))
    if missing.size:
        raise TSPLIBError(f"{source}: coordinates missing for node(s) "
                          f"{', '.join(str(v + 1) for v in missing[:5])}")
    return xy


def _read(path: str | Path) -> tuple[str, str]:
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8", errors="replace"), str(p)
    except OSError as exc:
        raise TSPLIBError(f"{p}: cannot read ({exc.strerror})") from None


def read_tsplib(path: str | Path) -> TSPLIBInstance:
    """Read a TSP or ATSP file."""
    text, source = _read(path)
    out = parse_tsplib(text, source)
    if not isinstance(out, TSPLIBInstance):
        raise TSPLIBError(f"{source}: is a TOUR file; use read_tour")
    return out


def load_tsplib(path: str | Path) -> Problem:
    """The problem of a TSP or ATSP file (closed tour, features = coordinates if any)."""
    return read_tsplib(path).problem


def read_tour(path: str | Path) -> tuple[int, ...]:
    """A TOUR file's order, 0-based."""
    text, source = _read(path)
    out = parse_tsplib(text, source)
    if isinstance(out, TSPLIBInstance):
        raise TSPLIBError(f"{source}: is a {out.type} file, not a TOUR file")
    return out


def format_tour(order, name: str, comment: str | None = None) -> str:
    """A TSPLIB TOUR file of ``order`` (0-based node indices): NAME, TYPE: TOUR, DIMENSION,
    TOUR_SECTION with 1-based nodes, -1, EOF. ``read_tour`` reads it back."""
    nodes = [int(v) for v in order]
    if sorted(nodes) != list(range(len(nodes))):
        raise TSPLIBError(f"tour {name!r}: the order must list every node 0..n-1 exactly once")
    clean = " ".join(str(name).split()) or "tour"
    lines = [f"NAME : {clean}"]
    if comment:
        lines.append(f"COMMENT : {' '.join(comment.split())}")
    lines += ["TYPE : TOUR", f"DIMENSION : {len(nodes)}", "TOUR_SECTION"]
    lines += [str(v + 1) for v in nodes]
    lines += ["-1", "EOF", ""]
    return "\n".join(lines)
