"""``solve``: the one entry point, for single solvers and chains like ``"nearest+oropt"``."""

from __future__ import annotations

import difflib
import itertools
import logging
import math
import time
from typing import Any

import numpy as np

from .errors import OptionError, ProblemError, SolverError, SolverFailedError
from .problem import Problem
from .registry import SPECS, SolverSpec, get_spec
from .result import Outcome, Result, Status
from .sparse import SparseProblem

log = logging.getLogger(__name__)

# Relative tolerance under which a cost equal to a proven lower bound counts as optimal.
OPTIMALITY_RTOL = 1e-9


def parse_chain(name: str) -> list[SolverSpec]:
    """The specs of a chain ``"a+b+c"``: the first must construct, the rest must improve."""
    if not isinstance(name, str) or not name.strip():
        raise SolverError(
            f"solver name: expected a non-empty string like 'nearest+oropt', got {name!r}")
    parts = [p.strip() for p in name.split("+")]
    if any(not p for p in parts):
        raise SolverError(f"solver name '{name}': empty stage in the chain")
    specs = [get_spec(p) for p in parts]
    if not specs[0].can_construct:
        raise SolverError(f"solver '{specs[0].name}' cannot start a chain (it only improves)")
    for spec in specs[1:]:
        if not spec.can_improve:
            improvers = ", ".join(s for s in _improver_names())
            raise SolverError(
                f"solver '{spec.name}' cannot improve a given order, so it can only come first "
                f"in a chain; improvers: {improvers}"
            )
    return specs


def _improver_names() -> list[str]:
    return [s.name for s in SPECS.values() if s.can_improve]


def check(name: str, *, time_limit: float | None = None, seed: int = 0,
          **options: Any) -> dict[str, Any]:
    """Check a solver or chain and its options before any long work; returns the effective
    options (defaults filled in, values normalised) plus ``seed`` and ``time_limit``.

    Raises ``UnknownSolverError`` for an unknown name (with a suggestion), ``SolverError`` for
    a chain whose stages cannot follow each other, ``OptionError`` for an option no stage
    declares (with "did you mean") or a value outside what the registry declares for it
    (``Option.kind``, range, choices), and for a bad ``time_limit`` or ``seed``.
    ``solve`` runs exactly this check.
    """
    specs = parse_chain(name)
    return _effective(specs, options, time_limit, seed)


def _effective(specs: list[SolverSpec], options: dict[str, Any], time_limit,
               seed) -> dict[str, Any]:
    _check_options(specs, options)
    out: dict[str, Any] = {}
    for spec in specs:  # every stage that declares an option checks the value against its own
        for opt in spec.options:
            value = (opt.check(options[opt.name], f"solver '{spec.name}'")
                     if opt.name in options else opt.default)
            out.setdefault(opt.name, value)
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(
                time_limit, (int, float, np.integer, np.floating)) or not (
                time_limit > 0 and math.isfinite(time_limit)):
            raise OptionError(
                f"time_limit: expected a positive number of seconds or None, got {time_limit!r}")
        time_limit = float(time_limit)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError(f"seed: expected a non-negative integer, got {seed!r}")
    out["seed"] = int(seed)
    out["time_limit"] = time_limit
    return out


