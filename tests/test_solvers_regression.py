"""Known optima (tests/data/solver_optima.json, proven by 'exact' and Held-Karp), exact
back-ends, and the local-search moves checked against brute-force neighbourhoods."""

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from solvers import Problem, Status, solve
from solvers.closed_form import closed_form
from solvers.local_search import or_opt_round, two_opt_round
from solvers.registry import SPECS

DATA = Path(__file__).parent / "data" / "solver_optima.json"
INSTANCES = json.loads(DATA.read_text())["instances"]


def held_karp(c, closed, start):
    c = np.asarray(c, dtype=float)
    n = len(c)
    dp = np.full((1 << n, n), np.inf)
    firsts = [0 if start is None else start] if closed else (
        list(range(n)) if start is None else [start])
    for s in firsts:
        dp[1 << s, s] = 0.0
    for mask in range(1, 1 << n):
        ends = np.flatnonzero(np.isfinite(dp[mask]))
        if ends.size == 0:
            continue
        for k in range(n):
            if not mask >> k & 1:
                v = np.min(dp[mask, ends] + c[ends, k])
                dp[mask | 1 << k, k] = min(dp[mask | 1 << k, k], v)
    full = (1 << n) - 1
    if closed:
        s = firsts[0]
        return float(min(dp[full, j] + c[j, s] for j in range(n) if j != s))
    return float(dp[full].min())


def _problem(inst):
    return Problem(np.array(inst["cost"]), closed=inst["closed"], start=inst["start"],
                   features=np.array(inst["coords"]), name=inst["name"])


@pytest.mark.parametrize("inst", INSTANCES, ids=[i["name"] for i in INSTANCES])
def test_stored_optimum_is_confirmed_by_held_karp(inst):
    p = _problem(inst)
    assert held_karp(p.cost, p.closed, p.start) == pytest.approx(inst["optimum"], abs=1e-6)
    assert p.cost_of(inst["optimal_order"]) == pytest.approx(inst["optimum"], abs=1e-6)


@pytest.mark.parametrize("backend", ["cpsat", "highs"])
@pytest.mark.parametrize("inst", INSTANCES, ids=[i["name"] for i in INSTANCES])
def test_exact_hits_the_known_optimum(inst, backend):
    p = _problem(inst)
    r = solve(p, "exact", backend=backend)
    assert r.status is Status.OPTIMAL
    assert r.cost == pytest.approx(inst["optimum"], abs=1e-6)
    assert r.lower_bound <= r.cost + 1e-9 and r.gap < 1e-6


@pytest.mark.parametrize("inst", INSTANCES, ids=[i["name"] for i in INSTANCES])
def test_strong_heuristics_reach_the_optimum_on_small_instances(inst):
    p = _problem(inst)
    names = ["ortools"] + (["lkh"] if SPECS["lkh"].installed else [])
    for name in names:
        kw = {"time_limit": 0.5} if name == "ortools" else {"runs": 3}
        r = solve(p, name, **kw)
        assert r.cost == pytest.approx(inst["optimum"], abs=1e-5), name


def test_exact_time_limit_returns_bound_and_gap():
    rng = np.random.default_rng(0)
    n = 70
    xy = rng.random((n, 2))
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) * (1 + rng.random((n, n)))
    r = solve(Problem(d), "exact", time_limit=0.05)
    assert r.status in (Status.TIME_LIMIT, Status.OPTIMAL)
    assert r.lower_bound is not None and r.lower_bound <= r.cost
    if r.status is Status.TIME_LIMIT:
        assert r.gap is not None and r.gap >= 0


def test_exact_starting_from_an_optimal_order_keeps_it():
    inst = INSTANCES[1]
    p = _problem(inst)
    r = solve(p, "2opt+exact")
    assert r.status is Status.OPTIMAL and r.cost == pytest.approx(inst["optimum"], abs=1e-6)


# --- local search moves against brute force ----------------------------------------------

def _tour_cost(d, t):
    return float(d[t, np.roll(t, -1)].sum())


