"""Direct moves (motion/direct): the vectorised prices, the one-at-a-time builds and the
known-clear builds agree pair by pair; a known-clear build never yields None."""

import numpy as np
import pytest

from htetran_opt.maps.workspace import from_text
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.lattice import MORPHOLOGIES, placement_table
from htetran_opt.motion import direct
from htetran_opt.motion.moves import MoveGraph

ROOM = """\
............
............
....##......
............
.......#....
............
"""


@pytest.fixture(scope="module")
def graph(robot):
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    return MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))


def _pairs(g, count=300, seed=0):
    rng = np.random.default_rng(seed)
    a, b = rng.integers(0, len(g.node_cfg), (2, count))
    return g.node_cfg[a], g.node_off[a], g.node_cfg[b], g.node_off[b]


def test_same_b2_puts_b2_on_the_same_wedge():
    table = placement_table()
    for c in range(len(table)):
        for m in range(len(MORPHOLOGIES)):
            got, off = direct.same_b2(c, m)
            assert got // 4 == m
            assert np.array_equal(table[got][1][:2] + off, table[c][1][:2])
            assert table[got][1][2] == table[c][1][2]


def test_direct_costs_direct_and_direct_known_agree(graph):
    cs, os_, cg, og = _pairs(graph)
    cost, var, quarters = graph.direct_costs(cs, os_, cg, og, choice=True)
    assert 0 < np.isfinite(cost).sum() < len(cost)  # both kinds of pair are tried
    for i in range(len(cs)):
        one = graph.direct(int(cs[i]), os_[i], int(cg[i]), og[i])
        if var[i] < 0:
            assert one is None and not np.isfinite(cost[i])
            continue
        known = graph.direct_known(int(var[i]), int(quarters[i]), int(cs[i]), os_[i],
                                   int(cg[i]), og[i])
        assert known.cost == pytest.approx(cost[i], rel=1e-12)  # it raises rather than None
        assert one is not None and one.cost == pytest.approx(cost[i], rel=1e-12)


class _NoSpins(MoveGraph):
    """A graph in which no spin is clear, so built (a graph is not changed once built: its
    direct costs and drive checks are memoised)."""

    def __init__(self, ws, robot, model):
        super().__init__(ws, robot, model)
        self.spin_ok = {k: np.zeros_like(m) for k, m in self.spin_ok.items()}


def test_direct_known_that_cannot_be_built_raises(robot):
    # a direct move with quarter turns that one graph found clear is asked of a graph of the
    # same room in which no spin is clear: an error, not None
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    model = EnergyModel.build(robot, "paper")
    g = MoveGraph(ws, robot, model)
    cs, os_, cg, og = _pairs(g)
    cost, var, quarters = g.direct_costs(cs, os_, cg, og, choice=True)
    i = int(np.flatnonzero((var >= 0) & (quarters != 0))[0])
    known = g.direct_known(int(var[i]), int(quarters[i]), int(cs[i]), os_[i], int(cg[i]), og[i])
    assert known.cost == pytest.approx(cost[i], rel=1e-12)  # built where its spin is clear
    blocked = _NoSpins(ws, robot, model)
    with pytest.raises(RuntimeError, match="direct_known: direct-"):
        blocked.direct_known(int(var[i]), int(quarters[i]), int(cs[i]), os_[i], int(cg[i]),
                             og[i])


def test_memoised_direct_costs_equal_the_computed_ones(robot, monkeypatch):
    # the graph memoises direct costs by node pair: a batch with repeats, placements off the
    # lattice and pairs met before gives what the plain vectorised pricing gives
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    cs, os_, cg, og = _pairs(g, count=400, seed=3)
    os_ = os_.copy()
    os_[:5] = (-7, -7)  # no node there: priced each time
    want = direct.DirectMoves.direct_costs(g, cs, os_, cg, og, choice=True)
    half = slice(0, 200)
    g.direct_costs(cs[half], os_[half], cg[half], og[half])  # the first half is met before
    order = np.r_[np.arange(400), np.arange(0, 400, 7)]  # and some pairs twice in one batch
    got = g.direct_costs(cs[order], os_[order], cg[order], og[order], choice=True)
    for w, x in zip(want, got, strict=True):
        assert np.array_equal(w[order], x)
    assert np.isinf(got[0][:5]).all() and (got[1][:5] == -1).all()
    # every pair with a node is answered from the memo now, without pricing again
    calls = []
    real = direct.DirectMoves.direct_costs
    monkeypatch.setattr(direct.DirectMoves, "direct_costs",
                        lambda self, *a, **k: calls.append(len(a[0])) or real(self, *a, **k))
    again = g.direct_costs(cs[5:], os_[5:], cg[5:], og[5:])
    assert np.array_equal(again, want[0][5:]) and calls == []
