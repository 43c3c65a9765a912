"""``auto``: the default solver, a declared portfolio within one time budget.

The steps, in order, each recorded in ``Result.steps`` (and so in ``Result.to_dict()``) with
its status, cost, bound, time and message; the result's message says the same in one line:

0. ``ils.warm()``: numba loads the compiled kernels, once per process (0.3-1 s; on a
   machine's first run, or after the kernels changed, it compiles them: 20-30 s of CPU). It
   is recorded as the step ``numba start-up`` with its time, and the budget starts after it:
   the budget is the search's, so the first run on a machine is as good as the next ones.
   A call therefore takes up to its budget plus this start-up, in the first call of a
   process only (its ``wall_time_s`` includes it). Counted in the budget instead, a
   machine's first run (20-30 s of compiling against the 10 s default) would search nothing,
   and a result cut by the budget would depend on numba's disk cache. ``warm`` compiles every
   kernel signature the steps below use (dense and sparse, open and closed: tested), so no
   compiling is left inside the budget.
1. ``ils`` (the compiled iterated local search) from nearest neighbour, or from the given
   order: ``KICKS_PER_NODE`` x m kicks, so the same seed gives the same tour, but never past
   its share of the budget (all of it, less a reserve for step 3 or, without step 3, 2 %
   (at most 1 s) for pricing the final tour, when ``exact`` is not tried; a quarter, at most
   2 s, when it is). A sparse problem stops here.
2. When the closed-tour form has at most ``exact_max_n`` nodes and at least ``EXACT_MIN_S`` of
   the budget is left: ``exact`` (CP-SAT) for the rest of the budget, with the ILS tour as
   its hint. Proven optimal: done, gap 0. Stopped by the budget: its proven bound is kept,
   and the better of its order and the ILS order. A failure of this step is recorded and
   the ILS tour stands.
3. Otherwise, when it fits the time left: a lower bound (``solvers.bounds``: the assignment
   bound, or Held-Karp's 1-tree on symmetric costs), so the result still carries a gap.

Nothing else runs: no solver is swapped in silently, and the optional LKH (non-commercial
licence) is never used by ``auto``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .closed_form import closed_form
from .errors import SolverError
from .problem import Problem
from .result import Outcome, Status
from .sparse import SparseProblem

# the ILS kick budget of step 1, per node of the closed form
KICKS_PER_NODE = 50
# step 2 is skipped when less than this is left (CP-SAT's import and model take longer)
EXACT_MIN_S = 0.5
# the bound of step 3 only up to this many nodes (the assignment bound is O(m^3))
BOUND_MAX_N = 2_500


def final_reserve(budget: float) -> float:
    """Seconds kept back from a time budget of ``budget`` seconds for pricing and decoding the
    final tour (on a sparse problem O(m) ``pair_cost`` calls): 2 % of it, at most 1 s. Shared
    by ``auto`` and ``lkh_parts``."""
    return min(0.02 * budget, 1.0)


def _step(problem, solver: str, out: Outcome | None, t0: float, *, message: str = "",
          lower=None, failed: bool = False, status: str = "feasible") -> dict[str, Any]:
    cost = None
    status = Status.FAILED.value if failed else (out.status.value if out else status)
    if out is not None and out.order:
        cost = problem.cost_of(out.order)
    return {"solver": solver, "status": status, "cost": cost,
            "lower_bound": lower if lower is not None else (out.lower_bound if out else None),
            "wall_time_s": time.perf_counter() - t0,
            "message": message or (out.message if out else "")}


def auto(problem: Problem | SparseProblem, *, init=None, time_limit=None,
         rng: np.random.Generator, exact_max_n: int = 100,
         kicks: int | None = None) -> Outcome:
    """The portfolio of the module docstring within ``time_limit`` seconds."""
    from .ils import ils, ils_sparse, warm

    steps: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    took = warm()  # numba's start-up, once per process, before the budget starts
    if took > 0:
        steps.append(_step(problem, "numba start-up", None, t0, status="done",
                           message=f"ILS kernels loaded (or compiled) in {took:.2f} s, "
                                   f"before the budget"))
    t_start = time.perf_counter()
    budget = float(time_limit) if time_limit is not None else 10.0
    deadline = t_start + budget
    sparse = isinstance(problem, SparseProblem)
    m = problem.n + (1 if (not problem.closed and problem.start is None) else 0)
    try_exact = not sparse and m <= exact_max_n
    want_bound = not sparse and not try_exact and m <= BOUND_MAX_N
    k = kicks if kicks is not None else KICKS_PER_NODE * m
    if try_exact:
        share = min(0.25 * budget, 2.0)
    elif want_bound:
        share = 0.85 * budget
    else:  # less a reserve for pricing and decoding the final tour (a sparse one: O(m) calls)
        share = budget - final_reserve(budget)
    t0 = time.perf_counter()
    run = ils_sparse if sparse else ils
    out = run(problem, init=init, time_limit=max(share - (t0 - t_start), 1e-3), rng=rng,
              kicks=k)
    steps.append(_step(problem, "ils", out, t0))
    best_order = out.order
    best_cost = problem.cost_of(best_order)
    lower = None
    bound_note = ""
    proven = False
    stopped = out.status is Status.TIME_LIMIT
    if try_exact:
        from .exact import exact

        t0 = time.perf_counter()
        left = deadline - t0
        if left < EXACT_MIN_S:
            steps.append(_step(problem, "exact", None, t0, failed=True,
                               message=f"skipped: {max(left, 0):.2g} s left in the budget, "
                                       f"under {EXACT_MIN_S:g} s"))
        else:
            try:
                ex = exact(problem, init=best_order, time_limit=left, rng=rng)
            except SolverError as exc:
                steps.append(_step(problem, "exact", None, t0, failed=True, message=str(exc)))
            else:
                steps.append(_step(problem, "exact", ex, t0))
                if ex.status is not Status.FAILED:
                    if ex.lower_bound is not None:
                        lower = ex.lower_bound
                        bound_note = "exact (CP-SAT)"
                    c = problem.cost_of(ex.order)
                    if c <= best_cost:
                        best_order, best_cost = ex.order, c
                    proven = ex.status is Status.OPTIMAL
                    stopped = stopped or ex.status is Status.TIME_LIMIT
    elif want_bound:
        t0 = time.perf_counter()
        cf = closed_form(problem)
        method = "1tree" if cf.symmetric else "assignment"
        left = deadline - t0
        # the assignment bound cannot be stopped: run it only when its O(m^3) time fits
        need = 0.05 if method == "1tree" else 0.05 + 1e-10 * cf.m ** 3
        if left > need:
            from .bounds import assignment_bound, one_tree_bound

            if method == "1tree":
                lb = one_tree_bound(cf.matrix, upper=best_cost, time_limit=left)
            else:
                lb = assignment_bound(cf.matrix)
            lower, bound_note = lb, f"{method} bound"
            steps.append(_step(problem, f"bound:{method}", None, t0, lower=lb,
                               message=f"{method} lower bound {lb:.6g}"))
        else:
            steps.append(_step(problem, f"bound:{method}", None, t0, failed=True,
                               message="skipped: no time left in the budget"))
    if proven:
        status = Status.OPTIMAL
    else:
        status = Status.TIME_LIMIT if stopped else Status.FEASIBLE
    ran = " -> ".join(f"{s['solver']} {s['status']}" for s in steps)
    if proven:
        tail = f"proven optimal by exact (bound {lower:.6g})"
    elif lower is not None and lower > 0:
        gap = max(0.0, (best_cost - lower) / lower)
        tail = f"best bound {lower:.6g} ({bound_note}), gap {100 * gap:.3g} %"
    else:
        tail = "no lower bound (sparse problem or no time left)" if lower is None else (
            f"best bound {lower:.6g} ({bound_note})")
    msg = f"auto portfolio: {ran}; cost {best_cost:.6g}; {tail}"
    return Outcome(tuple(best_order), status, lower, msg, tuple(steps))
