"""Windowed CP-SAT re-tiling: coverage never drops, the objective never rises, deterministic."""

import dataclasses

import numpy as np
import pytest

from htetran_opt.errors import TilingError
from htetran_opt.instances import random_room
from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling import check_tiling, tile, tile_backtrack, tile_coverage, tile_cpsat
from htetran_opt.tiling.windows import improve_windows, tiling_changes, window_boxes

CELL = 0.297


@pytest.fixture(scope="module")
def room():
    ws = random_room(1, 120, CELL)  # ~130 tiles, boxes and cut corners everywhere
    return ws, tile_coverage(ws, seed=0)


def _covered(t):
    return np.sort(np.asarray(t.wedges).ravel())


def test_windows_keep_coverage_and_lower_the_objective(room):
    ws, base = room
    out = improve_windows(base, seed=0)
    check_tiling(out)
    assert np.array_equal(_covered(out), _covered(base))
    assert np.array_equal(out.uncovered, base.uncovered)
    before, after = tiling_changes(base), tiling_changes(out)
    st = out.stats["windows"]
    assert st["objective_before"] == before["objective"]
    assert st["objective_after"] == after["objective"]
    assert after["objective"] < before["objective"]  # this room has much to gain
    assert st["improved"] > 0 and st["windows"] >= st["improved"] and not st["capped"]


def test_windows_are_deterministic(room):
    _, base = room
    a = improve_windows(base, span=5, stride=3, window_time_limit=0.02, seed=3)
    b = improve_windows(base, span=5, stride=3, window_time_limit=0.02, seed=3)
    for name in ("morph", "rot", "offset", "wedges"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_objective_never_rises_per_window(room):
    """Every accepted window lowers the count: re-running on the result never raises it, and
    a second pass is never worse than one."""
    _, base = room
    one = improve_windows(base, seed=0)
    two = improve_windows(base, seed=0, passes=2)
    again = improve_windows(one, seed=0)
    assert tiling_changes(two)["objective"] <= tiling_changes(one)["objective"]
    assert tiling_changes(again)["objective"] <= tiling_changes(one)["objective"]


def test_one_window_over_an_exact_tiling_reaches_the_cpsat_optimum():
    """A window holding the whole map releases every tile: the window model is then the exact
    CP-SAT model, so both prove the same optimum (and count it the same way)."""
    free = np.ones((4, 5, 4), dtype=bool)
    free[0, 0, :2] = False
    free[3, 4, 2:] = False
    ws = Workspace(free, CELL)
    exact = tile_cpsat(ws, time_limit=5.0)
    assert exact.stats["status"] == "OPTIMAL"
    assert tiling_changes(exact)["objective"] == round(exact.stats["objective"])
    start = tile_backtrack(ws, seed=1)
    out = improve_windows(start, span=5, stride=5, window_time_limit=5.0)
    assert out.stats["windows"]["optimal"] == 1
    assert tiling_changes(out)["objective"] == tiling_changes(exact)["objective"]


def test_auto_runs_windows_on_large_regions_only_and_can_be_switched_off(room):
    ws, _ = room
    on = tile(ws, "windows", exact_max_tiles=60, seed=0)
    off = tile(ws, exact_max_tiles=60, seed=0)
    assert on.method == "windows" and off.method == "auto"
    forced = tile(ws, exact_max_tiles=60, seed=0, windows=True)
    assert np.array_equal(forced.wedges, on.wedges)
    assert tile(ws, "windows", exact_max_tiles=60, seed=0, windows=False).stats["regions"] \
        == off.stats["regions"]
    big = [r for r in on.stats["regions"] if r["free_wedges"] // 4 > 60]
    assert big and all("windows" in r and r["method"] == "coverage" for r in big)
    assert all("windows" not in r for r in on.stats["regions"] if r not in big)
    assert all("windows" not in r for r in off.stats["regions"])
    assert len(on.uncovered) == len(off.uncovered)
    assert tiling_changes(on)["objective"] < tiling_changes(off)["objective"]


def test_window_boxes_reach_every_free_cell_and_bad_windows_are_refused():
    free = np.zeros((9, 13, 4), dtype=bool)
    free[1:8, 2:12] = True
    boxes = window_boxes(free, 5, 3)
    seen = np.zeros(free.shape[:2], dtype=bool)
    for x0, y0, x1, y1 in boxes:
        seen[y0:y1 + 1, x0:x1 + 1] = True
    assert seen[free.any(axis=2)].all()
    with pytest.raises(TilingError, match="span"):
        window_boxes(free, 1, 3)


def test_a_tile_off_the_candidates_is_refused(room):
    ws, base = room
    free = ws.free.copy()
    cx, cy, d = ws.wedge_of(int(base.wedges[7, 2]))
    free[cy, cx, d] = False  # the map changed under tile 7
    with pytest.raises(TilingError, match="tile 7 is not a placement"):
        improve_windows(dataclasses.replace(base, workspace=Workspace(free, CELL)))
