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
from .sparse import SparseProblem, sparse_closed_form
from .stop import shield, stop_routing_on_interrupt

MAX_INT_COST = 1e7
_MAX_LIMIT_S = 1e7
_GUIDED = ("GUIDED_LOCAL_SEARCH", "SIMULATED_ANNEALING", "TABU_SEARCH", "GENERIC_TABU_SEARCH")


def _search_parameters(first_solution, metaheuristic, time_limit, solution_limit):
    """Routing search parameters: strategy, metaheuristic and the two stopping limits."""
    from ortools.constraint_solver import pywrapcp

    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = first_solution
    params.local_search_metaheuristic = metaheuristic
    if time_limit is not None:  # capped: 1e308 s would overflow the protobuf duration
        params.time_limit.FromMilliseconds(max(1, int(round(min(time_limit, _MAX_LIMIT_S)
                                                                * 1000))))
    if solution_limit is not None:
        params.solution_limit = int(solution_limit)
    return params


def _check_search_options(first_solution, metaheuristic, solution_limit, time_limit):
    """The strategy and metaheuristic enums (the registry has checked the names; this checks
    that this OR-Tools has them and that a metaheuristic has a stopping rule)."""
    from ortools.constraint_solver import routing_enums_pb2

    fss = routing_enums_pb2.FirstSolutionStrategy.Value
    lsm = routing_enums_pb2.LocalSearchMetaheuristic.Value
    for key, name, enum in (("first_solution", first_solution, fss),
                            ("metaheuristic", metaheuristic, lsm)):
        if name not in enum.keys():
            raise OptionError(f"{key}: {name!r} is not in this OR-Tools version")
    if time_limit is None and solution_limit is None and metaheuristic in _GUIDED:
        raise OptionError("ortools: a metaheuristic needs a time_limit or solution_limit")
    return fss, lsm


