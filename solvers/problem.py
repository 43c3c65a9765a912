"""The problem every solver receives: a square cost matrix plus optional node features."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ProblemError


def check_closed_start(closed, start, n: int) -> tuple[bool, int | None]:
    """Validate a problem's ``closed`` flag and fixed ``start`` for ``n`` nodes."""
    if not isinstance(closed, (bool, np.bool_)):
        raise ProblemError(f"closed: expected True or False, got {closed!r}")
    if start is not None:
        if isinstance(start, (bool, np.bool_)) or not isinstance(start, (int, np.integer)):
            raise ProblemError(f"start: expected an integer node index or None, got {start!r}")
        if not 0 <= int(start) < n:
            raise ProblemError(f"start: node {start} is out of range 0..{n - 1}")
        start = int(start)
    return bool(closed), start


def tour_cost(cost: np.ndarray, order: Sequence[int], closed: bool = True) -> float:
    """Cost of visiting ``order`` under ``cost`` (arc ``i -> j`` costs ``cost[i, j]``).

    A closed tour adds the arc from the last node back to the first (the paper's Eq. 5); an
    open path does not. ``order`` is not checked to be a permutation here (see
    ``Problem.cost_of``).
    """
    idx = np.asarray(order, dtype=np.intp)
    if idx.size <= 1:
        return 0.0
    c = np.asarray(cost, dtype=float)
    total = float(np.sum(c[idx[:-1], idx[1:]]))
    if closed:
        total += float(c[idx[-1], idx[0]])
    return total


@dataclass(frozen=True, eq=False)
class Problem:
    """A (possibly asymmetric) travelling-salesman problem over ``n`` nodes.

    cost: n x n costs, ``cost[i, j]`` for the arc i -> j; finite and >= 0 off the diagonal.
        The diagonal is ignored (stored as 0). The stored copy is read-only float64.
    closed: True for a closed tour (the paper's Eq. 5), False for an open Hamiltonian path.
    start: the fixed first node, or None for any.
    features: optional n x d node features, d >= 2; columns 0 and 1 are x and y in metres
        (for robot tiles column 2 is the shape index 0..4 and column 3 the heading in rad).
    name: a label carried into results and logs.
    """

    cost: np.ndarray
    closed: bool = True
    start: int | None = None
    features: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if np.iscomplexobj(self.cost):
            raise ProblemError("cost: expected real costs, got a complex matrix")
        try:
            c = np.array(self.cost, dtype=float, copy=True)
        except (TypeError, ValueError) as exc:
            raise ProblemError(f"cost: expected a numeric square matrix ({exc})") from None
        if c.ndim != 2 or c.shape[0] != c.shape[1]:
            raise ProblemError(f"cost: expected a square n x n matrix, got shape {c.shape}")
        n = c.shape[0]
        if n < 1:
            raise ProblemError("cost: expected at least one node, got an empty matrix")
        np.fill_diagonal(c, 0.0)
        bad = ~np.isfinite(c)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ProblemError(
                f"cost: entry [{i}, {j}] is {c[i, j]}; off-diagonal costs must be finite"
            )
        neg = c < 0
        if neg.any():
            i, j = np.argwhere(neg)[0]
            raise ProblemError(
                f"cost: entry [{i}, {j}] is {c[i, j]}; off-diagonal costs must be >= 0"
            )
        c.setflags(write=False)
        object.__setattr__(self, "cost", c)

        closed, start = check_closed_start(self.closed, self.start, n)
        object.__setattr__(self, "closed", closed)
        object.__setattr__(self, "start", start)

        if self.features is not None:
            if np.iscomplexobj(self.features):
                raise ProblemError("features: expected real numbers, got complex ones")
            try:
                f = np.array(self.features, dtype=float, copy=True)
            except (TypeError, ValueError) as exc:
                raise ProblemError(f"features: expected a numeric n x d array ({exc})") from None
            if f.ndim != 2 or f.shape[0] != n or f.shape[1] < 2:
                raise ProblemError(
                    f"features: expected shape ({n}, d) with d >= 2, got {f.shape}"
                )
            if not np.isfinite(f).all():
                i, j = np.argwhere(~np.isfinite(f))[0]
                raise ProblemError(f"features: entry [{i}, {j}] is {f[i, j]}; must be finite")
            f.setflags(write=False)
            object.__setattr__(self, "features", f)
        if not isinstance(self.name, str):
            raise ProblemError(f"name: expected a string, got {self.name!r}")

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.cost.shape[0])

    @property
    def coords(self) -> np.ndarray | None:
        """The x, y columns of ``features`` in metres, or None when there are no features."""
        return None if self.features is None else self.features[:, :2]

    @property
    def is_symmetric(self) -> bool:
        """True when ``cost`` equals its transpose exactly."""
        return bool(np.array_equal(self.cost, self.cost.T))

    def check_order(self, order: Sequence[int]) -> tuple[int, ...]:
        """Return ``order`` as a tuple after checking it visits every node once from ``start``."""
        try:
            seq = tuple(int(v) for v in order)
        except (TypeError, ValueError):
            raise ProblemError(
                f"order: expected a sequence of node indices, got {order!r}") from None
        n = self.n
        if len(seq) != n or sorted(seq) != list(range(n)):
            raise ProblemError(
                f"order: expected a permutation of 0..{n - 1} ({n} nodes), got {len(seq)} "
                f"entries covering {len(set(seq) & set(range(n)))} distinct nodes"
            )
        if self.start is not None and seq[0] != self.start:
            raise ProblemError(
                f"order: must begin at the fixed start {self.start}, begins at {seq[0]}")
        return seq

    def cost_of(self, order: Sequence[int]) -> float:
        """Cost of a complete order (a permutation of all nodes), closed or open as the problem."""
        return tour_cost(self.cost, self.check_order(order), self.closed)