def _best_2opt_neighbour(d, t):
    m = len(t)
    best = _tour_cost(d, t)
    for k in range(m):
        r = np.roll(t, -k)
        for i in range(m):
            for j in range(i + 2, m + 1):
                best = min(best, _tour_cost(d, np.r_[r[:i], r[i:j][::-1], r[j:]]))
    return best


def _best_oropt_neighbour(d, t, seg_max=3):
    m = len(t)
    best = _tour_cost(d, t)
    for seg in range(1, seg_max + 1):
        for k in range(m):
            r = np.roll(t, -k)
            s, rest = r[:seg], r[seg:]
            for q in range(len(rest) + 1):
                best = min(best, _tour_cost(d, np.r_[rest[:q], s, rest[q:]]))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_2opt_round_gain_is_exact_on_asymmetric_costs(seed):
    rng = np.random.default_rng(seed)
    d = rng.random((11, 11)) * 10
    np.fill_diagonal(d, 0)
    t = rng.permutation(11)
    new, gain = two_opt_round(d, np.ascontiguousarray(d.T), t, False, 1e-9)
    assert sorted(new) == list(range(11))
    assert _tour_cost(d, t) - _tour_cost(d, new) == pytest.approx(gain, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_oropt_round_gain_is_exact(seed):
    rng = np.random.default_rng(seed)
    d = rng.random((11, 11)) * 10
    np.fill_diagonal(d, 0)
    t = rng.permutation(11)
    new, gain = or_opt_round(d, np.ascontiguousarray(d.T), t, 3, 1e-9)
    assert sorted(new) == list(range(11))
    assert _tour_cost(d, t) - _tour_cost(d, new) == pytest.approx(gain, abs=1e-9)


@pytest.mark.parametrize("closed, start", [(True, None), (False, None), (False, 3)])
@pytest.mark.parametrize("seed", range(3))
def test_local_search_ends_in_a_true_local_optimum(seed, closed, start):
    rng = np.random.default_rng(100 + seed)
    d = rng.random((9, 9)) * 10
    p = Problem(d, closed=closed, start=start)
    cf = closed_form(p)
    r2 = solve(p, "2opt", seed=seed)
    t2 = cf.encode(r2.order)
    assert _best_2opt_neighbour(cf.matrix, t2) >= _tour_cost(cf.matrix, t2) - 1e-9
    ro = solve(p, "oropt", seed=seed)
    to = cf.encode(ro.order)
    assert _best_oropt_neighbour(cf.matrix, to) >= _tour_cost(cf.matrix, to) - 1e-9


def test_oropt_keeps_segments_unreversed_on_a_one_way_street():
    # arcs i -> i+1 are cheap, every reverse arc is dear: the optimum is the one-way cycle
    n = 10
    d = np.full((n, n), 50.0)
    for i in range(n):
        d[i, (i + 1) % n] = 1.0
    perm = [0, 3, 1, 2, 5, 4, 7, 6, 9, 8]
    r = solve(Problem(d), "nearest+oropt")
    assert r.cost == pytest.approx(n)
    assert solve(Problem(d[np.ix_(perm, perm)]), "oropt").cost == pytest.approx(n)


def test_brute_force_agrees_with_held_karp_on_a_tiny_open_instance():
    rng = np.random.default_rng(4)
    d = rng.random((7, 7))
    p = Problem(d, closed=False)
    brute = min(p.cost_of(q) for q in itertools.permutations(range(7)))
    assert held_karp(p.cost, False, None) == pytest.approx(brute)
    assert solve(p, "exact").cost == pytest.approx(brute)


def test_local_search_scales_to_a_few_hundred_nodes():
    rng = np.random.default_rng(1)
    xy = rng.random((300, 2))
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    p = Problem(d, features=xy)
    a = solve(p, "nearest")
    b = solve(p, "nearest+2opt+oropt")
    assert b.cost < 0.95 * a.cost
    assert b.wall_time_s < 20
