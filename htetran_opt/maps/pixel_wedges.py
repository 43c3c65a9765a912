"""Lattice placements on an occupancy image and their exact free wedges.

Frames: the *image frame* has its origin at the lower-left corner of the image, x along the
pixel columns, y up the rows (metres). A lattice placement ``(x, y, yaw)`` puts lattice point
(0, 0) at image point (x, y) with the lattice's x axis at angle ``yaw``; lattice cell units
``u`` map to the image as ``(x, y) + a · R(yaw) · u``. The lattice is invariant under quarter
turns and whole-cell shifts, so offsets matter modulo one cell and yaw modulo 90°.

Free wedges follow the map rule (a wedge is free only if every pixel it overlaps with
positive area is free and known; outside the image is blocked), computed exactly for any
placement without visiting every pixel: the pixels a convex wedge overlaps form an
edge-connected set, so a wedge whose centroid pixel is free is blocked exactly when it
overlaps a *boundary* pixel (a blocked pixel next to a free one). Only boundary pixels are
tested against wedges (separating axes), which makes one placement cost O(boundary length +
cells).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_EPS = 1e-9  # cell units: coincident pixel / wedge edges are not overlap
# wedge centroids in cell units, d = 0 S, 1 E, 2 N, 3 W
_CENTROIDS = np.array([[0.5, 1 / 6], [5 / 6, 0.5], [0.5, 5 / 6], [1 / 6, 0.5]])


@dataclass(frozen=True)
class Placement:
    """Lattice point (0, 0) at ``(x, y)`` [m] with its x axis at ``yaw`` [rad], image frame."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Lattice:
    """The free wedges of one placement: ``free`` (ny, nx, 4) over the cells ``i0..i0+nx-1``,
    ``j0..j0+ny-1`` of the placed lattice; :meth:`corner` is where cell (i0, j0) starts."""

    placement: Placement
    free: np.ndarray
    i0: int
    j0: int

    def corner(self, cell_m: float) -> tuple[float, float]:
        """Image-frame position [m] of the lower-left corner of the mask's cell (0, 0)."""
        p = self.placement
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        u, v = self.i0 * cell_m, self.j0 * cell_m
        return p.x + c * u - s * v, p.y + s * u + c * v

    def trimmed(self) -> Lattice:
        """The same lattice cut to the bounding box of its free cells."""
        any_free = self.free.any(axis=2)
        rows, cols = np.flatnonzero(any_free.any(axis=1)), np.flatnonzero(any_free.any(axis=0))
        if len(rows) == 0:
            return self
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        return Lattice(self.placement, self.free[r0:r1, c0:c1].copy(), self.i0 + int(c0),
                       self.j0 + int(r0))


class FloorImage:
    """A free-pixel image (row 0 = top, True = free and known) prepared for placement tests."""

    def __init__(self, ok: np.ndarray, res_m: float):
        okb = np.asarray(ok, dtype=bool)[::-1]  # row 0 = bottom from here on
        self.okb = okb
        self.rows, self.cols = okb.shape
        self.res = float(res_m)
        pad = np.zeros((self.rows + 2, self.cols + 2), dtype=bool)  # outside = blocked
        pad[1:-1, 1:-1] = okb
        self.pad = pad
        near_free = np.zeros_like(pad)
        near_free[1:, :] |= pad[:-1, :]
        near_free[:-1, :] |= pad[1:, :]
        near_free[:, 1:] |= pad[:, :-1]
        near_free[:, :-1] |= pad[:, 1:]
        r, c = np.nonzero(~pad & near_free)
        # centres of the boundary pixels, image frame [m] (pad index 1 is image pixel 0)
        self.boundary = np.column_stack([(c - 0.5) * self.res, (r - 0.5) * self.res])
        self.n_free = int(okb.sum())

    @property
    def free_area_m2(self) -> float:
        return self.n_free * self.res**2

    @property
    def size_m(self) -> tuple[float, float]:
        return self.cols * self.res, self.rows * self.res


def _grid(img: FloorImage, cell_m: float, p: Placement) -> tuple[int, int, int, int]:
    """Cell range (i0, j0, nx, ny) of the placed lattice that covers the image."""
    w, h = img.size_m
    corners = np.array([[0, 0], [w, 0], [0, h], [w, h]], dtype=float) - [p.x, p.y]
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    u = (corners @ np.array([[c, -s], [s, c]])) / cell_m  # R(-yaw) applied to row vectors
    i0, j0 = np.floor(u.min(axis=0) + 1e-9).astype(int)
    i1, j1 = np.ceil(u.max(axis=0) - 1e-9).astype(int)
    return int(i0), int(j0), int(i1 - i0), int(j1 - j0)


