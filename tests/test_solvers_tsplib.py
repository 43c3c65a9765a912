"""TSPLIB reader (hand-made files in tests/data), the tsp CLI, and lower bounds."""

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from solvers import Problem, Status, TSPLIBError, solve
from solvers.bounds import assignment_bound, lower_bound, one_tree_bound, subtour_lp_bound
from solvers.tsplib import coord_distances, load_tsplib, parse_tsplib, read_tour, read_tsplib

DATA = Path(__file__).parent / "data"
FIVE = np.array([[0, 2, 9, 10, 7], [2, 0, 6, 4, 3], [9, 6, 0, 8, 5], [10, 4, 8, 0, 6],
                 [7, 3, 5, 6, 0]], dtype=float)


def brute(p):
    return min(p.cost_of((0,) + q) for q in itertools.permutations(range(1, p.n)))


@pytest.mark.parametrize("fmt", ["full", "upper_row", "lower_diag_row", "upper_diag_row"])
def test_explicit_formats_give_the_same_matrix(fmt):
    p = load_tsplib(DATA / f"tsp_explicit_{fmt}.tsp")
    np.testing.assert_array_equal(p.cost, FIVE)


def test_euc_2d_rounds_to_nearest_integer():
    p = load_tsplib(DATA / "tsp_euc6.tsp")
    assert p.cost[0, 1] == 5 and p.cost[0, 2] == 6 and p.cost[1, 3] == 8
    assert p.cost[0, 4] == 2  # 1.5 -> nint 2
    assert p.cost[1, 4] == 4  # sqrt(18.25) = 4.27 -> 4
    np.testing.assert_array_equal(p.coords[1], [3, 4])
    tour = read_tour(DATA / "tsp_euc6.opt.tour")
    assert p.cost_of(tour) == brute(p) == 23


def test_ceil_2d_and_att():
    c = load_tsplib(DATA / "tsp_ceil4.tsp").cost
    assert c[0, 1] == 2 and c[1, 2] == 5 and c[0, 2] == 6
    a = load_tsplib(DATA / "tsp_att4.tsp").cost
    assert a[0, 1] == 4 and a[0, 2] == 10 and a[0, 3] == 7


def _geo_reference(a, b):
    """TSPLIB95 GEO distance written out in plain math, for an independent check."""
    def rad(v):
        deg = int(v)
        return 3.141592 * (deg + 5.0 * (v - deg) / 3.0) / 180.0
    lat1, lon1, lat2, lon2 = rad(a[0]), rad(a[1]), rad(b[0]), rad(b[1])
    q1, q2, q3 = math.cos(lon1 - lon2), math.cos(lat1 - lat2), math.cos(lat1 + lat2)
    return int(6378.388 * math.acos(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)) + 1.0)


def test_geo_matches_the_reference_formula_and_the_published_optimum():
    inst = read_tsplib(DATA / "tsp_ulysses16.tsp")
    xy = inst.problem.features
    for i, j in [(0, 1), (3, 10), (8, 15)]:
        assert inst.problem.cost[i, j] == _geo_reference(xy[i], xy[j])
    assert inst.edge_weight_type == "GEO" and inst.dimension == 16
    r = solve(inst.problem, "exact")
    assert r.status is Status.OPTIMAL and r.cost == 6859  # TSPLIB95's proven optimum


def test_atsp_files():
    p = load_tsplib(DATA / "atsp_hand7.atsp")
    assert not p.is_symmetric
    assert solve(p, "exact").cost == 7
    assert solve(p, "nearest+2opt+oropt").cost == 7
    br17 = load_tsplib(DATA / "atsp_br17.atsp")
    assert solve(br17, "exact").cost == 39  # TSPLIB95's proven optimum


def test_coord_distances_of_other_metrics():
    xy = np.array([[0.0, 0.0], [3.0, 4.0]])
    assert coord_distances(xy, "MAN_2D")[0, 1] == 7
    assert coord_distances(xy, "MAX_2D")[0, 1] == 4


GOOD_HEAD = "NAME: t\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n"


