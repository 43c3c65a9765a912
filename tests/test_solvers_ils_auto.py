"""The compiled ILS, the `auto` portfolio, options as registry data, failures as errors.

Optima of the small instances come from the exact solver (proved) and, for n <= 11, from a
Held-Karp dynamic programme in tests/test_solvers_conformance.py.
"""

import json
import math

import numpy as np
import pytest
from test_solvers_conformance import held_karp

import solvers
from solvers import (
    OptionError,
    Problem,
    ProblemError,
    SolverFailedError,
    SparseProblem,
    Status,
    check,
    solve,
)
from solvers.registry import SPECS, Option


def searched(steps):
    """The solver steps of an ``auto`` result (the numba start-up step only appears in the
    first call of a process)."""
    return [s["solver"] for s in steps if s["solver"] != "numba start-up"]


def energy_like(n, seed, closed=True, start=None):
    """A structured asymmetric instance: a grid with holes, distance + shape change + turn."""
    rng = np.random.default_rng(seed)
    side = int(math.ceil(math.sqrt(n * 1.3)))
    cells = np.argwhere(rng.random((side, side)) < 0.85)[:n]
    xy = cells * 0.3
    shape = rng.integers(0, 5, len(xy))
    head = rng.integers(0, 4, len(xy)) * np.pi / 2
    table = rng.random((5, 5)) * 0.8
    np.fill_diagonal(table, 0)
    d = 4 * np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    d += table[shape[:, None], shape[None]]
    d += 0.5 * np.abs(np.angle(np.exp(1j * (head[None] - head[:, None]))))
    return Problem(d, closed=closed, start=start, features=np.c_[xy, shape, head])


@pytest.mark.parametrize("closed,start", [(True, None), (False, None), (False, 2), (True, 4)])
def test_ils_reaches_the_held_karp_optimum_on_small_instances(closed, start):
    for seed in range(3):
        p = energy_like(11, seed, closed=closed, start=start)
        opt = held_karp(p.cost, closed, start)
        r = solve(p, "ils", seed=seed, kicks=500)
        assert r.cost == pytest.approx(opt, rel=1e-9), seed


@pytest.mark.parametrize("n", [40, 70])
def test_ils_within_half_a_percent_of_the_proven_optimum(n):
    gaps = []
    for seed in range(2):
        p = energy_like(n, 100 + seed)
        opt = solve(p, "exact")
        assert opt.status is Status.OPTIMAL
        r = solve(p, "ils", seed=seed, kicks=3000)
        gaps.append(r.cost / opt.cost - 1)
        assert r.cost >= opt.cost * (1 - 1e-9)
    assert max(gaps) <= 0.005, gaps


def test_ils_beats_nearest_two_opt_or_opt_on_a_larger_instance():
    p = energy_like(250, 7)
    base = solve(p, "nearest+2opt+oropt")
    r = solve(p, "ils", kicks=5000)
    assert r.cost < base.cost * 0.99


def test_ils_same_seed_same_tour_and_seeds_differ():
    p = energy_like(120, 3)
    a = solve(p, "ils", seed=1, kicks=400)
    b = solve(p, "ils", seed=1, kicks=400)
    assert a.order == b.order
    tours = {solve(p, "ils", seed=s, kicks=400).order for s in range(4)}
    assert len(tours) > 1


def test_ils_improves_a_given_order_and_never_returns_worse():
    p = energy_like(60, 5)
    init = tuple(range(60))
    r = solve(p, "ils", init=init, kicks=0)
    assert r.cost <= p.cost_of(init)
    assert "kick" in r.message


def test_ils_time_limit_stops_a_long_run():
    p = energy_like(300, 1)
    r = solve(p, "ils", time_limit=0.3, seed=0)
    assert r.status is Status.TIME_LIMIT and "time limit" in r.message
    assert sorted(r.order) == list(range(300))


def _sparse(p: Problem, k: int) -> SparseProblem:
    return SparseProblem.from_dense(p, k)


@pytest.mark.parametrize("closed,start", [(True, None), (False, None), (False, 0)])
def test_ils_sparse_matches_dense_quality(closed, start):
    p = energy_like(150, 11, closed=closed, start=start)
    dense = solve(p, "ils", kicks=3000, seed=0)
    sp = _sparse(p, 10)
    r = solve(sp, "ils", kicks=3000, seed=0)
    assert r.cost == pytest.approx(sp.cost_of(r.order))
    assert r.cost == pytest.approx(p.cost_of(r.order))
    if start is not None:
        assert r.order[0] == start
    assert r.cost <= dense.cost * 1.02
    assert r.cost < solve(sp, "nearest+2opt+oropt").cost


# --- auto ------------------------------------------------------------------------------

