"""Tilers: every tiling is disjoint, inside free space and made of robot placements."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from htetran_opt.errors import TilingError
from htetran_opt.maps import load_map
from htetran_opt.maps.workspace import TEXT_CELLS, Workspace, from_text
from htetran_opt.model.lattice import MORPHOLOGIES, Placement
from htetran_opt.tiling import (
    candidates,
    check_tiling,
    tile,
    tile_backtrack,
    tile_coverage,
    tile_cpsat,
)

CELL = 0.297


def _independent_check(tiling):
    """Re-derive validity without the package's checker."""
    ws = tiling.workspace
    used = set()
    for i in range(len(tiling)):
        blocks = Placement(MORPHOLOGIES[tiling.morph[i]], int(tiling.rot[i]),
                           tuple(int(v) for v in tiling.offset[i])).blocks
        for cx, cy, d in blocks:
            assert 0 <= cy < ws.shape[0] and 0 <= cx < ws.shape[1]
            assert ws.free[cy, cx, d], "block on an obstacle"
            assert (cx, cy, d) not in used, "tiles overlap"
            used.add((cx, cy, d))
    free = {tuple(int(v) for v in (cx, cy, d)) for cy, cx, d in np.argwhere(ws.free)}
    cx, cy, d = ws.wedge_of(tiling.uncovered)
    assert set(zip(cx.tolist(), cy.tolist(), d.tolist(), strict=True)) == free - used


maps = st.integers(2, 6).flatmap(lambda w: st.lists(
    st.text(alphabet="".join(TEXT_CELLS), min_size=w, max_size=w), min_size=2, max_size=6))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(maps)
def test_coverage_tiling_is_valid_on_random_maps(rows):
    text = "\n".join(rows)
    if not any(c != "#" for c in text):
        return
    ws = from_text(text, CELL)
    t = tile_coverage(ws, window_time_limit=0.2, max_windows=5)
    check_tiling(t)
    _independent_check(t)
    assert t.n_covered + len(t.uncovered) == ws.n_free


def _random_tileable(seed, nx=6, ny=5, tries=60):
    """Free space = the union of randomly dropped non-overlapping placements."""
    rng = np.random.default_rng(seed)
    used = np.zeros((ny, nx, 4), dtype=bool)
    full = Workspace(np.ones((ny, nx, 4), dtype=bool), CELL)
    cand = candidates(full)
    for i in rng.permutation(len(cand))[:tries * 5]:
        cx, cy, d = full.wedge_of(cand.wedges[i])
        if not used[cy, cx, d].any():
            used[cy, cx, d] = True
    return Workspace(used, CELL)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_exact_tilers_cover_tileable_maps_completely(seed):
    ws = _random_tileable(seed)
    for t in (tile_backtrack(ws, max_steps=20_000), tile_cpsat(ws, time_limit=2.0)):
        check_tiling(t)
        _independent_check(t)
        assert t.exact and t.n_covered == ws.n_free


def test_exact_tilers_refuse_untileable_space():
    ws = from_text("L7\n", CELL)  # 4 connected wedges N, E | W, S: no robot shape
    with pytest.raises(TilingError, match="no exact tiling"):
        tile_backtrack(ws)
    with pytest.raises(TilingError, match="no exact tiling"):
        tile_cpsat(ws)
    ws = from_text("..\n.J\n", CELL)  # 14 wedges: not a multiple of 4
    with pytest.raises(TilingError, match="not a multiple of 4"):
        tile_backtrack(ws)
    t = tile(ws, "auto")
    assert len(t.uncovered) == 2 and t.stats["regions"][0]["method"] == "coverage"


def test_checker_catches_corrupt_tilings(robot):
    ws = load_map("scenario2", robot.cell_size_m)
    t = tile(ws, "cpsat", time_limit=2.0)
    overlapping = dataclasses.replace(t, offset=np.vstack([t.offset[:1], t.offset[:1],
                                                           t.offset[2:]]),
                                      morph=np.concatenate([t.morph[:1], t.morph[:1], t.morph[2:]]),
                                      rot=np.concatenate([t.rot[:1], t.rot[:1], t.rot[2:]]),
                                      wedges=np.vstack([t.wedges[:1], t.wedges[:1], t.wedges[2:]]))
    with pytest.raises(TilingError, match="overlaps|not where"):
        check_tiling(overlapping)
    lying = dataclasses.replace(t, uncovered=np.array([0]))
    with pytest.raises(TilingError, match="uncovered"):
        check_tiling(lying)
    shifted = dataclasses.replace(t, offset=t.offset + 100)
    with pytest.raises(TilingError, match="off the map"):
        check_tiling(shifted)


