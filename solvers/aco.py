"""Ant colony optimisation (the paper's evolutionary baseline): an elitist Ant System,
vectorised over the ants, on directed pheromone (asymmetric costs are native).

Each iteration every ant builds a closed tour on the closed-tour form of the problem, choosing
the next node j from i with probability proportional to ``tau[i, j]**alpha * eta[i, j]**beta``
with ``eta = 1 / (cost / mean_cost + 1e-3)``. Then pheromone evaporates by ``rho`` and each
ant deposits ``1 / L`` (L its tour length in mean-cost units) on its arcs, and the best tour so
far deposits ``elite`` times that. Ants start at random nodes, except with a dummy node (open
path, free start) or a fixed start of an open path, where they all start there so that the
zero-cost arcs back into it are only used to close the tour. Every draw comes from the one
seeded generator: the same seed gives the same tour (unless the time limit cuts the run).
Given an order to improve, it is the initial best tour.
"""

from __future__ import annotations

import time

import numpy as np

from .closed_form import closed_form
from .problem import Problem
from .result import Outcome, Status


def aco(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
        ants: int = 20, iterations: int = 100, alpha: float = 1.0, beta: float = 3.0,
        rho: float = 0.1, elite: float = 5.0) -> Outcome:
    """Elitist Ant System (see the module docstring for the rule and the parameters; their
    ranges are checked by the registry)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    cf = closed_form(problem)
    m = cf.m
    d = cf.matrix
    off = ~np.eye(m, dtype=bool)
    mean = float(d[off].mean()) if m > 1 else 1.0
    dn = d / (mean if mean > 0 else 1.0)
    eta_b = (1.0 / (dn + 1e-3)) ** beta
    eta_b[~off] = 0.0

    fixed = cf.dummy if cf.dummy is not None else (
        cf.anchor if not problem.closed else None)
    best_tour, best_len = None, np.inf
    if init is not None:
        best_tour = cf.encode(init)
        best_len = float(np.sum(dn[best_tour, np.roll(best_tour, -1)]))
    ref_len = best_len if np.isfinite(best_len) else m
    tau = np.full((m, m), 1.0 / ref_len)
    rows = np.arange(ants)
    done = 0
    timed_out = False
    for _ in range(int(iterations)):
        if deadline is not None and time.perf_counter() >= deadline:
            timed_out = True
            break
        weight = tau ** alpha * eta_b if alpha != 1.0 else tau * eta_b
        tours = np.empty((ants, m), dtype=np.intp)
        cur = (np.full(ants, fixed, dtype=np.intp) if fixed is not None
               else rng.integers(0, m, size=ants))
        tours[:, 0] = cur
        visited = np.zeros((ants, m), dtype=bool)
        visited[rows, cur] = True
        for step in range(1, m):
            w = np.where(visited, 0.0, weight[cur])
            cs = np.cumsum(w, axis=1)
            total = cs[:, -1]
            r = rng.random(ants) * total
            nxt = np.argmax(cs > r[:, None], axis=1)
            stuck = total <= 0.0
            if stuck.any():
                nxt[stuck] = np.argmax(~visited[stuck], axis=1)
            visited[rows, nxt] = True
            tours[:, step] = nxt
            cur = nxt
        succ = np.roll(tours, -1, axis=1)
        lengths = dn[tours, succ].sum(axis=1)
        k = int(np.argmin(lengths))
        if lengths[k] < best_len:
            best_len, best_tour = float(lengths[k]), tours[k].copy()
        tau *= 1.0 - rho
        np.add.at(tau, (tours.ravel(), succ.ravel()),
                  np.repeat(1.0 / np.maximum(lengths, 1e-12), m))
        if elite > 0:
            tau[best_tour, np.roll(best_tour, -1)] += elite / max(best_len, 1e-12)
        done += 1
    if best_tour is None:
        return Outcome((), Status.FAILED, message="time limit reached before the first iteration")
    status = Status.TIME_LIMIT if timed_out else Status.FEASIBLE
    return Outcome(cf.decode(best_tour), status,
                   message=f"{done} iteration(s) x {ants} ants")
