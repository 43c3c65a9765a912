"""LKH-3 through the ``elkai`` package (optional extra ``lkh``; LKH is free for
non-commercial use only).

elkai rounds costs to integers and misbehaves above about 2e7 (worse tours, or a C assertion
that aborts the whole process), so costs are scaled to at most 1e7 first (``solvers.scaling``)
and, by default, LKH runs in a child Python process: an abort there becomes a FAILED result,
never a dead caller. elkai's public API has no seed or time limit; this module passes LKH's
own ``SEED`` and ``TIME_LIMIT`` parameters through elkai's low-level
``_elkai.solve_problem(params, problem)`` (present in elkai 2.0). ``TIME_LIMIT`` is checked
by LKH between trials, so a run can overshoot it a little; the child process is killed 30 s
after the limit.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from .closed_form import closed_form
from .errors import MissingDependencyError, OptionError
from .problem import Problem
from .result import Outcome, Status
from .scaling import scale_to_int

log = logging.getLogger(__name__)

MAX_INT_COST = 1e7
_KILL_GRACE_S = 30.0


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
        runs: int = 10, max_trials: int | None = None, isolate: bool = True) -> Outcome:
    """LKH-3 on the closed-tour form of the problem (symmetric or asymmetric)."""
    for key, val in (("runs", runs), ("max_trials", max_trials)):
        if val is None and key == "max_trials":
            continue
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 1:
            raise OptionError(f"{key}: expected a positive integer, got {val!r}")
    if not isinstance(isolate, bool):
        raise OptionError(f"isolate: expected True or False, got {isolate!r}")
    cf = closed_form(problem)
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    seed = int(rng.integers(1, 2**31 - 1))
    params = f"RUNS = {int(runs)}\nSEED = {seed}\nPROBLEM_FILE = :stdin:\n"
    if max_trials is not None:
        params += f"MAX_TRIALS = {int(max_trials)}\n"
    if time_limit is not None:
        params += f"TIME_LIMIT = {float(time_limit):.3f}\n"
    text = lkh_problem_text(sc.ints, cf.symmetric)
    note = sc.describe(cf.m)
    if not isolate:
        tour = run_lkh(params, text)
    else:
        timeout = None if time_limit is None else float(time_limit) + _KILL_GRACE_S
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
                           message=f"LKH child process killed after {timeout:.0f} s")
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("TOUR ")]
        if proc.returncode != 0 or not lines:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            return Outcome((), Status.FAILED,
                           message=f"LKH child process exited with code {proc.returncode}: "
                                   + " | ".join(tail))
        tour = json.loads(lines[-1][5:])
    if sorted(tour) != list(range(cf.m)):
        return Outcome((), Status.FAILED, message="LKH returned an incomplete tour")
    scaled_cost = int(np.sum(sc.ints[np.asarray(tour), np.roll(np.asarray(tour), -1)]))
    return Outcome(cf.decode(tour), Status.FEASIBLE,
                   message=f"LKH runs={runs} seed={seed}; {note}; "
                           f"scaled tour cost {scaled_cost}")
