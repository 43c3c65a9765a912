"""MovePricer.plan_searched and plan agree whichever is asked first: a pair that a direct
move joins keeps that move, the others are searched (review: call-order dependence)."""

import numpy as np
import pytest

from htetran_opt import instances
from htetran_opt.model.energy import EnergyModel
from htetran_opt.motion.moves import MoveGraph
from htetran_opt.planning.move_costs import MovePricer, TileNodes
from htetran_opt.planning.objective_poses import SharedPricer
from htetran_opt.tiling import tile
from htetran_opt.tiling.waypoints import tiles_from_tiling


@pytest.fixture(scope="module")
def room(robot):
    ws = instances.random_room(4, 22, robot.cell_size_m)
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    tiles = tiles_from_tiling(tile(ws, "coverage"))
    nodes = TileNodes.of(g, tiles)
    tiles = tiles.take(np.flatnonzero(nodes.node >= 0))
    return g, tiles, TileNodes.of(g, tiles)


def _pairs(g, tiles, nodes):
    """Pairs from tile 0 and back, as a fresh pricer plans them: (direct ones, searched ones)."""
    ref = MovePricer(g, tiles, nodes)
    pairs = [(0, j) for j in range(1, len(tiles))] + [(j, 0) for j in range(1, len(tiles))]
    got = {p: ref.plan(*p) for p in pairs}
    direct = [p for p in pairs if got[p].method.startswith("direct")]
    searched = [p for p in pairs if got[p].method == "search"]
    return got, direct, searched


@pytest.mark.parametrize("shared", [False, True])
def test_plan_searched_first_keeps_direct_moves_direct(room, shared):
    g, tiles, nodes = room
    want, direct, searched = _pairs(g, tiles, nodes)
    assert direct and searched  # both kinds are asked
    pricer = SharedPricer(g, tiles, nodes, {}) if shared else MovePricer(g, tiles, nodes)
    asked = direct + searched + direct[:2]  # a pair twice
    got = pricer.plan_searched(asked)
    for p, mv in zip(asked, got, strict=True):
        assert mv is not None and mv.method == want[p].method
        assert mv.cost == pytest.approx(want[p].cost, rel=1e-12)
    for p in direct:  # plan answers as it would have, not with a searched move
        mv = pricer.plan(*p)
        assert mv.method == want[p].method and mv.method.startswith("direct")
        assert mv.cost == pytest.approx(want[p].cost, rel=1e-12)
    for p in searched:
        assert pricer.plan(*p).method == "search"
