"""Tours re-ordered for straight runs: the driven value is the trajectory's own time, the
re-ordering never raises it, and the neighbourhood is every 2-opt and or-opt move."""

import numpy as np
import pytest

import htetran_opt.planning.pipeline as pipeline
import htetran_opt.planning.run_tours as run_tours
from htetran_opt.maps.workspace import from_text
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.run_tours import RunValue, _candidates, refine, refine_result
from solvers import Result, Status

ROOM = """\
............
............
............
....##......
............
"""


@pytest.fixture(scope="module")
def runs_plan(robot):
    """A time plan, the problem its solver saw, and the same plan without the re-ordering."""
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    seen = []
    # pose choice off: its own re-ordering is not the pipeline's refine_result patched below
    params = PlanParams(objective="time", solver="nearest+oropt", seed=0, pose_choice=False)
    p = pipeline.plan(ws, robot, params, problem_hook=seen.append)
    keep = pipeline.refine_result
    try:
        pipeline.refine_result = lambda result, *a, **k: result
        plain = pipeline.plan(ws, robot, params)
    finally:
        pipeline.refine_result = keep
    return p, seen[0], plain


def _value(p, problem, robot, order):
    tour = p.tours[0]
    local = {g: i for i, g in enumerate(np.flatnonzero(p.tiling.region == tour.region))}
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == tour.region))
    value = RunValue(problem.cost, sub, MovePricing.of(robot), "time", True)
    return float(value(np.array([local[g] for g in order]))[0])


def test_driven_value_is_the_trajectory_time(runs_plan, robot):
    p, problem, plain = runs_plan
    assert len(p.tours) == 1
    for plan_ in (p, plain):
        driven = plan_motion(plan_).tours[0].trajectory.duration
        assert _value(plan_, problem, robot, plan_.tours[0].order) == pytest.approx(driven,
                                                                                   rel=1e-6)


def test_reordering_never_costs_time(runs_plan):
    p, _, plain = runs_plan
    t_new = plan_motion(p).tours[0].trajectory.duration
    t_old = plan_motion(plain).tours[0].trajectory.duration
    assert t_new <= t_old * (1 + 1e-9)
    steps = [s for s in p.tours[0].result.steps if s["solver"] == "runs"]
    if t_new < t_old - 1e-6:
        assert steps and "driven value" in steps[0]["message"]


def test_refine_is_a_local_optimum_and_keeps_the_start(runs_plan, robot):
    p, problem, _ = runs_plan
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == p.tours[0].region))
    pricing = MovePricing.of(robot)
    rng = np.random.default_rng(1)
    start = [0, *rng.permutation(np.arange(1, len(sub))).tolist()]
    order, before, after = refine(start, problem.cost, sub, pricing, "time", True)
    value = RunValue(problem.cost, sub, pricing, "time", True)
    assert order[0] == 0 and sorted(order) == list(range(len(sub)))
    assert after <= before and after == pytest.approx(float(value(np.array(order))[0]))
    assert value(_candidates(np.array(order))).min() >= after - 1e-9 * after


def test_candidates_are_every_two_opt_and_or_opt_move():
    n = 8
    order = np.arange(n) * 10
    got = {tuple(r) for r in _candidates(order).tolist()}
    want = set()
    seq = order.tolist()
    for i in range(1, n):
        for j in range(i + 1, n):
            want.add(tuple(seq[:i] + seq[i:j + 1][::-1] + seq[j + 1:]))
    for s in (1, 2, 3):
        for i in range(1, n - s + 1):
            seg, rest = seq[i:i + s], seq[:i] + seq[i + s:]
            for k in range(1, len(rest) + 1):
                for piece in ((seg, seg[::-1]) if s > 1 else (seg,)):
                    want.add(tuple(rest[:k] + piece + rest[k:]))
    want.discard(tuple(seq))
    assert got - {tuple(seq)} == want


def test_a_reordered_tour_is_no_longer_called_optimal(runs_plan, robot):
    p, problem, _ = runs_plan
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == p.tours[0].region))
    start = [0, *np.random.default_rng(2).permutation(np.arange(1, len(sub))).tolist()]
    cost = problem.cost_of(start)
    claimed = Result(order=start, cost=cost, status=Status.OPTIMAL, lower_bound=cost,
                     solver="exact")
    out = refine_result(claimed, problem, sub, robot, "time", True)
    assert out.order != claimed.order
    assert out.status is Status.FEASIBLE and out.lower_bound == cost
    assert out.steps[-1]["solver"] == "runs" and "re-ordered" in out.message


def test_a_larger_region_refines_on_its_near_candidates(runs_plan, robot, monkeypatch):
    # the room's region valued as a region above DENSE_TILES: near candidates only
    p, problem, _ = runs_plan
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == p.tours[0].region))
    pricing = MovePricing.of(robot)
    start = [0, *np.random.default_rng(3).permutation(np.arange(1, len(sub))).tolist()]
    monkeypatch.setattr(run_tours, "DENSE_TILES", 10)
    order, before, after = refine(start, problem.cost, sub, pricing, "time", True)
    value = RunValue(problem.cost, sub, pricing, "time", True)
    assert order[0] == 0 and sorted(order) == list(range(len(sub)))
    assert after < before and after == pytest.approx(float(value(np.array(order))[0]))
    # no near candidate is better; the same call gives the same tour
    near = _candidates(np.array(order))[value.near_rows(np.array(order), run_tours.NEIGHBOURS)]
    assert value(near).min() >= after - 1e-9 * after
    assert refine(start, problem.cost, sub, pricing, "time", True)[0] == order


def test_a_region_above_max_tiles_keeps_its_tour(runs_plan, robot, monkeypatch):
    p, problem, _ = runs_plan
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == p.tours[0].region))
    start = [0, *np.random.default_rng(4).permutation(np.arange(1, len(sub))).tolist()]
    pricing = MovePricing.of(robot)
    monkeypatch.setattr(run_tours, "MAX_TILES", len(sub) - 1)
    order, before, after = refine(start, problem.cost, sub, pricing, "time", True)
    assert order == start and after == before
    monkeypatch.setattr(run_tours, "MAX_TILES", len(sub))
    assert refine(start, problem.cost, sub, pricing, "time", True)[2] < before
