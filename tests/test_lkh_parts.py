"""solvers.lkh_parts without LKH: a part's matrices (priced in row chunks) and the time
reserve shared with ``auto``."""

import numpy as np
import pytest

from solvers import Problem, SparseProblem, lkh_parts


def _sparse(n=30, seed=0):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(0.5, 9.0, size=(n, n))
    np.fill_diagonal(cost, 0.0)
    calls = []

    def pair_cost(s, d):
        calls.append(len(s))
        assert not np.any(s == d)  # never asked for a self-loop
        return cost[s, d]

    dense = Problem(cost, closed=True)
    sp = SparseProblem.from_dense(dense, 5)
    sp = SparseProblem(sp.neighbours, sp.neighbour_cost, pair_cost, closed=True)
    return sp, cost, calls


@pytest.mark.parametrize("chunk", [1, 7, 30, 1 << 20])
def test_part_matrix_in_row_chunks_prices_every_arc_once(monkeypatch, chunk):
    sp, cost, calls = _sparse()
    nodes = np.random.default_rng(1).permutation(30)[:13]
    monkeypatch.setattr(lkh_parts, "_CHUNK_ARCS", chunk)
    calls.clear()
    real, ints = lkh_parts._part_matrix(sp, nodes)
    want = cost[np.ix_(nodes, nodes)]
    np.fill_diagonal(want, 0.0)
    assert np.array_equal(real, want)
    assert sum(calls) == 13 * 12  # every off-diagonal arc, once
    rows = max(1, chunk // 13)
    assert len(calls) == -(-13 // rows)  # one call per block of rows
    scaled = np.rint(want * (lkh_parts._REAL_MAX_INT / want.max()))
    inner = np.ix_(np.arange(12), np.arange(1, 13))  # arcs not out of last, not into first
    assert np.array_equal(ints[inner], scaled[inner])
    assert (ints[12, 1:12] == lkh_parts._BIG).all() and (ints[1:12, 0] == lkh_parts._BIG).all()
    assert ints[12, 0] == 0 and (np.diag(ints) == 0).all()


def test_final_reserve_is_two_percent_at_most_one_second():
    from solvers import auto

    assert auto.final_reserve(10.0) == pytest.approx(0.2)
    assert auto.final_reserve(50.0) == pytest.approx(1.0)
    assert auto.final_reserve(900.0) == 1.0
    assert lkh_parts.final_reserve is auto.final_reserve  # one rule for both solvers