def free_wedges(img: FloorImage, cell_m: float, p: Placement) -> Lattice:
    """The exact free-wedge mask of placement ``p`` (see the module docstring)."""
    i0, j0, nx, ny = _grid(img, cell_m, p)
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    rot = np.array([[c, -s], [s, c]])
    # 1. the pixel under every wedge centroid must be free
    cells = np.stack(np.meshgrid(np.arange(nx) + i0, np.arange(ny) + j0), axis=-1)  # (ny,nx,2)
    u = cells[:, :, None, :] + _CENTROIDS[None, None]  # (ny, nx, 4, 2) cell units
    xy = (u * cell_m) @ rot.T + [p.x, p.y]
    pc = np.floor(xy[..., 0] / img.res).astype(np.int64) + 1
    pr = np.floor(xy[..., 1] / img.res).astype(np.int64) + 1
    inside = (pc >= 0) & (pc < img.cols + 2) & (pr >= 0) & (pr < img.rows + 2)
    free = np.zeros((ny, nx, 4), dtype=bool)
    free[inside] = img.pad[pr[inside], pc[inside]]
    # 2. no boundary pixel may overlap the wedge
    if len(img.boundary):
        hit_cells = _boundary_hits(img, cell_m, p, rot, i0, j0, nx, ny)
        free.reshape(-1)[hit_cells] = False
    return Lattice(p, free, i0, j0)


def _boundary_hits(img, cell_m, p, rot, i0, j0, nx, ny) -> np.ndarray:
    """Flat wedge indices (into (ny, nx, 4)) that some boundary pixel overlaps with area > 0."""
    h = img.res / 2
    # pixel centres and corner offsets in lattice cell units (relative to cell (i0, j0))
    uc = ((img.boundary - [p.x, p.y]) @ rot) / cell_m - [i0, j0]
    corners = (np.array([[-h, -h], [h, -h], [h, h], [-h, h]]) @ rot) / cell_m  # (4, 2)
    r = np.abs(corners).max(axis=0)
    lo = np.floor(uc - r + _EPS).astype(np.int64)
    hi = np.floor(uc + r - _EPS).astype(np.int64)
    span = int(np.max(hi - lo, initial=0)) + 1
    out = []
    for dx in range(span):
        for dy in range(span):
            cx, cy = lo[:, 0] + dx, lo[:, 1] + dy
            ok = (cx <= hi[:, 0]) & (cy <= hi[:, 1]) & (cx >= 0) & (cx < nx) & (cy >= 0) & (
                cy < ny)
            if not ok.any():
                continue
            cxo, cyo = cx[ok], cy[ok]
            local = uc[ok] - np.column_stack([cxo, cyo])  # pixel centre in the cell's frame
            for d in range(4):
                hit = _square_hits_wedge(local, corners, d)
                if hit.any():
                    out.append((cyo[hit] * nx + cxo[hit]) * 4 + d)
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


def _square_hits_wedge(centre: np.ndarray, corners: np.ndarray, d: int) -> np.ndarray:
    """Does the square (``centre`` (k, 2) + ``corners`` (4, 2), cell units) overlap wedge d
    of the unit cell with positive area? Separating axes: the wedge's three edge normals and
    the square's two; the square is turned by -d·90° about the cell centre so the wedge is S."""
    ang = -d * math.pi / 2
    c, s = round(math.cos(ang)), round(math.sin(ang))
    rot = np.array([[c, -s], [s, c]], dtype=float)
    cen = (centre - 0.5) @ rot.T + 0.5
    cor = corners @ rot.T
    e = _EPS
    hit = np.ones(len(cen), dtype=bool)
    # wedge S: (0, 0), (1, 0), (0.5, 0.5); its projections on y, x - y, x + y
    for axis, lo, hi in (((0.0, 1.0), 0.0, 0.5), ((1.0, -1.0), 0.0, 1.0), ((1.0, 1.0), 0.0, 1.0)):
        a = np.asarray(axis)
        mid = cen @ a
        ext = np.abs(cor @ a).max()
        hit &= (mid + ext > lo + e) & (mid - ext < hi - e)
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.5]])
    for k in (1, 3):  # the square's two edge directions are its normals
        a = cor[k] - cor[0]
        a = a / np.hypot(*a)
        mid = cen @ a
        ext = np.abs(cor @ a).max()
        t = tri @ a
        hit &= (mid + ext > t.min() + e) & (mid - ext < t.max() - e)
    return hit