@pytest.mark.parametrize("text, match", [
    (GOOD_HEAD + "1 0 0\n2 1 x\n3 2 2\nEOF\n", r"bad\.tsp:7: expected a number, got 'x'"),
    (GOOD_HEAD + "1 0 0\n2 1 1\n9 2 2\n", r"bad\.tsp:8: node id 9 out of range"),
    (GOOD_HEAD + "1 0 0\n2 1 1\n2 2 2\n", r"bad\.tsp:8: node id 2 given twice"),
    (GOOD_HEAD + "1 0 0\n2 1 1\n", r"coordinates missing for node\(s\) 3"),
    (GOOD_HEAD + "1 0 0 0\n", r"bad\.tsp:6: expected a node id and 2 coordinates"),
    (GOOD_HEAD.replace("EUC_2D", "XRAY1"), r"EDGE_WEIGHT_TYPE XRAY1 unsupported"),
    (GOOD_HEAD.replace("TSP\n", "CVRP\n", 1), r"TYPE is CVRP"),
    (GOOD_HEAD.replace("DIMENSION: 3", "DIMENSION: three"), r"DIMENSION 'three'"),
    ("NAME: t\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: "
     "UPPER_ROW\nEDGE_WEIGHT_SECTION\n1 2\n", r"bad\.tsp:7: EDGE_WEIGHT_SECTION has 2 values"),
    ("NAME: t\nTYPE: TSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: "
     "FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1\n2 0\n", r"not symmetric"),
    ("NAME: t\nTYPE: TSP\nBOGUS: 3\n", r"bad\.tsp:3: unknown specification keyword 'BOGUS'"),
    ("hello world\n", r"bad\.tsp:1: unexpected line"),
])
def test_bad_files_name_file_and_line(tmp_path, text, match):
    f = tmp_path / "bad.tsp"
    f.write_text(text)
    with pytest.raises(TSPLIBError, match=match):
        read_tsplib(f)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(TSPLIBError, match="cannot read"):
        read_tsplib(tmp_path / "nope.tsp")


def test_tour_file_checks():
    with pytest.raises(TSPLIBError, match="visit each"):
        parse_tsplib("TYPE: TOUR\nDIMENSION: 3\nTOUR_SECTION\n1 2 2\n-1\n", "t.tour")
    assert parse_tsplib("TYPE: TOUR\nDIMENSION: 3\nTOUR_SECTION\n3 1 2 -1\n") == (2, 0, 1)


# --- CLI ---------------------------------------------------------------------------------

def _cli(argv):
    import argparse

    from htetran_opt.cli import tsp as cli_tsp

    parser = argparse.ArgumentParser()
    cli_tsp.add_parser(parser.add_subparsers(dest="command"))
    return cli_tsp.run(parser.parse_args(["tsp", *argv]))


def test_cli_json(capsys):
    assert _cli([str(DATA / "tsp_euc6.tsp"), "--solver", "exact", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"cost", "order", "status", "lower_bound", "wall_time_s"} <= set(out)
    assert out["cost"] == 23 and out["status"] == "optimal" and out["lower_bound"] <= 23
    assert sorted(out["order"]) == list(range(6))


def test_cli_json_heuristic_has_null_bound_and_options(capsys):
    assert _cli([str(DATA / "atsp_hand7.atsp"), "--solver", "nearest+oropt", "--option",
                 "segment_max=2", "--seed", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["lower_bound"] is None and out["cost"] == 7


def test_cli_errors_are_one_line_exit_2(capsys):
    assert _cli([str(DATA / "tsp_euc6.tsp"), "--solver", "nearst"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean 'nearest'" in err
    assert _cli(["/no/such/file.tsp"]) == 2


def test_cli_text_output(capsys):
    assert _cli([str(DATA / "tsp_explicit_full.tsp"), "--solver", "exact", "--open"]) == 0
    out = capsys.readouterr().out
    assert "status       optimal" in out and "cost" in out


# --- lower bounds ------------------------------------------------------------------------

def _rand(n, seed, sym):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2))
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    return d if sym else d * (1 + 0.5 * rng.random((n, n)))


@pytest.mark.parametrize("sym", [True, False])
def test_bounds_are_below_the_optimum_and_ordered(sym):
    p = Problem(_rand(25, 2, sym))
    opt = solve(p, "exact").cost
    a = assignment_bound(p.cost)
    lp = subtour_lp_bound(p.cost)
    assert a <= lp + 1e-7 and lp <= opt + 1e-7
    assert lp >= 0.97 * opt
    if sym:
        ot = one_tree_bound(p.cost)
        assert ot <= opt + 1e-7 and ot >= 0.95 * opt


def test_lower_bound_handles_open_paths_and_picks_methods():
    p = Problem(_rand(20, 3, False), closed=False, start=4)
    opt = solve(p, "exact").cost
    lb, method = lower_bound(p)
    assert method == "lp" and lb <= opt + 1e-7
    big = Problem(_rand(160, 4, True))
    lb2, method2 = lower_bound(big)
    assert method2 == "1tree" and lb2 <= solve(big, "nearest+2opt+oropt").cost
    with pytest.raises(Exception, match="method"):
        lower_bound(p, "simplex")


def test_integer_bounds_round_up():
    p = load_tsplib(DATA / "tsp_euc6.tsp")
    lb = subtour_lp_bound(p.cost)
    assert lb == int(lb) and lb <= 23
