"""Workspaces: which wedges of the lattice are free, read from text, ROS maps or arrays.

``Workspace.free`` is a bool array of shape (ny, nx, 4) indexed ``[cy, cx, d]``; cell row
``cy = 0`` is the bottom of the map (world y grows upward), wedge ``d`` is 0 S, 1 E, 2 N, 3 W.
The lattice point (0, 0) sits at world ``origin`` (metres, in the map's frame) and the
lattice's x axis points at angle ``yaw`` in the map frame (0 unless a ROS map or the lattice
placement turned it). Planning works in the *lattice frame*: the map frame turned by -yaw
about ``origin``, so lattice cells are axis-aligned there; :meth:`Workspace.to_map` takes
lattice-frame points, headings or poses to the map frame at the output boundary (the
identity when ``yaw`` is 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from htetran_opt.errors import MapError
from htetran_opt.limits import MAX_FREE_WEDGES, MAX_GRID_CELLS, check_size

# Text-map characters -> blocked wedges (S, E, N, W). The four half cells are cut along a
# diagonal; the letter draws the blocked corner: L lower-left, J lower-right, F upper-left,
# 7 upper-right. The lower-case letters s, e, n, w keep only that one wedge free (a corner
# of a diagonal wall; the paper's grid is made of these triangles).
TEXT_CELLS = {
    ".": (False, False, False, False),
    "#": (True, True, True, True),
    "L": (True, False, False, True),
    "J": (True, True, False, False),
    "F": (False, False, True, True),
    "7": (False, True, True, False),
    "s": (False, True, True, True),
    "e": (True, False, True, True),
    "n": (True, True, False, True),
    "w": (True, True, True, False),
}


@dataclass(frozen=True)
class Workspace:
    free: np.ndarray
    cell_size_m: float
    origin: tuple[float, float] = (0.0, 0.0)
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)
    yaw: float = 0.0

    def __post_init__(self):
        free = np.asarray(self.free)
        if free.ndim != 3 or free.shape[2] != 4:
            raise MapError(f"{self.name or 'workspace'}: free mask must have shape (ny, nx, 4)")
        object.__setattr__(self, "free", free.astype(bool))
        object.__setattr__(self, "yaw", float(self.yaw))

    def to_map(self, xy, heading=None):
        """Lattice-frame points ``xy`` (..., 2) [m] (and headings [rad]) in the map frame:
        turned by ``yaw`` about ``origin``. Returns the points, or (points, headings)."""
        xy = np.asarray(xy, dtype=float)
        if self.yaw:
            o = np.asarray(self.origin, dtype=float)
            c, s = np.cos(self.yaw), np.sin(self.yaw)
            xy = (xy - o) @ np.array([[c, s], [-s, c]]) + o
        if heading is None:
            return xy
        return xy, np.asarray(heading, dtype=float) + self.yaw

    @property
    def free_floor_m2(self) -> float:
        """The map's free floor [m²]: free pixels for an image map, else the free wedges."""
        return float(self.meta.get("free_floor_m2", self.free_area_m2()))

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape[:2]

    @property
    def n_free(self) -> int:
        return int(self.free.sum())

    def wedge_id(self, cx, cy, d):
        nx = self.free.shape[1]
        return (np.asarray(cy) * nx + np.asarray(cx)) * 4 + np.asarray(d)

    def wedge_of(self, wid):
        nx = self.free.shape[1]
        wid = np.asarray(wid)
        d = wid % 4
        cell = wid // 4
        return cell % nx, cell // nx, d

    def regions(self) -> tuple[np.ndarray, int]:
        """Label edge-connected free regions; returns (labels (ny, nx, 4), count).

        Labels are 1..count; blocked wedges are 0.
        """
        free = self.free
        ny, nx, _ = free.shape
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        ids = np.arange(ny * nx * 4).reshape(ny, nx, 4)
        pairs = []
        for d in range(4):  # inside a cell: d ~ d+1
            a, b = free[:, :, d], free[:, :, (d + 1) % 4]
            m = a & b
            pairs.append((ids[:, :, d][m], ids[:, :, (d + 1) % 4][m]))
        m = free[1:, :, 0] & free[:-1, :, 2]  # S of row cy ~ N of row cy-1
        pairs.append((ids[1:, :, 0][m], ids[:-1, :, 2][m]))
        m = free[:, :-1, 1] & free[:, 1:, 3]  # E of col cx ~ W of col cx+1
        pairs.append((ids[:, :-1, 1][m], ids[:, 1:, 3][m]))
        rows = np.concatenate([p[0] for p in pairs])
        cols = np.concatenate([p[1] for p in pairs])
        n = ny * nx * 4
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
        _, comp = connected_components(graph, directed=False)
        comp = comp.reshape(ny, nx, 4)
        labels = np.zeros((ny, nx, 4), dtype=np.int64)
        uniq, inverse = np.unique(comp[free], return_inverse=True)
        labels[free] = inverse + 1
        return labels, len(uniq)

    def free_area_m2(self) -> float:
        return self.n_free * self.cell_size_m**2 / 4.0


