"""LKH on sparse problems: the declared decomposition (solvers.lkh_parts) and its dense path."""

import time

import numpy as np
import pytest

from solvers import Problem, SparseProblem, solve

pytest.importorskip("elkai")

MODES = [(True, None), (True, 3), (False, None), (False, 3)]  # (closed, start)


def dense_points(n=120, seed=0, asym=0.3, closed=True, start=None):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 10
    w = rng.random(n)
    c = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) * (1 + asym * w)
    return Problem(c, closed=closed, start=start, features=xy)


def check_valid(problem, res):
    assert sorted(res.order) == list(range(problem.n))
    if problem.start is not None:
        assert res.order[0] == problem.start
    assert res.cost == pytest.approx(problem.cost_of(res.order), rel=1e-12)


@pytest.mark.parametrize("closed, start", MODES)
def test_decomposed_tour_is_valid_and_never_worse_than_its_start(closed, start):
    sp = SparseProblem.from_dense(dense_points(90, seed=1, closed=closed, start=start), 8)
    init = solve(sp, "nearest", starts=1)
    res = solve(sp, "lkh", part_size=25, runs=1, max_trials=50, time_limit=30, seed=2)
    check_valid(sp, res)
    assert res.cost <= init.cost + 1e-9
    assert "LKH by decomposition" in res.message and "4 parts of 22-23 nodes" in res.message


def test_decomposition_is_within_a_few_percent_of_dense_lkh():
    d = dense_points(240, seed=3)
    sp = SparseProblem.from_dense(d, 10)
    dense = solve(d, "lkh", runs=1, time_limit=30, seed=1)
    res = solve(sp, "lkh", part_size=60, runs=1, time_limit=20, seed=1)
    check_valid(sp, res)
    assert res.cost <= 1.04 * dense.cost
    assert "4 parts of 60 nodes" in res.message
    for p in range(1, 5):
        assert f"#{p} 60 nodes" in res.message
    assert "polish by sparse ils" in res.message


def test_time_limit_is_honoured_end_to_end():
    sp = SparseProblem.from_dense(dense_points(400, seed=4), 8)
    t = time.perf_counter()
    res = solve(sp, "lkh", part_size=100, time_limit=4, seed=0)
    assert time.perf_counter() - t < 4 + 6  # generous: not a timing test
    check_valid(sp, res)


def test_same_seed_same_tour():
    sp = SparseProblem.from_dense(dense_points(80, seed=5, closed=False), 8)
    a = solve(sp, "lkh", part_size=30, runs=1, max_trials=30, seed=7)
    b = solve(sp, "lkh", part_size=30, runs=1, max_trials=30, seed=7)
    assert a.order == b.order and a.cost == b.cost


def test_small_sparse_problem_takes_the_dense_path_and_says_so():
    d = dense_points(40, seed=6, closed=False, start=3)
    sp = SparseProblem.from_dense(d, 6)
    res = solve(sp, "lkh", runs=1, time_limit=20)
    check_valid(sp, res)
    assert "solved by dense LKH, no decomposition" in res.message
    assert res.cost == pytest.approx(solve(d, "lkh", runs=1, time_limit=20).cost, rel=0.02)
