"""Nearest neighbour on a ``SparseProblem``: greedy over the candidate lists, O(n k) a start.

From the current node the cheapest unvisited candidate is taken (ties to the lowest index;
the same rule as the dense ``nearest``, so with complete lists, k = n - 1, both build the same
tours). When every candidate of the current node is already visited the fallback finds the
nearest unvisited node another way:

* with ``features`` (x, y): a KD-tree over the unvisited nodes (rebuilt each time half of its
  nodes have been visited) gives the ``_FALLBACK_POOL`` nearest unvisited nodes in the plane,
  and the cheapest of them by ``pair_cost`` is taken;
* without features: every unvisited node is priced with ``pair_cost`` (O(n) per fallback).
"""

from __future__ import annotations

import numpy as np

from .construct import start_nodes
from .result import Outcome
from .sparse import SparseProblem

# Work budget (start nodes x n steps) for the default number of starts.
_BUDGET = 100_000
# Unvisited nodes nearest in the plane that the fallback prices with pair_cost.
_FALLBACK_POOL = 8


def nearest(problem: SparseProblem, *, init=None, time_limit=None, rng: np.random.Generator,
            starts: int | None = None) -> Outcome:
    """Greedy nearest neighbour over the candidate lists, best of several start nodes.

    Start nodes are chosen as in the dense ``nearest`` (node 0 or the fixed start, plus
    ``rng`` draws; an open path with a fixed start tries only that start), but the default
    count is what fits ``starts * n <= 1e5`` (all nodes up to n = 316, 10 at n = 10,000).
    """
    n = problem.n
    cands = start_nodes(problem, _n_starts(n, starts), rng)
    walker = _Walker(problem)
    best_order, best_cost, fallbacks = None, np.inf, 0
    for s in cands:
        order, cost, fb = walker.walk(int(s))
        if cost < best_cost:
            best_order, best_cost, fallbacks = order, cost, fb
    order = np.asarray(best_order, dtype=np.int64)
    if problem.closed:
        anchor = problem.start if problem.start is not None else 0
        order = np.roll(order, -int(np.flatnonzero(order == anchor)[0]))
    return Outcome(tuple(int(v) for v in order),
                   message=f"best of {len(cands)} start node(s); {fallbacks} step(s) of the "
                           f"best left the candidate lists")


def _n_starts(n: int, starts: int | None) -> int:
    """How many start nodes to try (``starts`` is checked by the registry)."""
    if starts is None:
        return int(min(n, max(1, _BUDGET // n)))
    return int(min(n, starts))


class _Walker:
    """Greedy walks over sorted candidate lists (pure Python inner loop, lists of ints)."""

    def __init__(self, problem: SparseProblem) -> None:
        self.p = problem
        n = problem.n
        nb = np.array(problem.neighbours)
        nc = np.array(problem.neighbour_cost)
        empty = nb < 0
        nb[empty] = np.broadcast_to(np.arange(n)[:, None], nb.shape)[empty]  # self: visited
        key = np.lexsort((nb, nc), axis=1) if nb.shape[1] else np.zeros((n, 0), dtype=int)
        self.nb = np.take_along_axis(nb, key, axis=1).tolist()
        self.nc = np.take_along_axis(nc, key, axis=1).tolist()
        self.coords = problem.coords

    def walk(self, start: int) -> tuple[list[int], float, int]:
        p = self.p
        n = p.n
        visited = bytearray(n)
        visited[start] = 1
        order = [start]
        total = 0.0
        fallbacks = 0
        u = start
        nb, nc = self.nb, self.nc
        finder = _Unvisited(self.coords, visited) if n > 1 else None
        for _ in range(n - 1):
            row = nb[u]
            nxt = -1
            for j, v in enumerate(row):
                if not visited[v]:
                    nxt, c = v, nc[u][j]
                    break
            if nxt < 0:
                fallbacks += 1
                nxt, c = finder.nearest(u, p)
            visited[nxt] = 1
            finder.mark(nxt)
            order.append(nxt)
            total += c
            u = nxt
        if p.closed and n > 1:
            total += float(p.arc_costs(np.array([u]), np.array([start]))[0])
        return order, total, fallbacks


class _Unvisited:
    """Nearest unvisited node for the fallback step (KD-tree over coords, else a scan)."""

    def __init__(self, coords: np.ndarray | None, visited: bytearray) -> None:
        self.coords = coords
        self.vis = np.frombuffer(visited, dtype=np.uint8)  # a live view of ``visited``
        self.left = len(visited) - int(self.vis.sum())
        self.tree = None
        self.ids: np.ndarray | None = None

    def mark(self, v: int) -> None:
        self.left -= 1

    def nearest(self, u: int, p: SparseProblem) -> tuple[int, float]:
        vis = self.vis
        if self.coords is None:
            cand = np.flatnonzero(vis == 0)
        else:
            if self.tree is None or self.left * 2 <= len(self.ids):
                from scipy.spatial import cKDTree

                self.ids = np.flatnonzero(vis == 0)
                self.tree = cKDTree(self.coords[self.ids])
            size = len(self.ids)
            q = 4 * _FALLBACK_POOL
            while True:
                q = min(q, size)
                _, idx = self.tree.query(self.coords[u], k=q)
                cand = self.ids[np.atleast_1d(idx)]
                cand = cand[vis[cand] == 0][:_FALLBACK_POOL]
                if cand.size or q == size:
                    break
                q *= 4
        costs = p.arc_costs(np.full(cand.size, u), cand)
        best = np.flatnonzero(costs == costs.min())
        j = best[np.argmin(cand[best])]
        return int(cand[j]), float(costs[j])
