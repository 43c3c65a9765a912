"""OR-Tools routing: a first-solution strategy, then a local-search metaheuristic
(guided local search by default) until the time limit.

Arc costs in OR-Tools routing are integers: float costs are scaled to at most 1e7 and rounded
(``solvers.scaling``); the message reports the scale and the difference between the tour's
rounded cost (divided back by the scale) and its true cost. Guided local search never stops
by itself, so this solver always runs to its time limit (default 5 s) unless
``solution_limit`` stops it sooner. The search is deterministic for a given amount of work,
so the seed is not used; with a wall-clock limit, runs on a loaded machine can differ.
"""

from __future__ import annotations

import numpy as np

from .closed_form import closed_form
from .errors import OptionError
from .problem import Problem
from .result import Outcome, Status
from .scaling import scale_to_int

MAX_INT_COST = 1e7
_GUIDED = ("GUIDED_LOCAL_SEARCH", "SIMULATED_ANNEALING", "TABU_SEARCH", "GENERIC_TABU_SEARCH")


def ortools(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
            first_solution: str = "PATH_CHEAPEST_ARC",
            metaheuristic: str = "GUIDED_LOCAL_SEARCH",
            solution_limit: int | None = None) -> Outcome:
    """OR-Tools routing (one vehicle) on the closed-tour form of the problem."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    fss = routing_enums_pb2.FirstSolutionStrategy.Value
    lsm = routing_enums_pb2.LocalSearchMetaheuristic.Value
    if first_solution not in fss.keys():
        raise OptionError(f"first_solution: unknown strategy {first_solution!r}; known: "
                          f"{', '.join(k for k in fss.keys() if k != 'UNSET')}")
    if metaheuristic not in lsm.keys():
        raise OptionError(f"metaheuristic: unknown {metaheuristic!r}; known: "
                          f"{', '.join(k for k in lsm.keys() if k != 'UNSET')}")
    if solution_limit is not None and (
            isinstance(solution_limit, bool) or not isinstance(solution_limit, (int, np.integer))
            or solution_limit < 1):
        raise OptionError(f"solution_limit: expected a positive integer or None, "
                          f"got {solution_limit!r}")
    if time_limit is None and solution_limit is None and metaheuristic in _GUIDED:
        raise OptionError("ortools: a metaheuristic needs a time_limit or solution_limit")

    cf = closed_form(problem)
    m = cf.m
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    manager = pywrapcp.RoutingIndexManager(m, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    callback = routing.RegisterTransitMatrix(sc.ints.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = fss.Value(first_solution)
    params.local_search_metaheuristic = lsm.Value(metaheuristic)
    if time_limit is not None:
        params.time_limit.FromMilliseconds(max(1, int(round(time_limit * 1000))))
    if solution_limit is not None:
        params.solution_limit = int(solution_limit)
    if init is not None:
        t = cf.encode(init)
        t = np.roll(t, -int(np.flatnonzero(t == 0)[0]))
        routing.CloseModelWithParameters(params)
        start = routing.ReadAssignmentFromRoutes([[manager.NodeToIndex(int(v)) for v in t[1:]]],
                                                 True)
        solution = routing.SolveFromAssignmentWithParameters(start, params)
    else:
        solution = routing.SolveWithParameters(params)
    code = routing.status()
    if solution is None:
        return Outcome((), Status.FAILED, message=f"OR-Tools routing status {code}: no tour")
    tour = []
    idx = routing.Start(0)
    while not routing.IsEnd(idx):
        tour.append(manager.IndexToNode(idx))
        idx = solution.Value(routing.NextVar(idx))
    tour = np.asarray(tour, dtype=np.intp)
    scaled = float(np.sum(sc.ints[tour, np.roll(tour, -1)])) / sc.scale
    true = cf.tour_cost(tour)
    limited = metaheuristic in _GUIDED and solution_limit is None
    status = Status.TIME_LIMIT if limited else Status.FEASIBLE
    msg = (f"{first_solution} + {metaheuristic}; {sc.describe(m)}; rounding error of this "
           f"tour {scaled - true:+.3g} ({(scaled - true) / true if true else 0.0:+.2e} relative)")
    return Outcome(cf.decode(tour), status, message=msg)
