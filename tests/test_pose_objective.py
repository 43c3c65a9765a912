"""Pose choice under the time, energy and weighted objectives (planning/objective_poses): the
configurations are chosen by the objective's prices, a plan is never worse as driven than the
tiler's configurations, footprints are kept, and pose choice is on by default for those
objectives only."""

import itertools

import numpy as np
import pytest

import solvers
from htetran_opt.maps.workspace import from_text
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.objective_poses import min_config_problem
from htetran_opt.planning.objectives import move_values, objective_problem
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.pipeline import plan
from htetran_opt.planning.poses import alternatives, best_configs
from htetran_opt.tiling import tile
from htetran_opt.tiling.waypoints import tiles_from_tiling

ROOM = """\
..........
..........
....##....
..........
"""


@pytest.fixture(scope="module")
def room(robot):
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    return ws, tile(ws, "coverage", seed=0)


def _footprints(tiles):
    return sorted(tuple(sorted(map(tuple, b))) for b in tiles.blocks.tolist())


def _driven_time(p):
    return plan_motion(p, mode="sequential").totals().report.time_s


def test_best_configs_with_objective_prices_matches_brute_force(robot, room):
    _, tiling = room
    alt, owner, _ = alternatives(tiling)
    price = move_values("time", MovePricing.of(robot))
    multi = [i for i in range(len(tiling)) if (owner == i).sum() > 1][:5]
    assert len(multi) == 5
    options = [np.flatnonzero(owner == i) for i in range(len(tiling))]
    order = list(np.random.default_rng(1).permutation(multi))
    for closed in (True, False):
        chosen, total = best_configs(None, alt, options, order, closed, price=price)

        def value(seq, closed=closed):
            seq = np.asarray(seq)
            nxt = np.roll(seq, -1) if closed else seq[1:]
            return float(price(alt, seq if closed else seq[:-1], nxt).sum())

        best = min(value(pick) for pick in itertools.product(*(options[i] for i in order)))
        assert total == pytest.approx(best)
        assert value(chosen) == pytest.approx(best)
        assert all(owner[c] == i for c, i in zip(chosen, order, strict=True))


@pytest.mark.parametrize("objective", ["time", "energy"])
def test_objective_pose_choice_never_drives_worse_and_keeps_footprints(robot, room, objective):
    ws, tiling = room
    # a solver whose tour does not depend on the machine's load (same seed, same tour)
    params = dict(objective=objective, solver="nearest+oropt", seed=0)
    fixed = plan(ws, robot, PlanParams(pose_choice=False, **params), tiling=tiling)
    posed = plan(ws, robot, PlanParams(pose_choice=True, **params), tiling=tiling)
    if objective == "time":
        assert _driven_time(posed) <= _driven_time(fixed) + 1e-6
    else:
        e_posed = plan_motion(posed).totals().motion_energy_J
        e_fixed = plan_motion(fixed).totals().motion_energy_J
        assert e_posed <= e_fixed + 1e-6
    assert _footprints(posed.tiles) == _footprints(fixed.tiles)
    assert sorted(posed.order) == list(range(len(posed.tiles)))
    assert "poses" in posed.timings_s and "poses" not in fixed.timings_s
    # only configurations of the same footprints: the shapes stay the tiler's
    base = tiles_from_tiling(posed.tiling)
    assert np.array_equal(base.morph, posed.tiles.morph)


def test_pose_choice_default_follows_the_objective(robot, room):
    ws, tiling = room
    assert PlanParams().pose_choice is None
    timed = plan(ws, robot, PlanParams(objective="time", solver="nearest+oropt"), tiling=tiling)
    weight = plan(ws, robot, PlanParams(solver="nearest+oropt"), tiling=tiling)
    assert timed.params.pose_choice is True and "poses" in timed.timings_s
    assert weight.params.pose_choice is False and "poses" not in weight.timings_s
    straight = plan(ws, robot, PlanParams(objective="time", solver="nearest+oropt",
                                          travel="straight"), tiling=tiling)
    assert straight.params.pose_choice is False