@pytest.mark.parametrize("name, n_tiles", [("scenario1", 56), ("scenario2", 46),
                                           ("testbed", 56)])
def test_default_scenarios_tile_exactly_but_not_with_one_morphology(robot, name, n_tiles):
    ws = load_map(name, robot.cell_size_m)
    t = tile(ws, "auto", time_limit=1.0)
    assert t.exact and len(t) == n_tiles
    # all five shapes in the default tiling (the paper's rooms "exploited" all of them)
    assert sorted(set(t.morph.tolist())) == list(range(len(MORPHOLOGIES)))
    for m in MORPHOLOGIES:
        with pytest.raises(TilingError):
            tile_cpsat(ws, time_limit=1.0, morphologies=(m,), shape_weight=0, heading_weight=0)


@pytest.mark.parametrize("name", ["scenario1", "scenario2"])
def test_every_exact_tiling_of_the_scenarios_needs_every_shape(robot, name):
    ws = load_map(name, robot.cell_size_m)
    tile_cpsat(ws, time_limit=5.0, shape_weight=0, heading_weight=0)  # tileable at all
    for m in MORPHOLOGIES:
        others = tuple(x for x in MORPHOLOGIES if x != m)
        with pytest.raises(TilingError, match="INFEASIBLE|no placement"):
            tile_cpsat(ws, time_limit=5.0, morphologies=others, shape_weight=0,
                       heading_weight=0)


def test_testbed_is_the_scenario1_room(robot):
    a, b = load_map("testbed", robot.cell_size_m), load_map("scenario1", robot.cell_size_m)
    assert np.array_equal(a.free, b.free)


def test_backtracking_shape_order_is_seeded(robot):
    ws = load_map("scenario1", robot.cell_size_m)
    tilings = [tile(ws, "backtrack", seed=s, time_limit=10.0) for s in (0, 1, 2)]
    for t in tilings:
        _independent_check(t)
        assert t.exact and len(t) == 56
    footprints = [{tuple(sorted(w)) for w in t.wedges.tolist()} for t in tilings]
    assert footprints[0] != footprints[1] and footprints[1] != footprints[2]
    again = tile(ws, "backtrack", seed=1, time_limit=10.0)
    assert np.array_equal(again.wedges, tilings[1].wedges)
    assert np.array_equal(again.morph, tilings[1].morph)


def test_single_wedge_map_characters():
    ws = from_text("senw\n", CELL)
    assert ws.free[0].tolist() == [[True, False, False, False], [False, True, False, False],
                                   [False, False, True, False], [False, False, False, True]]


def test_tiling_is_reproducible(robot):
    # a short deterministic-time limit: CP-SAT stops on deterministic time long before its
    # wall-clock cap (3 x limit + 10 s) even on a loaded machine, so the result is reproducible
    ws = load_map("testbed", robot.cell_size_m)
    a, b = tile(ws, "auto", seed=3, time_limit=0.1), tile(ws, "auto", seed=3, time_limit=0.1)
    assert np.array_equal(a.wedges, b.wedges)


def test_cpsat_objective_beats_plain_exact_cover(robot):
    ws = load_map("scenario1", robot.cell_size_m)
    plain = tile_cpsat(ws, time_limit=2.0, shape_weight=0, heading_weight=0)
    smart = tile_cpsat(ws, time_limit=5.0)

    def changes(t):
        # neighbouring tiles of different shape, counted over shared wedge edges
        owner = np.full(ws.free.size, -1)
        for i, w4 in enumerate(t.wedges):
            owner[w4] = i
        from htetran_opt.tiling.cpsat import _neighbour_pairs
        a, b = _neighbour_pairs(ws.free, ws.shape[1])
        ta, tb = owner[a], owner[b]
        return int((t.morph[ta] != t.morph[tb]).sum())

    assert changes(smart) <= changes(plain)


def test_unknown_method():
    with pytest.raises(TilingError, match="unknown tiling method 'magic'"):
        tile(from_text("..\n..\n", CELL), "magic")