def test_auto_proves_small_instances_and_records_its_steps():
    p = energy_like(30, 2)
    r = solve(p, "auto", seed=0)
    assert r.status is Status.OPTIMAL and r.gap is not None and r.gap < 1e-6
    assert searched(r.steps) == ["ils", "exact"]
    assert "ils" in r.message and "exact" in r.message and "optimal" in r.message
    doc = json.loads(json.dumps(r.to_dict()))
    assert searched(doc["steps"]) == ["ils", "exact"]
    assert doc["steps"][-1]["status"] == "optimal"


def test_auto_above_exact_max_n_runs_ils_and_a_bound():
    p = energy_like(60, 4)
    r = solve(p, "auto", exact_max_n=20, kicks=500)
    assert searched(r.steps) == ["ils", "bound:assignment"]
    assert r.lower_bound is not None and r.lower_bound <= r.cost
    assert "gap" in r.message


def test_auto_on_a_sparse_problem_is_ils_only():
    p = energy_like(80, 6)
    r = solve(_sparse(p, 8), "auto", kicks=300)
    assert searched(r.steps) == ["ils"]
    assert "no lower bound" in r.message


def test_auto_budget_starts_after_the_numba_start_up(monkeypatch):
    import time

    import solvers.ils

    def slow_warm():
        time.sleep(1.0)
        return 1.0

    monkeypatch.setattr(solvers.ils, "warm", slow_warm)
    r = solve(energy_like(150, 2), "auto", seed=0, time_limit=1.0, kicks=10**9, exact_max_n=0)
    assert r.steps[0]["solver"] == "numba start-up" and r.steps[0]["wall_time_s"] >= 1.0
    assert "before the budget" in r.steps[0]["message"]
    assert r.steps[1]["solver"] == "ils" and r.steps[1]["wall_time_s"] >= 0.6
    assert r.steps[1]["status"] == "time_limit"


def test_auto_same_seed_same_tour():
    p = energy_like(150, 8)
    a = solve(p, "auto", seed=3, kicks=300, exact_max_n=0)
    b = solve(p, "auto", seed=3, kicks=300, exact_max_n=0)
    assert a.order == b.order


# --- options as data -------------------------------------------------------------------

@pytest.mark.parametrize("name,opts,match", [
    ("aco", {"alpha": float("nan")}, "alpha"),
    ("aco", {"beta": float("inf")}, "beta"),
    ("aco", {"rho": 1.5}, "rho"),
    ("aco", {"ants": 2.0}, "ants"),
    ("oropt", {"segment_max": 0}, "segment_max"),
    ("oropt", {"max_rounds": -1}, "max_rounds"),
    ("nearest", {"starts": True}, "starts"),
    ("exact", {"backend": "gurobi"}, "backend"),
    ("ortools", {"metaheuristic": "TABU"}, "metaheuristic"),
    ("ils", {"kicks": -1}, "kicks"),
    ("ils", {"or3opt": 1}, "or3opt"),
    ("zigzag", {"axis": "z"}, "axis"),
    ("lkh", {"runs": 0}, "runs"),
])
def test_check_refuses_bad_values_with_one_line(name, opts, match):
    with pytest.raises(OptionError, match=match) as info:
        check(name, **opts)
    assert "\n" not in str(info.value)


def test_check_suggests_a_near_option_name_and_returns_effective_options():
    with pytest.raises(OptionError, match="did you mean 'kicks'"):
        check("nearest+ils", kiks=3)
    eff = check("nearest+ils", kicks=np.int64(3), time_limit=2, seed=1)
    assert eff["kicks"] == 3 and type(eff["kicks"]) is int
    assert eff["neighbours"] == SPECS["ils"].defaults["neighbours"]
    assert eff["time_limit"] == 2.0 and eff["seed"] == 1


def test_every_registered_option_declares_a_kind_and_accepts_its_default():
    for spec in SPECS.values():
        for opt in spec.options:
            assert opt.doc and opt.kind
            assert opt.check(opt.default) == opt.default or opt.default is None


def test_option_data_rejects_a_bad_declaration():
    with pytest.raises(ValueError):
        Option("x", 5, "doc", kind="int", low=10)
    with pytest.raises(ValueError):
        Option("x", "a", "doc", kind="choice")


def test_complex_costs_refused():
    with pytest.raises(ProblemError, match="complex"):
        Problem(np.ones((4, 4)) * (1 + 1j))
    p = Problem(np.ones((4, 4)))
    with pytest.raises(ProblemError, match="complex"):
        SparseProblem(np.array([[1], [2], [3], [0]]), np.ones((4, 1)),
                      lambda s, d: np.ones(len(s)) * (1 + 2j))
    assert p.n == 4


def test_public_helpers_and_old_names_still_work():
    from solvers.api import parse_chain
    from solvers.result import _jsonable

    assert [s.name for s in solvers.parse_chain("nearest+ils")] == ["nearest", "ils"]
    assert parse_chain is solvers.parse_chain
    assert solvers.jsonable({"a": np.float64(1.5), "b": (1, np.int64(2)), "c": math.inf}) == {
        "a": 1.5, "b": [1, 2], "c": None}
    assert _jsonable is solvers.jsonable