def test_known_prices_are_kept_and_min_config_matrix_is_optimistic(robot, room):
    from htetran_opt.model.energy import EnergyModel
    from htetran_opt.motion.moves import MoveGraph
    from htetran_opt.planning.move_costs import MovePricer, TileNodes

    ws, tiling = room
    model = EnergyModel.build(robot, "paper")
    graph = MoveGraph(ws, robot, model)
    tiles = tiles_from_tiling(tiling)
    pricer = MovePricer(graph, tiles, TileNodes.of(graph, tiles))
    cw = solvers.Problem(pricer.dense())
    full = objective_problem(cw, "time", robot, model, tiles, pricer)
    fake = np.full(full.cost.shape, 7.0)
    same = np.zeros(len(tiles), dtype=bool)
    same[:3] = True
    got = objective_problem(cw, "time", robot, model, tiles, pricer, known=(fake, same))
    both = same[:, None] & same[None, :]
    np.fill_diagonal(both, False)
    assert np.all(got.cost[both] == 7.0)
    # every other entry is priced as before, except far searched moves (the near ones of a
    # changed tile are planned again; the far ones are left to the scaled estimate)
    from scipy.spatial import cKDTree

    from htetran_opt.planning.objectives import NEAR

    _, near = cKDTree(tiles.xy).query(tiles.xy, k=min(NEAR, len(tiles) - 1) + 1)
    is_near = np.zeros(both.shape, dtype=bool)
    is_near[np.repeat(np.arange(len(tiles)), near.shape[1]), near.ravel()] = True
    differ = ~np.isclose(got.cost, full.cost) & ~both
    assert not (differ & is_near).any()
    alt, owner, base = alternatives(tiling)
    opts = [np.flatnonzero(owner == t) for t in range(len(tiles))]
    price = move_values("time", MovePricing.of(robot))
    low = min_config_problem(full, alt, opts, base, price)
    _check_against_brute_force(low.cost, full.cost, alt, opts, base, price, pairs=range(10))


def _brute_min_config(cost, alt, opts, base, price, i, j) -> float:
    """Entry (i, j) of :func:`min_config_problem` by enumeration: the cheapest configuration
    pair's value, scaled up as the own pair's planned cost exceeds its value, capped by the
    planned cost."""
    def one(a, b):
        return float(np.asarray(price(alt, np.array([a]), np.array([b])), dtype=float)[0])

    pair = min(one(a, b) for a, b in itertools.product(opts[i], opts[j]))
    own = one(base[i], base[j])
    scale = cost[i, j] / own if own > 1e-12 else 1.0
    return min(float(cost[i, j]), pair * max(scale, 1.0))


def _check_against_brute_force(got, cost, alt, opts, base, price, pairs) -> None:
    for i, j in itertools.product(pairs, pairs):
        want = 0.0 if i == j else _brute_min_config(cost, alt, opts, base, price, i, j)
        assert got[i, j] == pytest.approx(want, rel=1e-12, abs=1e-12), (i, j)


def test_min_config_matrix_is_the_best_configuration_pair():
    # a synthetic case where the configurations differ: random values per configuration
    # pair, a planned matrix below, at and above the own pairs' values (detours scale)
    rng = np.random.default_rng(3)
    sizes = [1, 3, 2, 4, 2, 3]
    opts = np.split(np.arange(sum(sizes)), np.cumsum(sizes)[:-1])
    base = np.array([rng.choice(o) for o in opts])
    values = rng.uniform(1.0, 5.0, size=(sum(sizes), sum(sizes)))

    def price(alt, src, dst):
        return values[src, dst]

    own = values[np.ix_(base, base)]
    cost = own * rng.choice([0.8, 1.0, 1.7], size=own.shape)
    np.fill_diagonal(cost, 0.0)
    problem = solvers.Problem(cost, closed=False, start=2, name="synthetic")
    low = min_config_problem(problem, None, opts, base, price)
    _check_against_brute_force(low.cost, problem.cost, None, opts, base, price,
                               pairs=range(len(opts)))
    off = ~np.eye(len(opts), dtype=bool)
    assert (low.cost[off] < problem.cost[off] - 1e-9).sum() > len(opts)  # it does choose
    assert (low.closed, low.start, low.name) == (False, 2, "synthetic")
