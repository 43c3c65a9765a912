"""Where the lattice lies on an occupancy image: offset and rotation that keep the most floor.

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

The search (:func:`search`): candidate yaws are the dominant wall directions of the image
(peaks of a magnitude-weighted histogram of gradient orientations modulo 90°; a peak within
0.5° of the image axes counts as the image axes). Per yaw the offset is scanned along each
lattice axis apart (a wall along one axis cares only about the offset across it) and the
best few of each axis are combined, scored by the free-wedge count; the best few are
re-scored by the wedges a tiling could cover at best (:func:`coverable`: free wedges that
some placement covers, in whole tiles per region). A large image is scored on windows with
the most boundary pixels, and only the chosen placement is computed on all of it.
"""

from __future__ import annotations

import math
import time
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


def _gradients(img: FloorImage, border: int = 3):
    """Magnitudes and directions of the blurred image's gradients, ``border`` pixels off its
    edge (a window's edge is not a wall)."""
    f = _blur(img.pad.astype(np.float32), 2)  # a staircase edge reads as its true direction
    gx = (f[:-2, 2:] + 2 * f[1:-1, 2:] + f[2:, 2:]) - (f[:-2, :-2] + 2 * f[1:-1, :-2] + f[2:, :-2])
    gy = (f[2:, :-2] + 2 * f[2:, 1:-1] + f[2:, 2:]) - (f[:-2, :-2] + 2 * f[:-2, 1:-1] + f[:-2, 2:])
    m = np.hypot(gx, gy)
    if border:
        m[:border], m[-border:], m[:, :border], m[:, -border:] = 0, 0, 0, 0
    sel = m > 0
    return m[sel].astype(np.float64), np.arctan2(gy[sel], gx[sel]).astype(np.float64)


def dominant_yaws(img, k: int = 2, min_share: float = 0.1) -> list[float]:
    """Up to ``k`` dominant wall directions [rad, in [-π/4, π/4)] of the image (or of a list
    of windows of it): peaks of the gradient-magnitude-weighted histogram of edge orientations
    modulo 90° (1° bins, smoothed), refined by the weighted circular mean near each peak."""
    parts = [_gradients(i) for i in (img if isinstance(img, list | tuple) else [img])]
    w = np.concatenate([p[0] for p in parts])
    phi = np.concatenate([p[1] for p in parts])
    if len(w) == 0:
        return []
    folded = np.mod(phi, math.pi / 2)  # [0, 90°)
    bins = np.floor(np.degrees(folded)).astype(np.int64) % 90
    hist = np.bincount(bins, weights=w, minlength=90)
    smooth = sum(np.roll(hist, s) * wt for s, wt in ((-2, 1), (-1, 2), (0, 3), (1, 2), (2, 1)))
    total = smooth.sum()
    out: list[float] = []
    for b in np.argsort(-smooth, kind="stable"):
        if len(out) >= k or smooth[b] < min_share * total:
            break
        centre = math.radians(b + 0.5)
        if any(_angle_gap(centre, y) < math.radians(6) for y in out):
            continue
        near = np.abs(_wrap90(folded - centre)) < math.radians(5)
        z = np.sum(w[near] * np.exp(4j * folded[near]))
        out.append(float(_wrap90(np.angle(z) / 4)))
    return out


def _blur(f: np.ndarray, r: int) -> np.ndarray:
    """Two passes of a (2r+1)² box filter (edges clamped), via cumulative sums."""
    for _ in range(2):
        for axis in (0, 1):
            g = np.pad(f, [(r + 1, r) if a == axis else (0, 0) for a in (0, 1)], mode="edge")
            c = np.cumsum(g, axis=axis, dtype=np.float64)
            n = f.shape[axis]
            hi = np.take(c, np.arange(2 * r + 1, 2 * r + 1 + n), axis=axis)
            lo = np.take(c, np.arange(0, n), axis=axis)
            f = ((hi - lo) / (2 * r + 1)).astype(np.float32)
    return f


def _wrap90(a):
    """Angle(s) modulo 90°, into [-45°, 45°)."""
    q = math.pi / 2
    return np.mod(np.asarray(a) + q / 2, q) - q / 2


def _angle_gap(a: float, b: float) -> float:
    return abs(float(_wrap90(a - b)))


