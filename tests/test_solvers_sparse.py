"""Sparse problems (candidate lists + pair costs): validation, the sparse solvers, dense parity."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from solvers import Problem, ProblemError, SolverError, SparseProblem, solve
from solvers.registry import SPECS, sparse_names
from solvers.sparse import sparse_closed_form

SPARSE_SOLVERS = {"nearest", "2opt", "oropt", "ortools", "ils", "auto", "lkh"}
MODES = [(True, None), (True, 3), (False, None), (False, 3)]  # (closed, start)


def points_problem(n=40, k=6, seed=0, asym=0.0, closed=True, start=None, features=True):
    """Random points; arc i -> j costs |xi - xj| * (1 + asym * w[j]); k nearest by KD-tree."""
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 10
    w = rng.random(n)

    def pair_cost(s, d):
        return np.hypot(*(xy[s] - xy[d]).T) * (1.0 + asym * w[d])

    _, nb = cKDTree(xy).query(xy, k=k + 1)
    nb = nb[:, 1:]
    cost = pair_cost(np.repeat(np.arange(n), k), nb.ravel()).reshape(n, k)
    return SparseProblem(nb, cost, pair_cost, closed=closed, start=start,
                         features=xy if features else None)


def dense_problem(n=30, seed=0, closed=True, start=None, sym=False):
    rng = np.random.default_rng(seed)
    c = rng.random((n, n)) * 10
    if sym:
        c = (c + c.T) / 2
    np.fill_diagonal(c, 0)
    return Problem(c, closed=closed, start=start, features=rng.random((n, 2)))


def check_valid(problem, res):
    assert sorted(res.order) == list(range(problem.n))
    if problem.start is not None:
        assert res.order[0] == problem.start
    assert res.cost == pytest.approx(problem.cost_of(res.order), rel=1e-12)


# --- the problem type ------------------------------------------------------------------

def test_cost_of_matches_dense_for_any_order():
    rng = np.random.default_rng(1)
    for closed, start in MODES:
        sp = points_problem(25, 5, asym=0.3, closed=closed, start=start)
        dense = sp.to_dense()
        for _ in range(5):
            order = rng.permutation(25)
            if start is not None:
                order = np.concatenate([[start], order[order != start]])
            assert sp.cost_of(order) == pytest.approx(dense.cost_of(order), rel=1e-12)


def test_from_dense_and_to_dense_round_trip():
    d = dense_problem(12)
    sp = SparseProblem.from_dense(d, 11)
    assert sp.k == 11 and not sp.neighbours.flags.writeable
    np.testing.assert_array_equal(sp.to_dense().cost, d.cost)
    few = SparseProblem.from_dense(d, 3)
    row = np.sort(np.delete(d.cost[0], 0))[:3]
    np.testing.assert_allclose(np.sort(few.neighbour_cost[0]), row)


def test_to_dense_refuses_large_n(monkeypatch):
    import solvers.sparse as sparse_mod

    monkeypatch.setattr(sparse_mod, "DENSE_MAX_N", 10)
    with pytest.raises(ProblemError, match="to_dense: n = 40 is above 10"):
        points_problem(40).to_dense()


def _pc(s, d):
    return np.abs(s - d).astype(float)


_NB = np.array([[1, 2], [0, 2], [1, 3], [2, 0]])
_NC = np.abs(_NB - np.arange(4)[:, None]).astype(float)


@pytest.mark.parametrize("kwargs, match", [
    (dict(neighbours=np.arange(4)), r"neighbours: expected an \(n, k\)"),
    (dict(neighbours=np.zeros((0, 2), int), neighbour_cost=np.zeros((0, 2))),
     "at least one node"),
    (dict(neighbours=_NB + 0.5), "integer node indices"),
    (dict(neighbours=np.where(_NB == 3, 4, _NB)), r"entry \[2, 1\] is 4.*0\.\.3 or -1"),
    (dict(neighbours=np.where(_NB == 3, -2, _NB)), r"entry \[2, 1\] is -2"),
    (dict(neighbours=np.array([[1, 2], [1, 2], [1, 3], [2, 0]])),
     r"entry \[1, 0\] is node 1 itself.*self-loops"),
    (dict(neighbour_cost=_NC[:, :1]), r"neighbour_cost: expected shape \(4, 2\)"),
    (dict(neighbour_cost=np.where(_NB == 3, np.nan, _NC)), r"\[2, 1\] is nan.*finite"),
    (dict(neighbour_cost=np.where(_NB == 3, -1.0, _NC)), r"\[2, 1\] is -1.0.*>= 0"),
    (dict(neighbour_cost=_NC + 1.0), r"arc 0 -> 1 costs 2.0 in the lists but 1.0 by pair_cost"),
    (dict(pair_cost="abs"), "pair_cost: expected a callable"),
    (dict(pair_cost=lambda s, d: np.ones(3)), r"pair_cost: returned shape \(3,\)"),
    (dict(pair_cost=lambda s, d: -_pc(s, d)), r"pair_cost: arc 0 -> 1 costs -1.0"),
    (dict(pair_cost=lambda s, d: 1 / 0), "pair_cost: raised ZeroDivisionError"),
    (dict(start=4), "start: node 4 is out of range 0..3"),
    (dict(start=1.0), "start: expected an integer"),
    (dict(closed="yes"), "closed: expected True or False"),
    (dict(features=np.zeros((3, 2))), r"features: expected shape \(4, d\)"),
    (dict(features=np.full((4, 2), np.inf)), "features: entry"),
])
def test_bad_sparse_input_is_a_clear_one_line_error(kwargs, match):
    args = dict(neighbours=_NB, neighbour_cost=_NC, pair_cost=_pc)
    args.update(kwargs)
    with pytest.raises(ProblemError, match=match) as info:
        SparseProblem(**args)
    assert "\n" not in str(info.value)


def test_bad_orders_are_rejected():
    sp = points_problem(10, 3, start=2)
    with pytest.raises(ProblemError, match="permutation of 0..9"):
        sp.cost_of([2, 1, 1, 3, 4, 5, 6, 7, 8, 9])
    with pytest.raises(ProblemError, match="fixed start 2"):
        sp.cost_of(range(10))


def test_empty_slots_are_allowed_and_ignored():
    nb = np.array([[1, -1], [2, -1], [3, 0], [0, -1]])
    nc = np.where(nb >= 0, np.abs(nb - np.arange(4)[:, None]), 123.0).astype(float)
    sp = SparseProblem(nb, nc, _pc)
    assert np.isinf(sp.neighbour_cost[0, 1])
    for name in ("nearest", "nearest+2opt+oropt"):
        check_valid(sp, solve(sp, name))


# --- the registry and solve() ----------------------------------------------------------

def test_exactly_the_sparse_capable_solvers_are_flagged():
    assert set(sparse_names()) == SPARSE_SOLVERS
    for name, spec in SPECS.items():
        assert spec.accepts_sparse == (name in SPARSE_SOLVERS)
    assert "rl-ppo" in SPECS and not SPECS["rl-ppo"].accepts_sparse


@pytest.mark.parametrize("name", ["exact", "aco", "zigzag", "nearest+aco"])
def test_dense_only_solver_given_a_sparse_problem_is_a_clear_error(name):
    with pytest.raises(SolverError, match=r"need a dense cost matrix.*sparse-capable solvers: "
                                          r"nearest, 2opt, oropt, ils, auto, lkh, ortools.*"
                                          r"to_dense") as info:
        solve(points_problem(10, 3), name)
    assert "\n" not in str(info.value)


def test_tiny_sparse_problems_are_enumerated():
    sp = points_problem(3, 2)
    res = solve(sp, "nearest+oropt")
    assert res.is_optimal and res.cost == pytest.approx(sp.to_dense().cost_of(res.order))


# --- every sparse solver: valid, exact costs, start, open/closed, seeds ------------------

CHAINS = ["nearest", "oropt", "2opt", "nearest+2opt+oropt", "nearest+ortools"]


@pytest.mark.parametrize("closed, start", MODES)
@pytest.mark.parametrize("name", CHAINS)
def test_sparse_solvers_give_valid_orders_with_exact_costs(name, closed, start):
    sp = points_problem(40, 6, seed=2, asym=0.4, closed=closed, start=start)
    opts = dict(solution_limit=50, time_limit=5) if "ortools" in name else {}
    res = solve(sp, name, **opts)
    check_valid(sp, res)
    assert res.cost == pytest.approx(sp.to_dense().cost_of(res.order), rel=1e-12)


def test_same_seed_same_answer():
    sp = points_problem(400, 8, seed=3, asym=0.3)
    a = solve(sp, "nearest+2opt+oropt", seed=7, starts=4)
    b = solve(sp, "nearest+2opt+oropt", seed=7, starts=4)
    assert a.order == b.order and a.cost == b.cost


@pytest.mark.parametrize("moves", ["oropt", "2opt", "2opt+oropt"])
@pytest.mark.parametrize("closed, start", MODES)
def test_sparse_local_search_never_worsens_and_improves_a_random_start(moves, closed, start):
    sp = points_problem(120, 8, seed=4, asym=0.5, closed=closed, start=start)
    rng = np.random.default_rng(0)
    order = rng.permutation(120)
    if start is not None:
        order = np.concatenate([[start], order[order != start]])
    before = sp.cost_of(order)
    res = solve(sp, moves, init=order)
    check_valid(sp, res)
    assert res.cost < 0.8 * before  # a random order is far from a local optimum
    none = solve(sp, moves, init=order, max_rounds=0)
    if closed and start is None:  # closed tours come back rotated to node 0
        order = np.roll(order, -int(np.flatnonzero(order == 0)[0]))
    assert none.order == tuple(int(v) for v in order)


def test_local_search_from_a_good_tour_never_worsens_it():
    sp = points_problem(200, 8, seed=5, asym=0.5)
    good = solve(sp, "nearest+2opt+oropt")
    for moves in ("oropt", "2opt"):
        again = solve(sp, moves, init=good.order)
        assert again.cost <= good.cost + 1e-9


def test_nearest_fallback_when_all_candidates_are_visited():
    for features in (True, False):
        sp = points_problem(300, 1, seed=6, features=features)
        res = solve(sp, "nearest", starts=1)
        check_valid(sp, res)
        assert "left the candidate lists" in res.message
        assert int(res.message.split("; ")[1].split()[0]) > 0


# --- sparse and dense agree where both fit (complete lists, k = n - 1) -------------------

@pytest.mark.parametrize("closed, start", MODES)
@pytest.mark.parametrize("sym", [False, True])
def test_nearest_gives_the_dense_tour_with_complete_lists(closed, start, sym):
    d = dense_problem(30, seed=8, closed=closed, start=start, sym=sym)
    sp = SparseProblem.from_dense(d, 29)
    for starts in (1, 7, None):
        a = solve(d, "nearest", seed=3, starts=starts if starts else 30)
        b = solve(sp, "nearest", seed=3, starts=starts if starts else 30)
        assert a.order == b.order
        assert a.cost == pytest.approx(b.cost, rel=1e-12)


@pytest.mark.parametrize("closed, start", MODES)
def test_ortools_gives_the_dense_tour_with_complete_lists(closed, start):
    d = dense_problem(25, seed=9, closed=closed, start=start)
    sp = SparseProblem.from_dense(d, 24)
    init = solve(d, "nearest").order
    opts = dict(init=init, metaheuristic="GREEDY_DESCENT", time_limit=30)
    a, b = solve(d, "ortools", **opts), solve(sp, "ortools", **opts)
    assert a.order == b.order
    assert a.cost == pytest.approx(b.cost, rel=1e-12)


@pytest.mark.parametrize("closed, start", MODES)
@pytest.mark.parametrize("moves", ["oropt", "2opt"])
@pytest.mark.parametrize("sym", [False, True])
def test_sparse_local_search_with_complete_lists_is_a_dense_local_optimum(moves, closed, start,
                                                                         sym):
    """k = n - 1: the sparse neighbourhood is the dense one, so dense search finds nothing."""
    d = dense_problem(30, seed=10, closed=closed, start=start, sym=sym)
    sp = SparseProblem.from_dense(d, 29)
    res = solve(sp, moves, seed=1)
    again = solve(d, moves, init=res.order)
    assert again.cost == pytest.approx(res.cost, rel=1e-12)
    assert again.message.startswith("0 improving round(s)"), again.message


def test_sparse_costs_close_to_dense_on_points():
    """With k = 10 of n = 300 the lists cost little: within a few % of the dense search."""
    sp = points_problem(300, 10, seed=11)
    a = solve(sp, "nearest+2opt+oropt")
    b = solve(sp.to_dense(), "nearest+2opt+oropt")
    assert a.cost <= 1.05 * b.cost


def test_closed_form_preserves_costs():
    for closed, start in MODES:
        sp = points_problem(12, 4, asym=0.3, closed=closed, start=start)
        cf = sparse_closed_form(sp)
        order = list(range(12)) if start is None else [start] + [v for v in range(12)
                                                                  if v != start]
        t = cf.encode(order)
        assert cf.tour_cost(t) == pytest.approx(sp.cost_of(order), rel=1e-12)
        assert cf.decode(np.roll(t, 5)) == tuple(order)


@pytest.mark.parametrize("closed, start", MODES)
@pytest.mark.parametrize("moves", ["oropt", "2opt"])
def test_every_candidate_move_delta_is_exact_for_asymmetric_costs(moves, closed, start):
    """Each move the sparse search proposes changes the tour cost by exactly its delta."""
    from solvers.sparse_search import (
        _apply_or_opt,
        _apply_two_opt,
        _or_opt_moves,
        _Tour,
        _two_opt_moves,
    )

    sp = points_problem(30, 5, seed=12, asym=0.8, closed=closed, start=start)
    cf = sparse_closed_form(sp)
    rng = np.random.default_rng(3)
    t = rng.permutation(cf.m)
    tour = _Tour(cf, t)
    positions = np.arange(cf.m)
    if moves == "oropt":
        cand = _or_opt_moves(tour, positions, 3, -np.inf)
    else:
        cand = _two_opt_moves(tour, positions, -np.inf)
    assert len(cand) >= sp.n  # a best move per position (the dummy has no list)
    for mv in cand:
        trial = _Tour(cf, t)
        (_apply_or_opt if moves == "oropt" else _apply_two_opt)(trial, [mv])
        assert sorted(trial.t) == list(range(cf.m))
        assert trial.cost == pytest.approx(cf.tour_cost(trial.t), rel=1e-12, abs=1e-12)
        assert trial.cost - tour.cost == pytest.approx(mv[0], rel=1e-9, abs=1e-9)


def test_time_limit_stops_the_sparse_search_with_a_valid_order():
    sp = points_problem(1500, 8, seed=13)
    init = solve(sp, "nearest", starts=1).order
    res = solve(sp, "oropt", init=init, time_limit=1e-6)
    check_valid(sp, res)
    assert res.status.value == "time_limit"
    assert res.cost <= sp.cost_of(init) + 1e-9
