"""benchmarks/bench_time_bound.py: its CP-SAT bounds against brute force, a bound that holds
when the solver stops early or fails, and the searched moves it plans."""

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import bench_time_bound as tb  # noqa: E402

import solvers  # noqa: E402
from htetran_opt.errors import HtetranError  # noqa: E402


def _with_passes(arc, tour, triples, saving):
    """A closed tour's price as LB1 prices it: its arcs less ``saving`` per pass it drives."""
    nxt = tour[1:] + tour[:1]
    drives = set(zip(tour, nxt, nxt[1:] + nxt[:1], strict=True))
    return sum(arc[a, b] for a, b in zip(tour, nxt, strict=True)) - saving * len(
        drives & set(triples))


def _brute(arc, triples, saving):
    n = len(arc)
    return min(_with_passes(arc, [0, *rest], triples, saving)
               for rest in itertools.permutations(range(1, n)))


def _instance(n=7, seed=0):
    rng = np.random.default_rng(seed)
    arc = rng.uniform(1.0, 5.0, (n, n))
    triples = {(0, 1, 2), (1, 2, 3), (4, 5, 6), (6, 0, 3), (2, 1, 0)}
    return arc, triples


def test_stop_bound_is_the_optimum_with_passes():
    arc, triples = _instance()
    value, status = tb.stop_bound(arc, triples, 0.7, 20.0, list(range(len(arc))))
    want = _brute(arc, triples, 0.7)
    assert status == "optimal"
    assert want - len(arc) / tb.SCALE - 1e-9 <= value <= want + 1e-9  # rounded to 1e-4 s


def test_stop_bound_keeps_the_proven_bound_when_cp_sat_stops_early():
    arc, triples = _instance()
    value, status = tb.stop_bound(arc, triples, 0.7, 1e-9, list(range(len(arc))))
    # stopped by the time limit before any tour (UNKNOWN) or with the hinted one only
    # (FEASIBLE: how far CP-SAT gets in 1e-9 s is its own affair): a bound, not an error
    assert status in ("unknown", "feasible")
    assert 0.0 <= value <= _brute(arc, triples, 0.7) + 1e-9


def test_gtsp_bound_is_the_best_choice_of_one_configuration_per_tile():
    rng = np.random.default_rng(3)
    owner = np.array([0, 0, 1, 1, 2, 3, 3])
    price = rng.uniform(1.0, 5.0, (7, 7))
    triples = np.array([[0, 2, 4], [2, 4, 5], [1, 3, 6], [5, 0, 2]])
    value, status = tb.gtsp_bound(price, owner, triples, 0.5, 20.0)
    want = min(_with_passes(price, [pick[0], *(pick[t] for t in rest)],
                            [tuple(t) for t in triples.tolist()], 0.5)
               for pick in itertools.product([0, 1], [2, 3], [4], [5, 6])
               for rest in itertools.permutations(range(1, 4)))
    assert status == "optimal"
    assert want - 7 / tb.SCALE - 1e-9 <= value <= want + 1e-9


def test_tsp_bound_of_a_failed_exact_solver_is_zero_and_says_why(monkeypatch):
    def fail(*args, **kwargs):
        raise solvers.SolverFailedError("solver 'exact' ended without a tour: CP-SAT status X")

    low = _instance(5)[0]
    value, status = tb.tsp_bound(low, 10.0)
    assert status == "optimal" and value == pytest.approx(_brute(low, set(), 0.0))
    monkeypatch.setattr(tb.solvers, "solve", fail)
    value, status = tb.tsp_bound(low, 10.0)
    assert value == 0.0
    assert status.startswith("exact failed, bound 0") and "CP-SAT status X" in status


def test_plan_searched_plans_only_pairs_of_two_tiles_within_the_radius(monkeypatch):
    import htetran_opt.planning.move_costs as mc

    asked = []

    class Pricer:
        def __init__(self, graph, alt, nodes):
            pass

        def plan(self, i, j, direct=True):
            asked.append((i, j))
            if (i, j) == (3, 0):
                raise HtetranError("no path")
            return (i, j)

    monkeypatch.setattr(mc, "MovePricer", Pricer)
    monkeypatch.setattr(tb, "searched_units", lambda mv, graph, pricing: (10.0 + mv[0], 0.5, 2))
    owner = np.array([0, 0, 1, 2])
    search = np.ones((4, 4), dtype=bool)
    search[1, 2] = False  # a direct move: not planned
    dist = np.ones((4, 4))
    dist[0, 3] = dist[3, 1] = 5.0  # too far
    t, own, joins = tb.plan_searched(None, None, owner, None, search, dist, 2.0, None)
    want = sorted((i, j) for i in range(4) for j in range(4)
                  if owner[i] != owner[j] and search[i, j] and dist[i, j] <= 2.0)
    assert sorted(asked) == want and (0, 1) not in asked and (1, 0) not in asked
    assert np.isnan(t[0, 1]) and np.isnan(t[1, 0]) and np.isnan(t[0, 3]) and np.isnan(t[1, 2])
    assert t[3, 0] == np.inf  # the search found nothing: no plan makes the move
    assert t[2, 3] == 12.0 and own[2, 3] == 0.5 and joins[2, 3] == 2