def _require_free(ws: Workspace, where: str) -> Workspace:
    if ws.n_free == 0:
        raise MapError(f"{where}: the map has no free space")
    ny, nx = ws.shape
    check_size(f"lattice of {nx} x {ny} cells", nx * ny, MAX_GRID_CELLS, where=where,
               unit="cells", error=MapError)
    check_size("free space", ws.n_free, MAX_FREE_WEDGES, where=where, unit="wedges",
               error=MapError)
    return ws


def from_text(text: str, cell_size_m: float, *, where: str = "<text>", origin=(0.0, 0.0),
              name: str = "") -> Workspace:
    """Parse a text map: one character per cell, the first line is the top row."""
    lines = [ln.rstrip("\r\n") for ln in text.splitlines()]
    while lines and not lines[-1].strip():
        lines.pop()
    while lines and not lines[0].strip():
        lines.pop(0)
    if not lines:
        raise MapError(f"{where}: empty map")
    width = len(lines[0])
    ny = len(lines)
    check_size(f"text map of {width} x {ny} cells", width * ny, MAX_GRID_CELLS, where=where,
               unit="cells", error=MapError)
    free = np.zeros((ny, width, 4), dtype=bool)
    for row, line in enumerate(lines):
        if len(line) != width:
            raise MapError(
                f"{where}:{row + 1}: ragged row of {len(line)} cells, expected {width}"
            )
        cy = ny - 1 - row
        for col, ch in enumerate(line):
            if ch not in TEXT_CELLS:
                raise MapError(
                    f"{where}:{row + 1}:{col + 1}: unknown map character {ch!r} "
                    f"(expected one of {' '.join(TEXT_CELLS)})"
                )
            free[cy, col] = [not b for b in TEXT_CELLS[ch]]
    return _require_free(Workspace(free, cell_size_m, tuple(origin), name or where), where)


def to_text(ws: Workspace) -> str:
    """Inverse of :func:`from_text` for masks made of whole and half cells."""
    inverse = {tuple(not b for b in v): k for k, v in TEXT_CELLS.items()}
    rows = []
    for cy in range(ws.shape[0] - 1, -1, -1):
        row = []
        for cx in range(ws.shape[1]):
            key = tuple(bool(v) for v in ws.free[cy, cx])
            if key not in inverse:
                raise MapError(f"cell ({cx}, {cy}) has a wedge pattern text maps cannot write")
            row.append(inverse[key])
        rows.append("".join(row))
    return "\n".join(rows) + "\n"


def from_array(array, cell_size_m: float, *, origin=(0.0, 0.0), name: str = "<array>") -> Workspace:
    """A numpy array: (ny, nx) True/1 = free cells, or (ny, nx, 4) free wedges; row 0 = bottom."""
    arr = np.asarray(array)
    if arr.dtype.kind not in "biuf":
        raise MapError(f"{name}: array must hold numbers 0/1 or booleans, got dtype {arr.dtype}")
    if arr.ndim == 2:
        arr = np.repeat(arr[:, :, None], 4, axis=2)
    if arr.ndim != 3 or arr.shape[2] != 4:
        raise MapError(f"{name}: array must have shape (ny, nx) or (ny, nx, 4), got {arr.shape}")
    if arr.size and not np.isin(arr, (0, 1)).all():
        raise MapError(f"{name}: array values must be 0 or 1")
    return _require_free(Workspace(arr.astype(bool), cell_size_m, tuple(origin), name), name)
