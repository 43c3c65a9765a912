"""Conformance battery run against every registered solver (and a few chains).

Optima come from an independent Held-Karp dynamic programme written here.
"""

import numpy as np
import pytest

from solvers import Problem, Status, solve
from solvers.registry import SPECS

# Options that keep each solver quick on tiny instances (the battery checks behaviour).
FAST = {
    "ortools": {"time_limit": 0.2},
    "aco": {"iterations": 15, "ants": 8},
    "lkh": {"runs": 2},
    "ils": {"kicks": 300},
    "auto": {"kicks": 300},
}
CHAINS = ["nearest+oropt", "2opt+oropt", "aco+oropt", "nearest+2opt+oropt", "zigzag+2opt",
          "spiral+oropt", "nearest+exact", "nearest+ortools", "nearest+aco", "nearest+ils",
          "zigzag+ils", "ils+oropt", "nearest+auto"]


def held_karp(cost, closed, start):
    """Optimal tour/path cost by dynamic programming over subsets (n <= 13)."""
    c = np.asarray(cost, dtype=float)
    n = len(c)
    full = (1 << n) - 1
    dp = np.full((1 << n, n), np.inf)
    if closed:
        firsts = [0 if start is None else start]
    else:
        firsts = list(range(n)) if start is None else [start]
    for s in firsts:
        dp[1 << s, s] = 0.0
    for mask in range(1, 1 << n):
        row = dp[mask]
        ends = np.flatnonzero(np.isfinite(row))
        if ends.size == 0:
            continue
        free = [k for k in range(n) if not mask >> k & 1]
        for k in free:
            best = np.min(row[ends] + c[ends, k])
            nm = mask | 1 << k
            if best < dp[nm, k]:
                dp[nm, k] = best
    if closed:
        s = firsts[0]
        return float(min(dp[full, j] + c[j, s] for j in range(n) if j != s))
    return float(dp[full].min())


def instance(kind, n=9, seed=7):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 5
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    if kind == "asym":
        d = d * (1 + 0.5 * rng.random((n, n)))
    feats = np.c_[xy, rng.integers(0, 5, n), rng.random(n) * np.pi]
    return d, feats


VARIANTS = {
    "sym-closed": ("sym", True, None),
    "asym-closed": ("asym", True, None),
    "asym-closed-start": ("asym", True, 3),
    "asym-open": ("asym", False, None),
    "asym-open-start": ("asym", False, 5),
    "sym-open-start": ("sym", False, 0),
}


@pytest.fixture(scope="module")
def problems():
    out = {}
    for key, (kind, closed, start) in VARIANTS.items():
        d, f = instance(kind)
        p = Problem(d, closed=closed, start=start, features=f, name=key)
        out[key] = (p, held_karp(p.cost, closed, start))
    return out


def _params():
    for name, spec in SPECS.items():
        marks = []
        if not spec.installed:
            marks.append(pytest.mark.skip(
                reason=f"{name} needs the optional package '{spec.requires}'"))
        yield pytest.param(name, marks=marks, id=name)
    for chain in CHAINS:
        yield pytest.param(chain, id=chain)


def _opts(name):
    out = {}
    for stage in name.split("+"):
        out.update(FAST.get(stage, {}))
    return out


@pytest.mark.parametrize("name", list(_params()))
def test_conformance(name, problems):
    opts = _opts(name)
    time_limit = opts.pop("time_limit", None)
    exact = SPECS[name.split("+")[-1]].is_exact
    for key, (p, opt) in problems.items():
        r = solve(p, name, seed=11, time_limit=time_limit, **opts)
        assert r.status is not Status.FAILED, (key, r.message)
        assert sorted(r.order) == list(range(p.n)), key  # every node exactly once
        if p.start is not None:
            assert r.order[0] == p.start, key
        assert r.cost == pytest.approx(p.cost_of(r.order), rel=0, abs=1e-9), key
        assert r.cost >= opt - 1e-9, f"{key}: {name} beat the optimum"
        if r.lower_bound is not None:
            assert r.lower_bound <= opt + 1e-9, key
        if exact:
            assert r.status is Status.OPTIMAL and r.cost == pytest.approx(opt, rel=1e-7), key
        assert r.wall_time_s >= 0 and r.solver == name


@pytest.mark.parametrize("name", [n for n in list(SPECS) + CHAINS
                                  if n.split("+")[0] in SPECS])
def test_same_seed_same_answer(name, problems):
    if not all(SPECS[s].installed for s in name.split("+")):
        pytest.skip("optional package missing")
    opts = _opts(name)
    time_limit = opts.pop("time_limit", None)
    p, _ = problems["asym-open"]
    a = solve(p, name, seed=5, time_limit=time_limit, **opts)
    b = solve(p, name, seed=5, time_limit=time_limit, **opts)
    assert a.order == b.order and a.cost == b.cost


def test_seed_changes_randomised_solvers():
    d, f = instance("asym", n=40, seed=3)
    p = Problem(d, features=f)
    orders = {solve(p, "aco", seed=s, iterations=3, ants=4).order for s in range(4)}
    assert len(orders) > 1


def test_heuristics_on_a_larger_instance_stay_above_the_exact_optimum():
    d, f = instance("asym", n=35, seed=9)
    p = Problem(d, features=f)
    opt = solve(p, "exact")
    assert opt.status is Status.OPTIMAL
    for name in ["nearest", "nearest+2opt+oropt", "zigzag", "spiral", "aco+oropt", "ils"]:
        r = solve(p, name, **_opts(name))
        assert r.cost >= opt.cost * (1 - 1e-7), name
