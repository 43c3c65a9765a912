"""Where the lattice lies on an occupancy image: offset and rotation that keep the most floor.

The geometry (placements, the exact free wedges of one) is :mod:`htetran_opt.maps.pixel_wedges`;
the candidate rotations are the image's dominant wall directions
(:mod:`htetran_opt.maps.wall_directions`: a peak within 0.5° of the image axes counts as the
image axes).

The search (:func:`search`): per candidate yaw the offset is scanned along each lattice axis
apart (a wall along one axis cares only about the offset across it) and the best few of each
axis are combined, scored by the free-wedge count; the best of them is refined jointly in
offset and rotation (a pattern search: half-step shifts along the lattice axes and 0.1° turns
about the image centre, the steps halved twice); the best few are re-scored by the wedges a
tiling could cover at best (:func:`coverable`: free wedges that some placement covers, in
whole tiles per region). A large image is scored on windows with the most boundary pixels;
the refined and the unrefined best are then computed on all of it and the better one kept.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from htetran_opt.maps.pixel_wedges import FloorImage, Lattice, Placement, free_wedges
from htetran_opt.maps.wall_directions import angle_gap, dominant_yaws


@dataclass(frozen=True)
class SearchResult:
    lattice: Lattice
    score: int  # free wedges (or covered wedges when rescored)
    scored_by: str  # "free_wedges" or "coverable"
    candidates: int
    yaws: tuple[float, ...]
    wall_time_s: float
    cpu_time_s: float = 0.0  # this process's CPU time (the wall time an idle machine gives)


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
           max_pixels: int = 150_000, refine: bool = True) -> SearchResult:
    """The placement keeping the most coverable floor (see the module docstring).

    Per candidate yaw the offset is searched along each lattice axis apart (``steps`` offsets
    within one cell; a wall along one axis cares only about the offset across it), then the
    ``top`` best of each axis are combined. ``rescore``: how many of the best placements by
    free-wedge count are re-scored by :func:`coverable` (what a tiling could cover), when
    their free wedges number at most ``rescore_max_wedges``.

    ``refine``: then move the best placement by half an offset step along either lattice
    axis or turn it by 0.1° about the image centre while that frees more wedges, halving the
    steps twice (:func:`_refine`).

    An image of more than ``max_pixels`` pixels is scored on windows of that many pixels in
    all, those with the most boundary pixels (12 offset steps then), and only the refined and
    the grid's best placement are computed on the whole image."""
    t0, c0 = time.perf_counter(), time.process_time()
    windows = None
    if img.rows * img.cols > max_pixels:
        windows = _windows(img, max_pixels)
        steps = min(steps, 12)
    # the dominant wall directions (one within 0.5° of the image axes is the image axes);
    # the image axes too only when walls run along them
    peaks = dominant_yaws([w for w, _, _ in windows] if windows else img)
    yaws = list(dict.fromkeys(0.0 if angle_gap(y, 0.0) <= math.radians(0.5) else y
                              for y in peaks)) or [0.0]
    seen: dict[tuple, tuple[int, int, Lattice | Placement]] = {}

    def count(key, p: Placement) -> int:
        """Free wedges of ``p`` (in the windows of a large image), remembered under ``key``."""
        if key not in seen:
            if windows:
                n = sum(int(free_wedges(w, cell_m, Placement(p.x - x0, p.y - y0, p.yaw)).free.sum())
                        for w, x0, y0 in windows)
                seen[key] = (n, len(seen), p)
            else:
                lat = free_wedges(img, cell_m, p)
                seen[key] = (int(lat.free.sum()), len(seen), lat)
        return seen[key][0]

    def score(yaw: float, fx: int, fy: int) -> int:
        key = (yaw, fx % steps, fy % steps)
        u, v = key[1] / steps, key[2] / steps
        return count(key, _moved(Placement(0.0, 0.0, yaw), u, v, 0.0, cell_m, img.size_m))

    for yaw in yaws:
        bx = sorted(range(steps), key=lambda f: (-score(yaw, f, 0), f))[:top]
        by = sorted(range(steps), key=lambda f: (-score(yaw, 0, f), f))[:top]
        for fx in bx:
            for fy in by:
                score(yaw, fx, fy)
    scored = sorted(seen.values(), key=lambda t: (-t[0], t[1]))
    grid_best = scored[0][2]
    if refine:  # joint offset + rotation refinement of the best grid point
        start = grid_best if isinstance(grid_best, Placement) else grid_best.placement
        _refine(start, scored[0][0], lambda q: count(("refine", q), q), cell_m / steps,
                img.size_m, cell_m)
        scored = sorted(seen.values(), key=lambda t: (-t[0], t[1]))
    if windows:  # the windows are a proxy: the refined placement must win on the whole image
        best = max((free_wedges(img, cell_m, p) for p in dict.fromkeys(
            (scored[0][2], grid_best))), key=lambda lat: int(lat.free.sum()))
        return SearchResult(best.trimmed(), int(best.free.sum()), "free_wedges_in_windows",
                            len(seen), tuple(yaws), time.perf_counter() - t0,
                            time.process_time() - c0)
    best, how = scored[0][2], "free_wedges"
    value = scored[0][0]
    if rescore > 1 and value <= rescore_max_wedges:
        ranked = [(coverable(lat.trimmed().free, cell_m), -k, lat)
                  for _, k, lat in scored[:rescore]]
        value, _, best = max(ranked, key=lambda t: (t[0], t[1]))
        how = "coverable"
    return SearchResult(best.trimmed(), int(value), how, len(seen), tuple(yaws),
                        time.perf_counter() - t0, time.process_time() - c0)


def _moved(p: Placement, du: float, dv: float, dyaw: float, cell_m: float, size_m
           ) -> Placement:
    """``p`` shifted by (du, dv) cells along its own axes, then turned by ``dyaw`` about the
    image centre (the lattice point under the centre stays under it)."""
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    x, y = p.x + cell_m * (c * du - s * dv), p.y + cell_m * (s * du + c * dv)
    if not dyaw:
        return Placement(x, y, p.yaw)
    cx, cy = size_m[0] / 2, size_m[1] / 2
    cr, sr = math.cos(dyaw), math.sin(dyaw)
    ex, ey = x - cx, y - cy
    return Placement(cx + cr * ex - sr * ey, cy + sr * ex + cr * ey, p.yaw + dyaw)


def _refine(p: Placement, n: int, count, step_cells: float, size_m, cell_m: float,
            yaw_step: float = math.radians(0.1), rounds: int = 3, max_evals: int = 80):
    """Pattern search from ``p`` (``n`` free wedges by ``count``): the six moves of half an
    offset step along a lattice axis or ``yaw_step`` about the image centre, taken while one
    frees more wedges, then the steps halved; ``rounds`` step sizes, ``max_evals`` counts."""
    du, dyaw, evals = step_cells / 2, yaw_step, 0
    for _ in range(rounds):
        improved = True
        while improved and evals < max_evals:
            improved = False
            for move in ((du, 0, 0), (-du, 0, 0), (0, du, 0), (0, -du, 0), (0, 0, dyaw),
                         (0, 0, -dyaw)):
                q = _moved(p, *move, cell_m, size_m)
                m = count(q)
                evals += 1
                if m > n:
                    p, n, improved = q, m, True
                    break
        du, dyaw = du / 2, dyaw / 2
    return p, n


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
                "search_s": found.wall_time_s, "search_cpu_s": found.cpu_time_s}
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
