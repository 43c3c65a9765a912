"""Obstacle-aware moves: no move of a plan crosses an obstacle, moves are priced as driven."""

import numpy as np
import pytest

from htetran_opt import PlanParams, load_robot, plan
from htetran_opt.maps.workspace import from_text
from htetran_opt.planning.travel import points_clear, polyline_length, segments_clear, string_pull

TWO_ROOMS = """\
....#.....
....#.....
....#.....
....#.....
....#.....
..........
"""


def _brute_segment_clear(ws, a, b, k=4000):
    t = np.linspace(0, 1, k)[:, None]
    return bool(points_clear(ws, a + (b - a) * t).all())


def test_points_on_wedge_boundaries_need_every_touching_wedge_free():
    ws = from_text("J.\n", 1.0)  # cell 0 keeps N and W only
    assert points_clear(ws, np.array([[0.2, 0.5]]))[0]  # inside W
    assert not points_clear(ws, np.array([[0.8, 0.5]]))[0]  # inside E (blocked)
    assert not points_clear(ws, np.array([[0.5, 0.5]]))[0]  # the centre touches all four
    assert not points_clear(ws, np.array([[1.0, 0.5]]))[0]  # cell edge next to blocked E
    assert not points_clear(ws, np.array([[-0.01, 0.5]]))[0]  # off the map


def test_segments_clear_matches_dense_sampling():
    ws = from_text(TWO_ROOMS, 1.0)
    rng = np.random.default_rng(0)
    a = rng.uniform([0, 0], [10, 6], size=(60, 2))
    b = rng.uniform([0, 0], [10, 6], size=(60, 2))
    fast = segments_clear(ws, a, b)
    slow = [_brute_segment_clear(ws, p, q) for p, q in zip(a, b, strict=True)]
    assert fast.tolist() == slow
    assert 0 < fast.sum() < len(fast)


def test_string_pulled_path_is_clear_and_no_longer():
    ws = from_text(TWO_ROOMS, 1.0)
    poly = np.array([[1.5, 3.0], [2.5, 0.5], [4.5, 0.5], [6.5, 0.5], [8.5, 3.0]])
    assert all(segments_clear(ws, poly[:-1], poly[1:]))
    pulled = string_pull(ws, poly)
    assert all(segments_clear(ws, pulled[:-1], pulled[1:]))
    assert polyline_length(pulled) <= polyline_length(poly) + 1e-12
    assert (pulled[0] == poly[0]).all() and (pulled[-1] == poly[-1]).all()


@pytest.mark.parametrize("solver", ["nearest", "nearest+oropt"])
def test_no_move_of_a_plan_crosses_an_obstacle(tmp_path, solver):
    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    p = plan(ws, robot, PlanParams(solver=solver, tiling="cpsat", travel="geodesic"))
    for m in p.moves:
        pts = (np.array([p.tiles.xy[m.src], p.tiles.xy[m.dst]]) if m.path is None
               else m.path)
        assert np.allclose(pts[0], p.tiles.xy[m.src]) and np.allclose(pts[-1], p.tiles.xy[m.dst])
        assert all(_brute_segment_clear(ws, a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
        assert m.length_m >= m.straight_m - 1e-9
    # straight travel prices moves as straight lines (the paper), but the tour's moves are
    # still planned: the straight line of some of them crosses the wall, their path does not
    s = plan(ws, robot, PlanParams(solver=solver, tiling="cpsat", travel="straight"))
    crossing = [m for m in s.moves if not _brute_segment_clear(
        ws, s.tiles.xy[m.src], s.tiles.xy[m.dst])]
    assert crossing and all(m.path is not None and m.terms is not None for m in crossing)
    for m in crossing:
        assert all(_brute_segment_clear(ws, a, b) for a, b in zip(m.path[:-1], m.path[1:],
                                                                   strict=True))


def test_reported_cost_uses_driven_lengths():
    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="cpsat"))
    from htetran_opt.model.energy import EnergyModel

    model = EnergyModel.build(robot, "paper")
    order = list(p.order)
    straight = model.breakdown(p.tiles, order, True).translation
    # the body translates rigidly: translation = total mass x distance driven
    driven = float(np.sum(robot.blocks_kg)) * sum(m.length_m for m in p.moves)
    assert p.cost.translation == pytest.approx(driven)
    assert driven > straight
    assert p.cost.total == pytest.approx(sum(sum(m.terms) for m in p.moves))
    # each driven length is at least the distance between the waypoints
    assert all(m.length_m >= m.straight_m - 1e-9 for m in p.moves)


