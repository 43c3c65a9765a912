"""The coverage tiler's greedy pass and hole-focused window repair (tiling/coverage.py):
valid tilings, windows that can gain only, and results near the upper bound."""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.maps.floorplans import office_image
from htetran_opt.maps.pixel_wedges import FloorImage
from htetran_opt.maps.placement import search
from htetran_opt.maps.ros import free_pixels
from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.bound import coverage_bound, packing_lp
from htetran_opt.tiling.check import check_tiling
from htetran_opt.tiling.cover import wedge_neighbours
from htetran_opt.tiling.coverage import _hole_windows, greedy_cover, tile_coverage
from htetran_opt.tiling.model import candidates

CELL = 0.21 * math.sqrt(2)


def _office_ws(seed, rotate):
    ok = free_pixels(office_image(seed, size_m=(5.0, 4.0), rotate_deg=rotate).astype(float),
                     negate=False, free_thresh=0.196, mode="trinary")
    found = search(FloorImage(ok, 0.05), CELL)
    return Workspace(found.lattice.free, CELL)


def test_repair_gains_and_ends_near_the_bound_on_turned_offices():
    for seed in (1, 3):
        ws = _office_ws(seed, 17.0)
        t = tile_coverage(ws)
        check_tiling(t)
        bound = coverage_bound(ws).bound_wedges
        assert t.stats["greedy_covered_wedges"] <= t.n_covered <= bound
        assert not t.stats["wall_capped"]
        assert bound - t.n_covered <= max(4, 0.01 * bound), (seed, t.n_covered, bound)


def test_repair_is_deterministic():
    ws = _office_ws(2, 17.0)
    a, b = tile_coverage(ws, seed=3), tile_coverage(ws, seed=3)
    assert np.array_equal(a.wedges, b.wedges)


def test_hole_windows_hold_enough_holes_of_one_region():
    ws = _office_ws(3, 17.0)
    cand = candidates(ws)
    chosen = greedy_cover(cand.wedges, ws.free.size, ws.free.ravel())
    covered = np.zeros(ws.free.size, dtype=bool)
    covered[cand.wedges[chosen].ravel()] = True
    coverable = np.zeros(ws.free.size, dtype=bool)
    coverable[cand.wedges.ravel()] = True
    holes = np.flatnonzero(ws.free.ravel() & ~covered & coverable)
    labels = ws.regions()[0].ravel()
    hx, hy, _ = ws.wedge_of(holes)
    rects = list(_hole_windows(ws, holes, labels, 4, 1, 10))
    assert rects
    for x0, y0, x1, y1 in rects:
        assert max(x1 - x0, y1 - y0) < 10
        inside = (hx >= x0) & (hx <= x1) & (hy >= y0) & (hy <= y1)
        per_region = np.bincount(labels[holes[inside]])
        assert per_region.max() >= 4  # some region's holes in the box add up to a tile


def test_contact_tie_break_leaves_fewer_holes():
    # the tie-break is what keeps holes from scattering; on a turned office it must not lose
    ws = _office_ws(1, 17.0)
    cand = candidates(ws)
    plain = greedy_cover(cand.wedges, ws.free.size, ws.free.ravel())
    hug = greedy_cover(cand.wedges, ws.free.size, ws.free.ravel(), wedge_neighbours(ws.free.shape))
    assert len(hug) >= len(plain)
    assert 4 * len(hug) <= 4 * math.floor(packing_lp(cand.wedges) + 1e-6)


def test_the_cap_stops_the_repair_and_says_so():
    ws = _office_ws(1, 17.0)
    t = tile_coverage(ws, time_limit=0.0)
    check_tiling(t)
    assert t.stats["wall_capped"] and t.stats["repair_windows"] == 0
    assert t.n_covered == t.stats["greedy_covered_wedges"]