def solve(
    problem: Problem | SparseProblem,
    name: str,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    init: Any = None,
    **options: Any,
) -> Result:
    """Solve ``problem`` with the solver or chain ``name`` and return a ``Result``.

    name: a registered solver (see ``available()``) or a chain ``"a+b+..."`` where the first
        stage constructs an order and every later stage improves the previous stage's order.
    time_limit: seconds per stage for the stages that honour one (None: each solver's
        default, see ``SolverSpec.default_time_limit``); a chain of k such stages may take up
        to k times as long.
    seed: builds the one ``np.random.Generator`` every stage draws from; the same seed gives
        the same result (solvers stopped by a wall-clock limit excepted).
    options: passed to every stage that declares them; an option no stage declares is an error.
    init: an order to start from (every node once); the first stage must then be an improver.

    problem: a dense ``Problem``, or a ``SparseProblem`` (candidate lists + pair costs) for
        the solvers whose spec ``accepts_sparse`` (``registry.sparse_names()``); a sparse
        problem is never densified behind the caller's back (``SparseProblem.to_dense``).

    Options are checked once, here, against the registry (``check``). A stage that ends
    without a tour raises ``SolverFailedError`` (one line: the solver and why); ``solve``
    never returns a result without an order.

    The cost in the result is always recomputed from ``problem.cost`` (a sparse problem's
    ``pair_cost``). Problems with n <= 3
    nodes have so few orders that they are solved by enumeration (status OPTIMAL, said in the
    message), whatever the solver.
    """
    if not isinstance(problem, (Problem, SparseProblem)):
        raise ProblemError(f"problem: expected a solvers.Problem or SparseProblem, got "
                           f"{type(problem).__name__}")
    sparse = isinstance(problem, SparseProblem)
    specs = parse_chain(name)
    effective = _effective(specs, options, time_limit, seed)
    time_limit = effective["time_limit"]
    if sparse:
        dense_only = [s.name for s in specs if not s.accepts_sparse]
        if dense_only:
            from .registry import sparse_names

            raise SolverError(
                f"solver(s) {', '.join(dense_only)} need a dense cost matrix and cannot take a "
                f"SparseProblem; sparse-capable solvers: {', '.join(sparse_names())} (or "
                f"SparseProblem.to_dense() for small n)")
    for spec in specs:
        if spec.needs_coords and problem.features is None:
            raise ProblemError(
                f"solver '{spec.name}' needs node coordinates: build the Problem with "
                f"features (n x d, columns 0 and 1 = x, y in metres)"
            )
    loaded = [(spec, spec.load(sparse=sparse)) for spec in specs]

    t0 = time.perf_counter()
    if problem.n <= 3:
        order, cost = _enumerate(problem)
        return Result(order, cost, Status.OPTIMAL, cost, time.perf_counter() - t0, name,
                      effective, f"n = {problem.n}: solved by enumeration")

    rng = np.random.default_rng(int(seed))
    order: tuple[int, ...] | None = None
    if init is not None:
        if not specs[0].can_improve:
            raise SolverError(f"solver '{specs[0].name}' cannot start from a given order (init)")
        order = problem.check_order(init)
    cost = math.inf
    lower: float | None = None
    proven_cost: float | None = None
    stopped = False
    messages: list[str] = []
    steps: list[dict[str, Any]] = []
    for spec, fn in loaded:
        stage_opts = {o.name: effective[o.name] for o in spec.options}
        limit = time_limit if time_limit is not None else spec.default_time_limit
        log.debug("solve %s: stage %s, options %s, time limit %s", problem.name, spec.name,
                  stage_opts, limit)
        t_stage = time.perf_counter()
        out: Outcome = fn(problem, init=order, time_limit=limit, rng=rng, **stage_opts)
        if out.message:
            messages.append(f"{spec.name}: {out.message}" if len(specs) > 1 else out.message)
        if out.status is Status.FAILED:
            why = out.message or "no reason given"
            raise SolverFailedError(f"solver '{spec.name}' ended without a tour: {why}")
        try:
            order = problem.check_order(out.order)
        except ProblemError as exc:
            raise SolverError(f"solver '{spec.name}' returned an invalid order: {exc}") from None
        cost = problem.cost_of(order)
        if out.steps:
            steps.extend(out.steps)
        else:
            steps.append({"solver": spec.name, "status": out.status.value, "cost": cost,
                          "lower_bound": out.lower_bound,
                          "wall_time_s": time.perf_counter() - t_stage,
                          "message": out.message})
        if out.lower_bound is not None:
            lower = out.lower_bound if lower is None else max(lower, out.lower_bound)
        if out.status is Status.OPTIMAL:
            proven_cost = cost
        if out.status is Status.TIME_LIMIT:
            stopped = True
    wall = time.perf_counter() - t0

    assert order is not None
    if lower is not None and lower > cost * (1 + OPTIMALITY_RTOL) + 1e-12:
        raise SolverError(
            f"internal: lower bound {lower} exceeds the cost {cost} of a valid order"
        )
    tol = OPTIMALITY_RTOL * max(1.0, abs(cost))
    if proven_cost is not None and cost <= proven_cost + tol:
        status = Status.OPTIMAL
        lower = cost if lower is None else lower
    elif lower is not None and cost - lower <= tol:
        status = Status.OPTIMAL
    elif stopped:
        status = Status.TIME_LIMIT
    else:
        status = Status.FEASIBLE
    return Result(order, cost, status, lower, wall, name, effective, "; ".join(messages),
                  tuple(steps))


def _check_options(specs: list[SolverSpec], options: dict[str, Any]) -> None:
    declared = {o.name for spec in specs for o in spec.options}
    unknown = sorted(set(options) - declared)
    if unknown:
        chain = "+".join(s.name for s in specs)
        accepted = ", ".join(sorted(declared)) or "none"
        close = difflib.get_close_matches(unknown[0], sorted(declared), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise OptionError(
            f"option(s) {', '.join(unknown)} not accepted by '{chain}'{hint}; accepted: "
            f"{accepted}"
        )


def _enumerate(problem: Problem) -> tuple[tuple[int, ...], float]:
    nodes = range(problem.n)
    best: tuple[tuple[int, ...], float] | None = None
    for perm in itertools.permutations(nodes):
        if problem.start is not None and perm[0] != problem.start:
            continue
        c = problem.cost_of(perm)
        if best is None or c < best[1]:
            best = (perm, c)
    assert best is not None
    return best
