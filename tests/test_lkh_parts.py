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


# --- the TIME_LIMIT status paths (LKH replaced by a stand-in: no elkai needed) ------------

def _fake_lkh(status, calls):
    """A stand-in for ``solvers.lkh.lkh`` that returns each part's path as it is."""
    from solvers.result import Outcome

    def fake(problem, *, time_limit=None, **kwargs):
        calls.append(time_limit)
        return Outcome(tuple(range(problem.n)), status, message="stand-in")

    return fake


def _decompose(monkeypatch, status, **kwargs):
    from solvers.result import Status

    sp, _, _ = _sparse(n=30, seed=2)
    calls = []
    monkeypatch.setattr(lkh_parts, "lkh", _fake_lkh(status, calls))
    init = tuple(int(v) for v in np.random.default_rng(4).permutation(30))
    out = lkh_parts.lkh_sparse(sp, init=init, rng=np.random.default_rng(0), part_size=10,
                               **kwargs)
    assert sorted(out.order) == list(range(30))
    assert out.status in (Status.FEASIBLE, Status.TIME_LIMIT)
    return out, init, calls


def test_parts_left_out_for_time_give_time_limit_and_the_initial_order(monkeypatch):
    from solvers.result import Status

    out, init, calls = _decompose(monkeypatch, Status.FEASIBLE, time_limit=1e-3,
                                  polish=False)
    assert calls == []  # no part had time for LKH
    assert out.status is Status.TIME_LIMIT
    assert out.order == init  # every part kept its initial path
    assert "0 improved, 3 skipped for time" in out.message
    assert out.message.count("skipped (") == 3


def test_a_part_stopped_by_its_time_limit_gives_time_limit(monkeypatch):
    from solvers.result import Status

    done, init, calls = _decompose(monkeypatch, Status.FEASIBLE, polish=False)
    assert done.status is Status.FEASIBLE and len(calls) == 3 and done.order == init
    out, _, calls = _decompose(monkeypatch, Status.TIME_LIMIT, polish=False)
    assert len(calls) == 3 and out.status is Status.TIME_LIMIT
    assert out.order == init and "0 skipped for time" in out.message


def test_a_polish_stopped_by_its_time_limit_gives_time_limit(monkeypatch):
    import solvers.ils
    from solvers.result import Outcome, Status

    limits = []

    def polish(problem, *, init, time_limit, rng):
        limits.append(time_limit)
        return Outcome(tuple(init), Status.TIME_LIMIT, message="kicks left")

    monkeypatch.setattr(solvers.ils, "ils_sparse", polish)
    out, init, calls = _decompose(monkeypatch, Status.FEASIBLE, time_limit=60.0)
    assert len(calls) == 3 and len(limits) == 1 and 0 < limits[0] < 60.0
    assert out.status is Status.TIME_LIMIT and out.order == init
    assert "polish by sparse ils" in out.message and "kicks left" in out.message
