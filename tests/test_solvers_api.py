"""The solvers API: Problem validation, Result, registry, solve() errors and chains."""

import json
import subprocess
import sys

import numpy as np
import pytest

import solvers
from solvers import (
    MissingDependencyError,
    OptionError,
    Problem,
    ProblemError,
    Result,
    SolverError,
    Status,
    UnknownSolverError,
    available,
    solve,
    tour_cost,
)
from solvers.closed_form import closed_form
from solvers.registry import SPECS, SolverSpec


def square(n=6, seed=0, sym=False):
    rng = np.random.default_rng(seed)
    c = rng.random((n, n)) * 10
    if sym:
        c = (c + c.T) / 2
    np.fill_diagonal(c, 0)
    return c


# --- Problem ---------------------------------------------------------------------------

@pytest.mark.parametrize("cost, match", [
    (np.ones((3, 4)), "square"),
    (np.ones(5), "square"),
    (np.zeros((0, 0)), "at least one node"),
    (np.array([[0, np.nan], [1, 0]]), r"\[0, 1\].*finite"),
    (np.array([[0, 1], [np.inf, 0]]), r"\[1, 0\].*finite"),
    (np.array([[0, -1.0], [1, 0]]), r"\[0, 1\].*>= 0"),
    ([["a", "b"], ["c", "d"]], "numeric"),
])
def test_bad_cost_matrix_is_a_clear_error(cost, match):
    with pytest.raises(ProblemError, match=match):
        Problem(cost)


def test_errors_are_value_errors_and_one_line():
    with pytest.raises(ValueError) as info:
        Problem(np.ones((2, 3)))
    assert isinstance(info.value, SolverError)
    assert "\n" not in str(info.value)


def test_diagonal_is_ignored_and_matrix_is_read_only_copy():
    c = square(4)
    c[1, 1] = np.nan
    p = Problem(c)
    assert p.cost[1, 1] == 0
    c[0, 1] = 99.0
    assert p.cost[0, 1] != 99.0
    with pytest.raises(ValueError):
        p.cost[0, 1] = 1.0


@pytest.mark.parametrize("start, match", [(5, "out of range"), (-1, "out of range"),
                                           (1.5, "integer"), (True, "integer")])
def test_bad_start(start, match):
    with pytest.raises(ProblemError, match=match):
        Problem(square(5), start=start)


@pytest.mark.parametrize("features, match", [
    (np.zeros((4, 2)), r"shape \(5, d\)"),
    (np.zeros((5, 1)), r"d >= 2"),
    (np.full((5, 2), np.nan), "finite"),
])
def test_bad_features(features, match):
    with pytest.raises(ProblemError, match=match):
        Problem(square(5), features=features)


def test_problem_properties_and_cost_of():
    c = square(5)
    xy = np.arange(10.0).reshape(5, 2)
    p = Problem(c, closed=False, start=2, features=np.c_[xy, np.zeros(5)])
    assert p.n == 5
    np.testing.assert_array_equal(p.coords, xy)
    order = [2, 0, 1, 3, 4]
    assert p.cost_of(order) == pytest.approx(c[2, 0] + c[0, 1] + c[1, 3] + c[3, 4])
    with pytest.raises(ProblemError, match="fixed start"):
        p.cost_of([0, 2, 1, 3, 4])
    with pytest.raises(ProblemError, match="permutation"):
        p.cost_of([2, 0, 0, 3, 4])


def test_tour_cost_closed_and_open():
    c = square(4)
    assert tour_cost(c, [0, 1, 2, 3]) == pytest.approx(c[0, 1] + c[1, 2] + c[2, 3] + c[3, 0])
    assert tour_cost(c, [3, 1], closed=False) == pytest.approx(c[3, 1])
    assert tour_cost(c, [2]) == 0.0


# --- Result ----------------------------------------------------------------------------

def test_result_gap_and_json():
    r = Result((0, 1, 2), 110.0, Status.TIME_LIMIT, 100.0, 0.5, "exact", {"seed": 0})
    assert r.gap == pytest.approx(0.1)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["status"] == "time_limit" and d["lower_bound"] == 100.0 and d["order"] == [0, 1, 2]
    assert Result((0,), 1.0, Status.FEASIBLE).gap is None
    failed = Result((), float("inf"), Status.FAILED)
    assert failed.to_dict()["cost"] is None and failed.gap is None


# --- registry --------------------------------------------------------------------------

def test_available_lists_every_spec_in_registry_order():
    av = available()
    assert [a.name for a in av] == list(SPECS)
    for a in av:
        assert a.available == (a.missing is None)
        assert a.spec.description and a.spec.scaling
        assert ":" in a.spec.entry_point


def test_every_registered_solver_name():
    expected = {"nearest", "2opt", "oropt", "exact", "ortools", "lkh", "aco", "zigzag", "spiral"}
    assert expected <= set(SPECS)


