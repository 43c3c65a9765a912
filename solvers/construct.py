"""Nearest-neighbour construction, vectorised over several start nodes at once."""

from __future__ import annotations

import numpy as np

from .problem import Problem
from .result import Outcome

# Work budget (start nodes x n^2 matrix reads) for the default number of starts.
_BUDGET = 1e8


def nearest(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
            starts: int | None = None) -> Outcome:
    """Greedy nearest neighbour from several start nodes; keeps the cheapest result.

    For an open path with a fixed start only that start is tried (the path must begin
    there). Otherwise ``starts`` nodes are tried: all of them while ``starts * n^2 <= 1e8``
    (n <= 464), else as many as fit that budget; the set always holds node 0 (or the fixed
    start) and the rest are drawn by ``rng``. For a closed tour the best tour is rotated to
    the fixed start. Ties between equally near nodes go to the lowest index.
    """
    c = problem.cost
    n = problem.n
    cands = start_nodes(problem, _n_starts(n, starts), rng)
    paths, costs = nearest_paths(c, cands, closed=problem.closed)
    best = int(np.argmin(costs))
    order = paths[best]
    if problem.closed:
        anchor = problem.start if problem.start is not None else 0
        order = np.roll(order, -int(np.flatnonzero(order == anchor)[0]))
    return Outcome(tuple(int(v) for v in order),
                   message=f"best of {len(cands)} start node(s)")


def start_nodes(problem, k: int, rng: np.random.Generator) -> np.ndarray:
    """The start nodes to try: only the fixed start of an open path; else node 0 (or the
    fixed start) and k - 1 others drawn by ``rng`` (all nodes when k >= n)."""
    n = problem.n
    if not problem.closed and problem.start is not None:
        return np.array([problem.start])
    if k >= n:
        return np.arange(n)
    first = problem.start if problem.start is not None else 0
    others = np.delete(np.arange(n), first)
    return np.concatenate([[first], rng.choice(others, size=k - 1, replace=False)])


def _n_starts(n: int, starts: int | None) -> int:
    """How many start nodes to try (``starts`` is checked by the registry)."""
    if starts is None:
        return int(min(n, max(1, _BUDGET // (n * n))))
    return int(min(n, starts))


def nearest_paths(cost: np.ndarray, starts: np.ndarray,
                  closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Nearest-neighbour orders from each start at once: (k x n orders, k costs)."""
    n = cost.shape[0]
    k = len(starts)
    rows = np.arange(k)
    visited = np.zeros((k, n), dtype=bool)
    paths = np.empty((k, n), dtype=np.intp)
    total = np.zeros(k)
    cur = np.asarray(starts, dtype=np.intp)
    paths[:, 0] = cur
    visited[rows, cur] = True
    for step in range(1, n):
        row = cost[cur]
        row = np.where(visited, np.inf, row)
        nxt = np.argmin(row, axis=1)
        total += row[rows, nxt]
        visited[rows, nxt] = True
        paths[:, step] = nxt
        cur = nxt
    if closed:
        total += cost[cur, paths[:, 0]]
    return paths, total
