"""LKH-3 through the ``elkai`` package (optional extra ``lkh``; LKH is free for
non-commercial use only).

elkai rounds costs to integers and misbehaves above about 2e7 (worse tours, or a C assertion
that aborts the whole process), so costs are scaled to at most 1e7 first (``solvers.scaling``)
and, by default, LKH runs in a child Python process: an abort there becomes a FAILED result,
never a dead caller. elkai's public API has no seed or time limit; this module passes LKH's
own ``SEED`` and time-limit parameters through elkai's low-level
``_elkai.solve_problem(params, problem)`` (present in elkai 2.0).

Parameters by size (m = nodes of the closed form; LKH doubles an asymmetric one): up to
``ASCENT_MAX_N`` nodes LKH's defaults (subgradient ascent for alpha-nearness candidates);
above, ``SUBGRADIENT = NO`` (the ascent alone took ~3 minutes on a 1,578-node floor, while
without it LKH was within 0.4 % of the default in 7.5 s) and ``MAX_TRIALS = 300`` unless
``max_trials`` is given. The time limit covers the whole call: LKH's ``TOTAL_TIME_LIMIT``
(checked between trials, for all runs together) gets the limit less an estimate of the time
to start the child and read the matrix (``_preprocess_estimate``), and the child is only
killed, as a backstop, a grace period after the limit. Sparse problems (regions beyond the
dense limit) go to ``solvers.lkh_parts.lkh_sparse``: a declared decomposition (partition,
LKH per part, stitch, ``ils`` polish), or this dense path when n <= ``part_size``.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .closed_form import closed_form
from .errors import MissingDependencyError
from .problem import Problem
from .result import Outcome, Status
from .scaling import scale_to_int

log = logging.getLogger(__name__)

MAX_INT_COST = 1e7
# above this many closed-form nodes: no subgradient ascent, 300 trials per run by default
ASCENT_MAX_N = 300
_LARGE_TRIALS = 300
# the longest time limit passed on (seconds; 1e308 overflows the child-process timeout)
_MAX_LIMIT_S = 1e6


def _preprocess_estimate(m: int) -> float:
    """Seconds to start the child, write and parse the matrix and build candidates (measured:
    ~1.2 s for a 1,000-node ATSP without the ascent on this kind of machine)."""
    return 0.3 + 1e-6 * m * m


def _kill_grace(limit: float) -> float:
    return min(30.0, 2.0 + 0.25 * limit)


def lkh_problem_text(ints: np.ndarray, symmetric: bool) -> str:
    """The TSPLIB text LKH reads (FULL_MATRIX of integer costs)."""
    m = ints.shape[0]
    head = (f"TYPE : {'TSP' if symmetric else 'ATSP'}\nDIMENSION : {m}\n"
            "EDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n")
    body = "\n".join(" ".join(map(str, row)) for row in ints.tolist())
    return head + body + "\nEOF\n"


def run_lkh(params: str, problem_text: str) -> list[int]:
    """Call LKH in this process (0-based tour). Can abort the process on bad input."""
    from elkai import _elkai

    if not hasattr(_elkai, "solve_problem"):
        raise MissingDependencyError(
            "solver 'lkh' needs elkai >= 2.0 (with _elkai.solve_problem); upgrade elkai")
    from ._quiet import silence_stdout

    with silence_stdout():
        tour = _elkai.solve_problem(params, problem_text)
    return [int(v) - 1 for v in tour]


def lkh(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
        runs: int = 10, max_trials: int | None = None, isolate: bool = True,
        part_size: int = 1000, polish: bool = True) -> Outcome:
    """LKH-3 on the closed-tour form of the problem (symmetric or asymmetric); ``part_size``
    and ``polish`` are for sparse problems only (``solvers.lkh_parts``) and unused here."""
    t_start = time.perf_counter()
    cf = closed_form(problem)
    m = cf.m
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    seed = int(rng.integers(1, 2**31 - 1))
    params = f"RUNS = {int(runs)}\nSEED = {seed}\nPROBLEM_FILE = :stdin:\n"
    large = m > ASCENT_MAX_N
    if large:
        params += "SUBGRADIENT = NO\n"
        if max_trials is None:
            max_trials = _LARGE_TRIALS
    if max_trials is not None:
        params += f"MAX_TRIALS = {int(max_trials)}\n"
    text = lkh_problem_text(sc.ints, cf.symmetric)
    limit = None if time_limit is None else min(float(time_limit), _MAX_LIMIT_S)
    if limit is not None:  # what is left once the matrix text is written, less LKH's reading
        used = time.perf_counter() - t_start
        search = max(0.01, 0.8 * limit - used - _preprocess_estimate(m))
        params += f"TOTAL_TIME_LIMIT = {search:.3f}\nTIME_LIMIT = {search:.3f}\n"
    note = (f"{sc.describe(m)}; {'no subgradient ascent, ' if large else ''}"
            f"MAX_TRIALS {max_trials if max_trials is not None else 'LKH default'}")
    if not isolate:
        tour = run_lkh(params, text)
    else:
        timeout = None
        if limit is not None:
            timeout = max(0.1, limit - (time.perf_counter() - t_start)) + _kill_grace(limit)
        root = str(Path(__file__).resolve().parent.parent)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "solvers._lkh_child"],
                input=json.dumps({"params": params, "problem": text}),
                capture_output=True, text=True, timeout=timeout, check=False, env=env)
        except subprocess.TimeoutExpired:
            return Outcome((), Status.FAILED,
                           message=f"LKH was stopped after {time.perf_counter() - t_start:.0f} "
                                   f"s, past its {limit:g} s time limit on {m} nodes (reading "
                                   f"the matrix and building candidates took too long); give "
                                   f"it more time")
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("TOUR ")]
        if proc.returncode != 0 or not lines:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            return Outcome((), Status.FAILED,
                           message=f"LKH child process exited with code {proc.returncode}: "
                                   + " | ".join(tail))
        tour = json.loads(lines[-1][5:])
    if not tour and limit is not None:
        return Outcome((), Status.FAILED,
                       message=f"LKH's preprocessing on {m} nodes outlasted the {limit:g} s "
                               f"time limit (no tour); give it more time")
    if sorted(tour) != list(range(cf.m)):
        return Outcome((), Status.FAILED, message="LKH returned an incomplete tour")
    scaled_cost = int(np.sum(sc.ints[np.asarray(tour), np.roll(np.asarray(tour), -1)]))
    return Outcome(cf.decode(tour), Status.FEASIBLE,
                   message=f"LKH runs={runs} seed={seed}; {note}; "
                           f"scaled tour cost {scaled_cost}")