def test_pose_choice_never_costs_more_and_keeps_footprints():
    robot = load_robot()
    for name in ("scenario2",):
        from htetran_opt import load_map

        ws = load_map(name, robot.cell_size_m)
        # one deterministic tiling for both (a time-limited CP-SAT tiling varies with load)
        fixed = plan(ws, robot, PlanParams(tiling="coverage"))
        posed = plan(ws, robot, PlanParams(pose_choice=True, tiling="coverage"))
        assert posed.cost.total <= fixed.cost.total + 1e-9
        # same footprints, possibly other configurations
        assert sorted(map(tuple, np.sort(fixed.tiling.wedges, axis=1))) == sorted(
            map(tuple, np.sort(posed.tiling.wedges, axis=1)))
        fb = {tuple(sorted(map(tuple, b))) for b in fixed.tiles.blocks.tolist()}
        pb = {tuple(sorted(map(tuple, b))) for b in posed.tiles.blocks.tolist()}
        assert fb == pb


def test_multi_region_plan(tmp_path):
    robot = load_robot()
    ws = from_text("..#..\n..#..\n", robot.cell_size_m)
    p = plan(ws, robot)
    assert len(p.tours) == 2 and sorted(p.order) == list(range(len(p.tiles)))
    assert p.cost.total == pytest.approx(sum(
        plan(from_text(t, robot.cell_size_m), robot).cost.total for t in ("..\n..\n",) * 2))


def test_best_configs_matches_brute_force():
    import itertools

    from htetran_opt import load_map, tile
    from htetran_opt.model.energy import EnergyModel
    from htetran_opt.planning.poses import alternatives, best_configs

    robot = load_robot()
    t = tile(load_map("scenario2", robot.cell_size_m), time_limit=1.0)
    alt, owner, base = alternatives(t)
    model = EnergyModel.build(robot, "kinematic")
    rng = np.random.default_rng(0)
    # six tiles with several configurations each, in a random order
    multi = [i for i in range(len(t)) if (owner == i).sum() > 1][:6]
    options = {i: np.flatnonzero(owner == i) for i in multi}
    order = list(rng.permutation(multi))
    opts = [options[i] if i in options else None for i in range(len(t))]
    for closed in (True, False):
        chosen, total = best_configs(model, alt, opts, order, closed)
        best = np.inf
        for pick in itertools.product(*(options[i] for i in order)):
            seq = list(pick)
            best = min(best, model.breakdown(alt, seq, closed).total)
        assert total == pytest.approx(best)
        assert model.breakdown(alt, list(chosen), closed).total == pytest.approx(best)
        assert all(owner[c] == i for c, i in zip(chosen, order, strict=True))
    assert all(owner[base[i]] == i for i in range(len(t)))


def test_sparse_regions_plan_valid_tours(monkeypatch):
    import htetran_opt.planning.pipeline as pipeline

    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    dense = plan(ws, robot, PlanParams(tiling="cpsat"))
    monkeypatch.setattr(pipeline, "DENSE_MAX_TILES", 10)
    sparse = plan(ws, robot, PlanParams(tiling="cpsat"))
    assert sparse.tours[0].result.solver == PlanParams().solver
    assert sorted(sparse.order) == list(range(len(sparse.tiles)))
    for m in sparse.moves:
        pts = (np.array([sparse.tiles.xy[m.src], sparse.tiles.xy[m.dst]]) if m.path is None
               else m.path)
        assert all(_brute_segment_clear(ws, a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
    # candidate lists make a weaker but comparable neighbourhood
    assert sparse.cost.total <= 1.25 * dense.cost.total
    with pytest.raises(Exception, match="pose choice needs a dense cost matrix"):
        plan(ws, robot, PlanParams(tiling="cpsat", pose_choice=True))


@pytest.mark.parametrize("objective", ["time", "weighted:0.5"])
def test_sparse_regions_plan_under_time_and_weighted_objectives(monkeypatch, objective):
    # the objective's sparse problem prices its listed arcs as planned (scaled by detours,
    # searched moves part by part) and must answer pair_cost with the same listed prices
    import htetran_opt.planning.pipeline as pipeline

    seen = []
    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    monkeypatch.setattr(pipeline, "DENSE_MAX_TILES", 10)
    p = pipeline.plan(ws, robot, PlanParams(tiling="cpsat", objective=objective),
                      problem_hook=seen.append)
    assert p.params.pose_choice is False  # resolved off: no dense matrix
    assert sorted(p.order) == list(range(len(p.tiles)))
    (problem,) = seen
    nb, cost = problem.neighbours, problem.neighbour_cost
    rows, cols = np.nonzero(nb >= 0)
    assert np.allclose(problem.arc_costs(rows, nb[rows, cols]), cost[rows, cols])
    assert np.isfinite(cost[rows, cols]).all()