def test_import_solvers_does_not_import_heavy_backends():
    code = ("import sys, solvers; heavy = [m for m in ('ortools', 'elkai', 'cvxpy', 'highspy',"
            " 'torch', 'htetran_opt', 'trajectories') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_solvers_package_never_imports_the_domain_packages():
    from pathlib import Path

    root = Path(solvers.__file__).parent
    for path in root.rglob("*.py"):
        text = path.read_text()
        assert "import htetran_opt" not in text and "from htetran_opt" not in text, path
        assert "import trajectories" not in text and "from trajectories" not in text, path
        assert "print(" not in text, f"library code prints: {path}"


# --- solve() errors --------------------------------------------------------------------

def test_unknown_solver_lists_known_and_suggests():
    with pytest.raises(UnknownSolverError) as info:
        solve(Problem(square(5)), "nearst")
    msg = str(info.value)
    assert "did you mean 'nearest'" in msg and "oropt" in msg and "exact" in msg


def test_unknown_stage_in_chain():
    with pytest.raises(UnknownSolverError, match="'orop'"):
        solve(Problem(square(5)), "nearest+orop")


def test_option_no_stage_declares_is_an_error_listing_accepted():
    with pytest.raises(OptionError) as info:
        solve(Problem(square(5)), "nearest+oropt", segmnt_max=2)
    assert "segmnt_max" in str(info.value) and "segment_max" in str(info.value)


def test_option_value_checked():
    with pytest.raises(OptionError, match="segment_max"):
        solve(Problem(square(6)), "oropt", segment_max=0)
    with pytest.raises(OptionError, match="time_limit"):
        solve(Problem(square(6)), "nearest", time_limit=-1)
    with pytest.raises(OptionError, match="seed"):
        solve(Problem(square(6)), "nearest", seed=-3)


def test_non_improver_cannot_follow_in_a_chain():
    with pytest.raises(SolverError, match="cannot improve"):
        solve(Problem(square(6)), "oropt+nearest")
    with pytest.raises(SolverError, match="empty stage"):
        solve(Problem(square(6)), "nearest++oropt")


def test_coordinate_solver_without_features_is_an_error():
    with pytest.raises(ProblemError, match="coordinates"):
        solve(Problem(square(6)), "zigzag")


def test_missing_optional_package_names_the_extra(monkeypatch):
    spec = SolverSpec(name="fake", entry_point="solvers.construct:nearest", description="x",
                      scaling="x", requires="no_such_package_xyz", extra="fakeextra")
    monkeypatch.setitem(SPECS, "fake", spec)
    with pytest.raises(MissingDependencyError, match=r"htetran-opt\[fakeextra\]"):
        solve(Problem(square(6)), "fake")
    assert [a for a in available() if a.name == "fake"][0].available is False


def test_problem_type_checked():
    with pytest.raises(ProblemError, match="solvers.Problem"):
        solve(square(5), "nearest")


# --- solve() behaviour -----------------------------------------------------------------

def test_tiny_problems_are_enumerated():
    for n in (1, 2, 3):
        r = solve(Problem(square(n), closed=False), "nearest")
        assert r.status is Status.OPTIMAL and sorted(r.order) == list(range(n))
        assert "enumeration" in r.message


def test_chain_records_effective_options_and_never_worsens():
    p = Problem(square(30, sym=True))
    a = solve(p, "nearest")
    b = solve(p, "nearest+2opt+oropt")
    assert b.cost <= a.cost + 1e-12
    assert b.options["segment_max"] == 3 and b.options["seed"] == 0
    assert b.solver == "nearest+2opt+oropt"
    assert b.status is Status.FEASIBLE and b.lower_bound is None


def test_pipeline_call_shape():
    rng = np.random.default_rng(3)
    w = np.c_[rng.random((20, 2)), rng.integers(0, 5, 20), rng.random(20)]
    r = solve(Problem(square(20), closed=True, features=w), "nearest+oropt", seed=0)
    assert sorted(r.order) == list(range(20)) and r.cost == pytest.approx(
        tour_cost(square(20), r.order))


# --- the closed-form reduction ---------------------------------------------------------

@pytest.mark.parametrize("closed, start", [(True, None), (True, 2), (False, None), (False, 2)])
def test_closed_form_preserves_every_cost(closed, start):
    rng = np.random.default_rng(1)
    p = Problem(square(6), closed=closed, start=start)
    cf = closed_form(p)
    for _ in range(20):
        order = list(rng.permutation(6))
        if start is not None:
            order.remove(start)
            order = [start] + order
        tour = cf.encode(order)
        assert cf.tour_cost(tour) == pytest.approx(p.cost_of(order))
        assert cf.decode(np.roll(tour, 3)) == tuple(order) or closed and start is None