@dataclass(frozen=True)
class SearchResult:
    lattice: Lattice
    score: int  # free wedges (or covered wedges when rescored)
    scored_by: str  # "free_wedges" or "coverable"
    candidates: int
    yaws: tuple[float, ...]
    wall_time_s: float


def _windows(img: FloorImage, max_pixels: int, block: int = 192):
    """Up to ``max_pixels`` of the image in square windows, those with the most boundary
    pixels (where placements differ): [(window image, x0, y0 [m] of its lower-left corner)]."""
    nbr, nbc = -(-img.rows // block), -(-img.cols // block)
    bc = np.clip((img.boundary[:, 0] / img.res) // block, 0, nbc - 1).astype(np.int64)
    br = np.clip((img.boundary[:, 1] / img.res) // block, 0, nbr - 1).astype(np.int64)
    count = np.bincount(br * nbc + bc, minlength=nbr * nbc)
    out = []
    for b in np.argsort(-count, kind="stable")[:max(1, max_pixels // block**2)]:
        if count[b] == 0:
            break
        r0, c0 = (b // nbc) * block, (b % nbc) * block  # rows from the bottom
        win = img.okb[r0:r0 + block, c0:c0 + block]
        out.append((FloorImage(win[::-1], img.res), c0 * img.res, r0 * img.res))
    return out


def search(img: FloorImage, cell_m: float, *, steps: int = 24, top: int = 3,
           rescore: int = 3, rescore_max_wedges: int = 40000,
           max_pixels: int = 150_000) -> SearchResult:
    """The placement keeping the most coverable floor (see the module docstring).

    Per candidate yaw the offset is searched along each lattice axis apart (``steps`` offsets
    within one cell; a wall along one axis cares only about the offset across it), then the
    ``top`` best of each axis are combined. ``rescore``: how many of the best placements by
    free-wedge count are re-scored by :func:`coverable` (what a tiling could cover), when
    their free wedges number at most ``rescore_max_wedges``.

    An image of more than ``max_pixels`` pixels is scored on windows of that many pixels in
    all, those with the most boundary pixels (12 offset steps then), and only the chosen
    placement is computed on the whole image."""
    t0 = time.perf_counter()
    windows = None
    if img.rows * img.cols > max_pixels:
        windows = _windows(img, max_pixels)
        steps = min(steps, 12)
    # the dominant wall directions (one within 0.5° of the image axes is the image axes);
    # the image axes too only when walls run along them
    peaks = dominant_yaws([w for w, _, _ in windows] if windows else img)
    yaws = list(dict.fromkeys(0.0 if _angle_gap(y, 0.0) <= math.radians(0.5) else y
                              for y in peaks)) or [0.0]
    seen: dict[tuple[float, int, int], tuple[int, int, Lattice | Placement]] = {}

    def score(yaw: float, fx: int, fy: int) -> int:
        key = (yaw, fx % steps, fy % steps)
        if key not in seen:
            c, s = math.cos(yaw), math.sin(yaw)
            u, v = key[1] * cell_m / steps, key[2] * cell_m / steps
            p = Placement(c * u - s * v, s * u + c * v, yaw)
            if windows:
                n = sum(int(free_wedges(w, cell_m, Placement(p.x - x0, p.y - y0, yaw)).free.sum())
                        for w, x0, y0 in windows)
                seen[key] = (n, len(seen), p)
            else:
                lat = free_wedges(img, cell_m, p)
                seen[key] = (int(lat.free.sum()), len(seen), lat)
        return seen[key][0]

    for yaw in yaws:
        bx = sorted(range(steps), key=lambda f: (-score(yaw, f, 0), f))[:top]
        by = sorted(range(steps), key=lambda f: (-score(yaw, 0, f), f))[:top]
        for fx in bx:
            for fy in by:
                score(yaw, fx, fy)
    scored = sorted(seen.values(), key=lambda t: (-t[0], t[1]))
    if windows:
        best = free_wedges(img, cell_m, scored[0][2])
        return SearchResult(best.trimmed(), int(best.free.sum()), "free_wedges_in_windows",
                            len(seen), tuple(yaws), time.perf_counter() - t0)
    best, how = scored[0][2], "free_wedges"
    value = scored[0][0]
    if rescore > 1 and value <= rescore_max_wedges:
        ranked = [(coverable(lat.trimmed().free, cell_m), -k, lat)
                  for _, k, lat in scored[:rescore]]
        value, _, best = max(ranked, key=lambda t: (t[0], t[1]))
        how = "coverable"
    return SearchResult(best.trimmed(), int(value), how, len(seen), tuple(yaws),
                        time.perf_counter() - t0)


def coverable(free: np.ndarray, cell_m: float = 1.0) -> int:
    """Wedges a tiling could cover at best by a cheap count: per free region, the wedges that
    some robot placement on free wedges covers, rounded down to whole tiles."""
    from htetran_opt.maps.workspace import Workspace
    from htetran_opt.model.lattice import placement_table

    if not free.any():
        return 0
    ny, nx, _ = free.shape
    pad = 2  # placements reach at most 2 cells from their anchor
    f = np.zeros((ny + 2 * pad, nx + 2 * pad, 4), dtype=bool)
    f[pad:pad + ny, pad:pad + nx] = free
    hit = np.zeros_like(f)
    for rel in placement_table():  # (4, 3): cell offsets and wedge of each block
        ok = np.ones((ny + 2 * pad, nx + 2 * pad), dtype=bool)
        for dx, dy, d in rel:
            ok &= np.roll(f[:, :, d], (-int(dy), -int(dx)), axis=(0, 1))
        for dx, dy, d in rel:
            hit[:, :, d] |= np.roll(ok, (int(dy), int(dx)), axis=(0, 1))
    hit = hit[pad:pad + ny, pad:pad + nx] & free
    labels, k = Workspace(free, cell_m).regions()
    per = np.bincount(labels[hit], minlength=k + 1)[1:]
    return int(4 * (per // 4).sum())


LATTICE_MODES = ("auto", "origin")


def parse_lattice(text, where: str = "--lattice"):
    """``auto`` | ``origin`` | ``X,Y,YAW`` (map frame: metres, metres, degrees) ->
    ``"auto"``, ``"origin"`` or ``(x, y, yaw_rad)``."""
    from htetran_opt.errors import MapError

    if isinstance(text, tuple | list) and len(text) == 3:
        return tuple(float(v) for v in text)
    t = str(text).strip().lower()
    if t in LATTICE_MODES:
        return t
    parts = t.split(",")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise MapError(f"{where}: expected auto, origin or X,Y,YAW (metres, metres, degrees), "
                       f"got {text!r}")
    return vals[0], vals[1], math.radians(vals[2])


def place(ok: np.ndarray, res_m: float, cell_m: float, map_origin, lattice,
          where: str = "map"):
    """The free wedges of ``lattice`` (``auto`` or ``(x, y, yaw)`` in the map frame) on the
    free-pixel image ``ok`` of a map whose lower-left pixel corner is at ``map_origin``
    (x, y, yaw). Returns (free (ny, nx, 4), map-frame origin of cell (0, 0), map-frame yaw,
    a record for plan.json)."""
    from htetran_opt.errors import MapError
    from htetran_opt.limits import MAX_GRID_CELLS, check_size

    ox, oy, oyaw = (float(v) for v in map_origin)
    img = FloorImage(ok, res_m)
    w, h = img.size_m
    check_size("lattice grid", math.ceil(math.hypot(w, h) / cell_m + 2) ** 2, MAX_GRID_CELLS,
               where=where, unit="cells", error=MapError)
    c, s = math.cos(oyaw), math.sin(oyaw)
    if lattice == "auto":
        found = search(img, cell_m)
        lat = found.lattice
        info = {"mode": "auto", "scored_by": found.scored_by, "candidates": found.candidates,
                "yaws_tried_deg": [math.degrees(y) for y in found.yaws],
                "search_s": found.wall_time_s}
    else:
        x, y, yaw = lattice
        dx, dy = x - ox, y - oy  # the map point in the image frame
        p = Placement(c * dx + s * dy, -s * dx + c * dy, yaw - oyaw)
        lat = free_wedges(img, cell_m, p).trimmed()
        info = {"mode": "given"}
    cx, cy = lat.corner(cell_m)
    origin = (ox + c * cx - s * cy, oy + s * cx + c * cy)
    yaw = math.remainder(oyaw + lat.placement.yaw, 2 * math.pi)
    info.update({"origin": list(origin), "yaw_rad": yaw, "yaw_deg": math.degrees(yaw)})
    return lat.free, origin, yaw, info