def ortools(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
            first_solution: str = "PATH_CHEAPEST_ARC",
            metaheuristic: str = "GUIDED_LOCAL_SEARCH",
            solution_limit: int | None = None) -> Outcome:
    """OR-Tools routing (one vehicle) on the closed-tour form of the problem."""
    from ortools.constraint_solver import pywrapcp

    fss, lsm = _check_search_options(first_solution, metaheuristic, solution_limit, time_limit)

    cf = closed_form(problem)
    m = cf.m
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    manager = pywrapcp.RoutingIndexManager(m, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    callback = routing.RegisterTransitMatrix(sc.ints.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    stop_routing_on_interrupt(routing)
    params = _search_parameters(fss.Value(first_solution), lsm.Value(metaheuristic),
                                time_limit, solution_limit)
    if init is not None:
        t = cf.encode(init)
        t = np.roll(t, -int(np.flatnonzero(t == 0)[0]))
        routing.CloseModelWithParameters(params)
        start = routing.ReadAssignmentFromRoutes([[manager.NodeToIndex(int(v)) for v in t[1:]]],
                                                 True)
        with shield():
            solution = routing.SolveFromAssignmentWithParameters(start, params)
    else:
        with shield():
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


def ortools_sparse(problem: SparseProblem, *, init=None, time_limit=None,
                   rng: np.random.Generator, first_solution: str = "PATH_CHEAPEST_ARC",
                   metaheuristic: str = "GUIDED_LOCAL_SEARCH",
                   solution_limit: int | None = None) -> Outcome:
    """OR-Tools routing on a ``SparseProblem``: the candidate lists become the successor domains.

    Each node's ``NextVar`` may take only its candidates, its successor in the start order and
    (open path, free start) the dummy node, so the model holds O(n k) arcs; the transit
    callback reads their integer costs from a table built once (an arc outside the table is
    priced with ``pair_cost`` and cached). The search starts from ``init`` or, when there is
    none, from the sparse ``nearest`` order (``first_solution`` is then not used: a
    first-solution strategy can dead-end in restricted domains). Costs are scaled to integers
    as in the dense solver, against the largest arc cost in the table. With complete lists
    (k = n - 1) it is the dense model and finds the same tours. A Python callback is far slower
    than a transit matrix: at n = 10,000, k = 10, building the model takes about 10 s and a 30 s
    guided local search improved a ``nearest+oropt`` tour by only 0.35 % (peak RSS 266 MB;
    benchmarks/results/sparse.md), so at that size it is a polish after ``nearest+2opt+oropt``
    with a time limit, not a replacement.
    """
    from ortools.constraint_solver import pywrapcp

    fss, lsm = _check_search_options(first_solution, metaheuristic, solution_limit, time_limit)

    note = ""
    if init is None:
        from .sparse_construct import nearest

        init = nearest(problem, rng=rng).order
        note = "started from sparse 'nearest'; "
    cf = sparse_closed_form(problem)
    m = cf.m
    t0 = cf.encode(init)
    t0 = np.roll(t0, -int(np.flatnonzero(t0 == 0)[0]))
    succ0 = np.empty(m, dtype=np.int64)
    succ0[t0] = np.roll(t0, -1)

    # the arc table: candidates (minus empty slots), the start order's arcs, the dummy's arcs
    src = [np.repeat(np.arange(m), cf.nbr.shape[1]), np.arange(m)]
    dst = [cf.nbr.ravel(), succ0]
    if cf.dummy is not None:
        src += [np.full(m - 1, cf.dummy), np.arange(m - 1)]
        dst += [np.arange(m - 1), np.full(m - 1, cf.dummy)]
    src, dst = np.concatenate(src), np.concatenate(dst)
    keep = src != dst
    key = np.unique(src[keep] * m + dst[keep])
    src, dst = key // m, key % m
    cost = cf.pair(src, dst)
    sc = scale_to_int(cost, MAX_INT_COST)
    ints = sc.ints.tolist()
    table = dict(zip(key.tolist(), ints, strict=True))
    scale = sc.scale

    def arc(i: int, j: int) -> int:
        kk = i * m + j
        v = table.get(kk)
        if v is None:
            c = float(cf.pair(np.array([i]), np.array([j]))[0])
            v = int(round(c * scale)) if not sc.exact else int(round(c))
            table[kk] = v
        return v

    manager = pywrapcp.RoutingIndexManager(m, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    end = routing.End(0)
    n2i = [manager.NodeToIndex(v) for v in range(m)]
    i2n = [manager.IndexToNode(i) for i in range(routing.Size())] + [0]

    def transit(i: int, j: int) -> int:
        a, b = i2n[i], i2n[j]
        return 0 if a == b else arc(a, b)

    callback = routing.RegisterTransitCallback(transit)
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    # successor domains: node -> its table arcs (index of node 0 as a successor is the end)
    starts = np.searchsorted(src, np.arange(m + 1))
    restricted = 0
    for v in range(m):
        succ = dst[starts[v]:starts[v + 1]]
        if succ.size >= m - 1:
            continue
        restricted += 1
        routing.NextVar(n2i[v]).SetValues([end if w == 0 else n2i[w] for w in succ.tolist()])
    params = _search_parameters(fss.Value(first_solution), lsm.Value(metaheuristic),
                                time_limit, solution_limit)
    routing.CloseModelWithParameters(params)
    first = routing.ReadAssignmentFromRoutes([[n2i[int(v)] for v in t0[1:]]], True)
    stop_routing_on_interrupt(routing)
    with shield():
        solution = None if first is None else routing.SolveFromAssignmentWithParameters(
            first, params)
    code = routing.status()
    if solution is None:
        return Outcome((), Status.FAILED, message=f"{note}OR-Tools routing status {code}: no "
                                                  f"tour")
    tour = []
    idx = routing.Start(0)
    while not routing.IsEnd(idx):
        tour.append(manager.IndexToNode(idx))
        idx = solution.Value(routing.NextVar(idx))
    tour = np.asarray(tour, dtype=np.int64)
    true = cf.tour_cost(tour)
    scaled = sum(arc(int(a), int(b)) for a, b in zip(tour, np.roll(tour, -1), strict=True)) \
        / (scale if not sc.exact else 1.0)
    limited = metaheuristic in _GUIDED and solution_limit is None
    status = Status.TIME_LIMIT if limited else Status.FEASIBLE
    msg = (f"{note}sparse: {len(key)} arcs, {restricted} of {m} successor domains restricted; "
           f"{metaheuristic}; {sc.describe(m)}; rounding error of this tour "
           f"{scaled - true:+.3g}")
    return Outcome(cf.decode(tour), status, message=msg)