# --- failures and limits ---------------------------------------------------------------

def test_a_solver_without_a_tour_raises_one_line_naming_it():
    p = energy_like(40, 1)
    with pytest.raises(SolverFailedError, match="solver 'aco' ended without a tour") as info:
        solve(p, "aco", time_limit=1e-9)
    assert "\n" not in str(info.value)


def test_exact_refuses_a_region_too_large_to_model():
    p = Problem(np.ones((800, 800)))
    with pytest.raises(solvers.SolverError, match="too many to model"):
        solve(p, "exact", time_limit=1)


def test_exact_time_limit_includes_model_building():
    p = energy_like(200, 3)
    r = solve(p, "exact", time_limit=0.01)
    assert r.status is Status.TIME_LIMIT and sorted(r.order) == list(range(200))
    assert r.lower_bound is not None and r.lower_bound <= r.cost


def test_huge_time_limit_does_not_overflow_ortools():
    p = energy_like(12, 1)
    r = solve(p, "ortools", time_limit=1e308, solution_limit=5)
    assert sorted(r.order) == list(range(12))


@pytest.mark.skipif(not SPECS["lkh"].installed, reason="needs the optional package elkai")
def test_lkh_parameters_by_size_and_huge_time_limit():
    small = energy_like(20, 1)
    r = solve(small, "lkh", runs=1, time_limit=1e308)
    assert sorted(r.order) == list(range(20)) and "subgradient" not in r.message
    rng = np.random.default_rng(0)
    xy = rng.random((320, 2))
    big = Problem(np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)))
    r = solve(big, "lkh", runs=1, max_trials=3, time_limit=60)
    assert "no subgradient ascent" in r.message and "MAX_TRIALS 3" in r.message


@pytest.mark.parametrize("asym", [0.0, 0.3])
def test_ils_sparse_prices_missed_arcs_and_reaches_the_dense_local_optimum(asym):
    """Moves that need an arc outside the sparse table are looked at again once it is
    priced: the first local search on the same lists ends within 2 % of the dense one."""
    rng = np.random.default_rng(11)
    n = 600
    xy = rng.random((n, 2)) * np.sqrt(n)
    w = rng.random(n)
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) * (1 + asym * w[None, :])
    p = Problem(d)
    dense = solve(p, "ils", seed=0, kicks=0)
    sp = SparseProblem.from_dense(p, 10)  # the lists the dense search uses, no more
    r = solve(sp, "ils", seed=0, kicks=0)
    assert "more on demand" in r.message
    priced = int(r.message.split(" more on demand")[0].rsplit(" ", 1)[-1])
    assert priced > 0
    assert np.isfinite(r.cost) and r.cost == pytest.approx(p.cost_of(r.order), rel=1e-12)
    assert r.cost <= 1.02 * dense.cost


WARM_CHILD = """
import numpy as np
from numba.core.registry import CPUDispatcher
from solvers import Problem, SparseProblem, solve
from solvers import _ils_kernel, _ils_moves, _ils_tour, ils

def signatures():
    return {f"{m.__name__}.{k}": len(f.signatures) for m in (_ils_kernel, _ils_moves, _ils_tour)
            for k, f in vars(m).items() if isinstance(f, CPUDispatcher)}

assert ils.warm() > 0
before = signatures()
rng = np.random.default_rng(0)
xy = rng.random((60, 2))
c = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
asym = c * (1 + 0.3 * rng.random((60, 60)))
for p in (Problem(c), Problem(asym), Problem(asym, closed=False),
          Problem(asym, closed=False, start=3), SparseProblem.from_dense(Problem(asym), 8)):
    steps = [s["solver"] for s in solve(p, "auto", time_limit=2, seed=0, exact_max_n=0).steps]
    assert "numba start-up" not in steps, steps  # once a process, before the first budget
after = signatures()
print(sorted(k for k in after if after[k] != before.get(k, 0)))
"""


def test_auto_leaves_no_numba_compiling_inside_its_budget():
    """After ``ils.warm()`` (auto's start-up step, before the budget) no ``auto`` run of any
    kind compiles another kernel signature: the start-up is wholly outside the budget.

    It runs in a fresh process (this one's kernels are compiled already). The kernels are
    cached on disk (``solvers._jit``), so the child only loads them: on a cold numba cache
    (a fresh CI machine) the compile, 20-30 s, is paid once, here, by the ``warm()`` below
    (or by an earlier ILS test of this process, then it returns at once), never again by the
    child (measured: alone on a cold cache 23.6 s in the child before, 3.6 s after). Only where
    numba can write no cache (``_jit`` warns) does every process, the child too, compile."""
    import subprocess
    import sys

    from solvers.ils import warm

    warm()  # a cold cache's compile paid in this process, written to disk
    proc = subprocess.run([sys.executable, "-c", WARM_CHILD], capture_output=True, text=True,
                          timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "[]", f"compiled inside the budget: {proc.stdout}"
