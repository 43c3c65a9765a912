"""The lkh option ``polish`` (sparse decomposition without the ils polish) and its declaration."""

import re

import numpy as np
import pytest

import solvers
from solvers import OptionError, Problem, SparseProblem, solve


def test_polish_is_declared_as_a_bool_defaulting_to_true():
    assert solvers.check("lkh")["polish"] is True
    assert solvers.check("lkh", polish=False)["polish"] is False
    with pytest.raises(OptionError, match="polish"):
        solvers.check("lkh", polish="no")


def sparse_points(n=90, seed=1):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 10
    c = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) * (1 + 0.3 * rng.random(n))
    return SparseProblem.from_dense(Problem(c, closed=True, features=xy), 8)


def test_no_polish_returns_the_stitched_lkh_tour():
    pytest.importorskip("elkai")
    sp = sparse_points()
    init = solve(sp, "nearest", starts=1)
    res = solve(sp, "lkh", part_size=25, runs=1, max_trials=50, time_limit=30, seed=2,
                polish=False)
    assert sorted(res.order) == list(range(sp.n))
    assert "no polish (polish=False)" in res.message and "sparse ils" not in res.message
    stitched = float(re.search(r"stitched cost ([0-9.e+]+)", res.message).group(1))
    assert res.cost == pytest.approx(stitched, rel=1e-5)  # the message's 6 significant digits
    assert res.cost <= init.cost + 1e-9
    # the default polishes: a different path through the solver, never worse than no polish
    pol = solve(sp, "lkh", part_size=25, runs=1, max_trials=50, time_limit=30, seed=2)
    assert "polish by sparse ils" in pol.message
    assert pol.cost <= res.cost + 1e-9


def test_polish_is_ignored_on_dense_problems():
    pytest.importorskip("elkai")
    d = Problem(sparse_points(30).to_dense().cost, closed=True)
    a = solve(d, "lkh", runs=1, seed=3, polish=False)
    b = solve(d, "lkh", runs=1, seed=3)
    assert a.order == b.order
