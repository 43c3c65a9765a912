"""One reduction used by every matrix solver: any problem -> a closed tour on a matrix.

Solvers that only know closed (A)TSP tours work on ``closed_form(problem).matrix`` and decode
the tour back. The reductions are exact (costs are preserved tour for tour):

* closed tour, any start: the matrix itself; the decoded order is rotated to begin at
  ``start`` (or at node 0 when no start is fixed, so the output is canonical).
* open path, fixed start s: the column of s is set to 0, so the arc back into s is free and
  a closed tour through all n nodes costs exactly the path that begins at s.
* open path, free start: one dummy node (index n) with 0-cost arcs to and from every node;
  cutting the tour at the dummy gives the path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .problem import Problem


@dataclass(frozen=True, eq=False)
class ClosedForm:
    """A closed-tour matrix equivalent to a problem, with the encoding both ways.

    matrix: m x m costs with a zero diagonal (m = n, or n + 1 with a dummy node).
    dummy: index of the dummy node (n) or None.
    anchor: the node the decoded order starts from (start, or 0), None with a dummy.
    """

    matrix: np.ndarray
    n: int
    dummy: int | None
    anchor: int | None

    @property
    def m(self) -> int:
        return int(self.matrix.shape[0])

    @property
    def symmetric(self) -> bool:
        return bool(np.array_equal(self.matrix, self.matrix.T))

    def encode(self, order: Sequence[int]) -> np.ndarray:
        """A problem order (a permutation of 0..n-1) as a closed tour on the matrix."""
        seq = np.asarray(order, dtype=np.intp)
        if self.dummy is not None:
            return np.concatenate([[self.dummy], seq]).astype(np.intp)
        return seq.copy()

    def decode(self, tour: Sequence[int]) -> tuple[int, ...]:
        """A closed tour on the matrix (any rotation) as a problem order."""
        t = np.asarray(tour, dtype=np.intp)
        first = self.dummy if self.dummy is not None else self.anchor
        k = int(np.flatnonzero(t == first)[0])
        t = np.roll(t, -k)
        if self.dummy is not None:
            t = t[1:]
        return tuple(int(v) for v in t)

    def tour_cost(self, tour: np.ndarray) -> float:
        t = np.asarray(tour, dtype=np.intp)
        return float(np.sum(self.matrix[t, np.roll(t, -1)]))


def closed_form(problem: Problem) -> ClosedForm:
    """The closed-tour form of ``problem`` (see the module docstring)."""
    c = np.array(problem.cost, dtype=float)
    n = problem.n
    if problem.closed:
        return ClosedForm(c, n, None, problem.start if problem.start is not None else 0)
    if problem.start is not None:
        c[:, problem.start] = 0.0
        return ClosedForm(c, n, None, problem.start)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = c
    return ClosedForm(m, n, n, None)
