"""The coverage upper bound (tiling/bound.py): never below what a tiling covers, tight where
the answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from htetran_opt.maps.workspace import Workspace, from_text
from htetran_opt.tiling import tile
from htetran_opt.tiling.bound import coverage_bound
from htetran_opt.tiling.cpsat import cover_max_cpsat


@pytest.mark.parametrize("seed", range(6))
def test_bound_is_above_the_optimum_and_the_tiler(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((5, 6, 4)) < 0.85
    ws = Workspace(free, 1.0)
    bound = coverage_bound(ws)
    chosen, info, _ = cover_max_cpsat(ws, time_limit=20.0)
    assert info["status"] == "OPTIMAL"
    best = 4 * len(chosen)
    assert best <= bound.bound_wedges <= ws.n_free
    assert tile(ws, "coverage").n_covered <= best
    assert bound.gap(best) >= 0


def test_bound_is_exact_on_a_tileable_room_and_counts_whole_tiles():
    room = from_text("....\n....\n....\n", 0.3)
    b = coverage_bound(room)
    assert b.bound_wedges == room.n_free == 48
    assert tile(room).n_covered == b.bound_wedges
    # one cell plus one lone wedge of another region: the lone wedge can never be covered,
    # and the LP alone would not see that a region covers whole tiles only
    free = np.zeros((1, 3, 4), dtype=bool)
    free[0, 0] = True
    free[0, 2, 0] = True
    b = coverage_bound(Workspace(free, 0.3))
    assert b.bound_wedges == 4 and [r["bound_wedges"] for r in b.regions] == [4, 0]


def test_bound_on_a_room_with_a_dead_wedge():
    # a 2 x 2 room with a 3-wedge notch: 13 free wedges, so at most 3 tiles
    free = np.ones((2, 2, 4), dtype=bool)
    free[1, 1, 1:] = False
    ws = Workspace(free, 0.3)
    b = coverage_bound(ws)
    assert b.bound_wedges <= 12
    assert tile(ws, "coverage").n_covered <= b.bound_wedges
