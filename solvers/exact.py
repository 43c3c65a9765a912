"""Exact (A)TSP: OR-Tools CP-SAT with ``AddCircuit`` (default) or DFJ cuts on HiGHS.

Both work on the closed-tour form of the problem (``solvers.closed_form``), so open paths and
fixed starts are exact too.

CP-SAT takes integer costs: see ``solvers.scaling`` (floats are scaled to at most 1e7 and
rounded, and the reported lower bound is lowered by the worst-case rounding of a tour, so it
stays a valid bound on the true optimum). The parameters are those measured fastest on
structured energy instances (ANCHORS.md): 2 workers, ``default_lp`` replaced by ``max_lp``,
which adds subtour cuts to the LP relaxation (the default LP keeps the weak assignment bound).

The HiGHS back-end solves the assignment MIP, finds the subtours of its solution, adds a DFJ
cut ``sum x[S, S] <= |S| - 1`` for each and re-solves until the solution is one tour. It works
on float costs directly. On a time limit it returns the given order (or nearest neighbour)
with the bound of the last relaxation. On a time limit either back-end's bound is raised to
the assignment bound when that is higher.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from .bounds import assignment_bound
from .closed_form import ClosedForm, closed_form
from .errors import SolverError
from .problem import Problem
from .result import Outcome, Status
from .scaling import scale_to_int
from .stop import shield

log = logging.getLogger(__name__)

MAX_INT_COST = 1e7
# The largest model built (arcs = m (m - 1)); CP-SAT took about 1.2 kB per arc on a
# 1,578-node floor (3 GB), so this is about 0.6 GB.
MAX_ARCS = 500_000
_BYTES_PER_ARC = 1_200


def exact(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
          backend: str = "cpsat", workers: int = 2) -> Outcome:
    """Provably optimal order, or on a time limit the best order with its proven bound.

    The time limit covers the whole call, model building included. A problem whose model
    would not fit in memory (more than ``MAX_ARCS`` arcs) is refused with a ``SolverError``.
    """
    t_start = time.perf_counter()
    deadline = None if time_limit is None else t_start + float(time_limit)
    m = problem.n + (1 if (not problem.closed and problem.start is None) else 0)
    arcs = m * (m - 1)
    if arcs > MAX_ARCS:
        raise SolverError(
            f"solver 'exact': {problem.n} nodes ({arcs:,} arcs) are too many to model: the "
            f"{backend} model would take about {arcs * _BYTES_PER_ARC / 1e9:.1f} GB (limit "
            f"{MAX_ARCS:,} arcs, about {MAX_ARCS * _BYTES_PER_ARC / 1e9:.1f} GB; it proves "
            f"optimality up to ~150 nodes); use 'auto' or 'ils' at this size")
    cf = closed_form(problem)
    if backend == "cpsat":
        return _cpsat(problem, cf, init, deadline, rng, int(workers))
    return _highs(problem, cf, init, deadline)


def _out_of_time(problem: Problem, cf: ClosedForm, init, what: str) -> Outcome:
    """The order to return when the limit ran out before the solver could run."""
    if init is None:
        from .construct import nearest

        init, hint = nearest(problem, rng=np.random.default_rng(0)).order, "nearest neighbour"
    else:
        hint = "the given order"
    return Outcome(tuple(init), Status.TIME_LIMIT, assignment_bound(cf.matrix),
                   f"the time limit ran out {what}; the order is {hint}, the bound the "
                   f"assignment bound")


def _cpsat(problem: Problem, cf: ClosedForm, init, deadline, rng, workers: int) -> Outcome:
    from ortools.sat.python import cp_model

    m = cf.m
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    model = cp_model.CpModel()
    arcs = []
    lits = {}
    for i in range(m):
        if deadline is not None and time.perf_counter() >= deadline:
            return _out_of_time(problem, cf, init, "while building the CP-SAT model")
        for j in range(m):
            if i != j:
                lit = model.NewBoolVar(f"x{i}_{j}")
                lits[i, j] = lit
                arcs.append((i, j, lit))
    model.AddCircuit(arcs)
    keys = list(lits)
    model.Minimize(cp_model.LinearExpr.WeightedSum(
        [lits[k] for k in keys], [int(sc.ints[k]) for k in keys]))
    if init is None:
        from .construct import nearest

        init, hint_name = nearest(problem, rng=rng).order, "nearest neighbour"
    else:
        hint_name = "the given order"
    t = cf.encode(init)
    used = set(zip(t.tolist(), np.roll(t, -1).tolist(), strict=True))
    for key, lit in lits.items():
        model.AddHint(lit, key in used)
    solver = cp_model.CpSolver()
    prm = solver.parameters
    prm.num_workers = workers
    prm.random_seed = int(rng.integers(0, 2**31 - 1))
    if workers > 1:
        prm.ignore_subsolvers.append("default_lp")
        prm.extra_subsolvers.append("max_lp")
    else:
        prm.linearization_level = 2
    time_limit = None
    if deadline is not None:
        time_limit = deadline - time.perf_counter()
        if time_limit <= 0:
            return _out_of_time(problem, cf, init, "while building the CP-SAT model")
        prm.max_time_in_seconds = time_limit
    prm.catch_sigint_signal = False  # an interrupt stops the search through the shield
    with shield(solver.StopSearch):
        code = solver.Solve(model)
    name = solver.StatusName(code)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        if code == cp_model.UNKNOWN and time_limit is not None:
            bound_int = solver.BestObjectiveBound()
            lb = max(0.0, (bound_int - m * 0.5 * (not sc.exact)) / sc.scale,
                     assignment_bound(cf.matrix))
            return Outcome(tuple(init), Status.TIME_LIMIT, lb,
                           f"CP-SAT found no tour within the time limit; the order is its hint "
                           f"({hint_name})")
        return Outcome((), Status.FAILED, message=f"CP-SAT status {name}: no tour found")
    succ = {i: j for (i, j), lit in lits.items() if solver.BooleanValue(lit)}
    tour = [0]
    for _ in range(m - 1):
        tour.append(succ[tour[-1]])
    bound_int = solver.BestObjectiveBound()
    lb = max(0.0, (bound_int - m * 0.5 * (not sc.exact)) / sc.scale)
    status = Status.OPTIMAL if code == cp_model.OPTIMAL else Status.TIME_LIMIT
    if status is Status.TIME_LIMIT:
        lb = max(lb, assignment_bound(cf.matrix))
    msg = f"CP-SAT {name} in {solver.WallTime():.3g} s; {sc.describe(m)}"
    return Outcome(cf.decode(tour), status, lb, msg)


def _subtours(succ: np.ndarray) -> list[list[int]]:
    m = len(succ)
    seen = np.zeros(m, dtype=bool)
    cycles = []
    for s in range(m):
        if seen[s]:
            continue
        cyc = []
        v = s
        while not seen[v]:
            seen[v] = True
            cyc.append(v)
            v = succ[v]
        cycles.append(cyc)
    return cycles


def _highs(problem: Problem, cf: ClosedForm, init, deadline) -> Outcome:
    import highspy

    from ._quiet import silence_stdout

    m = cf.m
    d = cf.matrix
    ii, jj = np.nonzero(~np.eye(m, dtype=bool))
    nv = len(ii)
    with silence_stdout():
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.setOptionValue("mip_abs_gap", 0.0)
    inf = highspy.kHighsInf
    h.addCols(nv, d[ii, jj].astype(float), np.zeros(nv), np.ones(nv), 0,
              np.array([], dtype=np.int32), np.array([], dtype=np.int32), np.array([]))
    h.changeColsIntegrality(nv, np.arange(nv, dtype=np.int32),
                            np.ones(nv, dtype=np.uint8))
    var = np.full((m, m), -1, dtype=np.int64)
    var[ii, jj] = np.arange(nv)
    for v in range(m):
        for idx in (var[v][var[v] >= 0], var[:, v][var[:, v] >= 0]):
            h.addRow(1.0, 1.0, len(idx), idx.astype(np.int32), np.ones(len(idx)))
    lower = None
    cuts = 0
    while True:
        if deadline is not None:
            left = deadline - time.perf_counter()
            if left <= 0:
                break
            h.setOptionValue("time_limit", float(left))
        h.run()
        model_status = h.getModelStatus()
        info = h.getInfo()
        bound = float(info.mip_dual_bound)
        if np.isfinite(bound):
            lower = max(lower or 0.0, bound)
        if model_status != highspy.HighsModelStatus.kOptimal:
            break
        x = np.asarray(h.getSolution().col_value)
        succ = np.empty(m, dtype=np.intp)
        chosen = np.flatnonzero(x > 0.5)
        succ[ii[chosen]] = jj[chosen]
        cycles = _subtours(succ)
        if len(cycles) == 1:
            tour = cycles[0]
            return Outcome(cf.decode(tour), Status.OPTIMAL, lower,
                           f"HiGHS DFJ optimal after {cuts} subtour cut(s)")
        for cyc in cycles:
            s = np.array(cyc)
            idx = var[np.ix_(s, s)].ravel()
            idx = idx[idx >= 0]
            h.addRow(-inf, float(len(cyc) - 1), len(idx), idx.astype(np.int32), np.ones(len(idx)))
            cuts += 1
    if init is None:
        from .construct import nearest

        init = nearest(problem, rng=np.random.default_rng(0)).order
    lower = max(lower or 0.0, assignment_bound(cf.matrix))
    return Outcome(tuple(init), Status.TIME_LIMIT, lower,
                   f"HiGHS DFJ stopped by the time limit after {cuts} subtour cut(s); "
                   "order is the given one (or nearest neighbour)")
