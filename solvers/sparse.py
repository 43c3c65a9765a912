"""Sparse problems: candidate neighbour lists plus a vectorised pair-cost function.

A dense n x n float64 matrix is 800 MB at n = 10,000; a ``SparseProblem`` holds only k
candidate successors per node (O(n k) memory) and a function that prices any arc on demand.
The solvers that accept sparse problems (``SolverSpec.accepts_sparse``; ``nearest``,
``2opt``, ``oropt``, ``ortools``) draw their moves from the lists and price every arc of a
tour, and every arc a move would create, with ``pair_cost``: reported costs are exact for
the problem ``pair_cost`` defines, whatever the lists hold.

``sparse_closed_form`` is the sparse counterpart of ``solvers.closed_form``: the same exact
reductions (open path with a fixed start: arcs into the start are free; open path with a free
start: one dummy node n joined to every node by 0-cost arcs), done by wrapping ``pair_cost``
instead of editing a matrix.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ProblemError
from .problem import Problem, check_closed_start

PairCost = Callable[[np.ndarray, np.ndarray], np.ndarray]

# Rows of the lists whose costs are checked against pair_cost when a problem is built.
_CHECK_ROWS = 256
# to_dense refuses above this many nodes (n^2 float64 = 8 n^2 bytes: 200 MB at 5,000).
DENSE_MAX_N = 5_000


@dataclass(frozen=True, eq=False)
class SparseProblem:
    """A (possibly asymmetric) TSP over ``n`` nodes given by candidate lists and a cost function.

    neighbours: (n, k) int, the candidate successors of each node (row i: nodes j for which
        the arc i -> j is worth trying); -1 marks an empty slot, for nodes with fewer than k
        candidates. No self-loops; indices in 0..n-1. Rows need not be sorted; duplicates are
        harmless. Stored as a read-only int64 copy.
    neighbour_cost: (n, k) float, ``neighbour_cost[i, j]`` = cost of the arc
        i -> neighbours[i, j]; finite and >= 0 (ignored, stored as inf, in empty slots). Must
        agree with ``pair_cost`` (up to 256 rows are checked when the problem is built).
    pair_cost: ``pair_cost(src, dst) -> costs``, vectorised: 1-d int arrays of equal length
        in, a float array of that length out (the cost of each arc src[i] -> dst[i], finite
        and >= 0 for src != dst). It prices tours and every arc a move creates outside the
        lists, so it must be cheap per pair; it is never asked for src == dst.
    closed, start, features, name: as in ``solvers.Problem`` (features: n x d, columns 0 and
        1 = x, y; the sparse ``nearest`` uses them to find the nearest unvisited node when a
        node's candidates are all visited).
    """

    neighbours: np.ndarray
    neighbour_cost: np.ndarray
    pair_cost: PairCost
    closed: bool = True
    start: int | None = None
    features: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        try:
            raw = np.array(self.neighbours, copy=True)
        except (TypeError, ValueError) as exc:
            raise ProblemError(f"neighbours: expected an (n, k) integer array ({exc})") from None
        if raw.ndim != 2:
            raise ProblemError(f"neighbours: expected an (n, k) integer array, got shape "
                               f"{raw.shape}")
        if raw.size and not (np.issubdtype(raw.dtype, np.integer)
                             or (np.issubdtype(raw.dtype, np.floating)
                                 and np.array_equal(raw, np.rint(raw)))):
            raise ProblemError(f"neighbours: expected integer node indices, got dtype "
                               f"{raw.dtype}")
        nb = raw.astype(np.int64)
        n, k = nb.shape
        if n < 1:
            raise ProblemError("neighbours: expected at least one node, got 0 rows")
        bad = (nb < -1) | (nb >= n)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ProblemError(f"neighbours: entry [{i}, {j}] is {nb[i, j]}; expected a node "
                               f"in 0..{n - 1} or -1 for an empty slot")
        loops = nb == np.arange(n)[:, None]
        if loops.any():
            i, j = np.argwhere(loops)[0]
            raise ProblemError(f"neighbours: entry [{i}, {j}] is node {i} itself; candidate "
                               f"lists must not hold self-loops")
        if np.iscomplexobj(self.neighbour_cost):
            raise ProblemError("neighbour_cost: expected real costs, got complex ones")
        try:
            c = np.array(self.neighbour_cost, dtype=float, copy=True)
        except (TypeError, ValueError) as exc:
            raise ProblemError(f"neighbour_cost: expected an (n, k) numeric array ({exc})") \
                from None
        if c.shape != nb.shape:
            raise ProblemError(f"neighbour_cost: expected shape {nb.shape} like neighbours, "
                               f"got {c.shape}")
        empty = nb < 0
        c[empty] = np.inf
        bad = ~empty & ~np.isfinite(c)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ProblemError(f"neighbour_cost: entry [{i}, {j}] is {c[i, j]}; costs must be "
                               f"finite")
        neg = ~empty & (c < 0)
        if neg.any():
            i, j = np.argwhere(neg)[0]
            raise ProblemError(f"neighbour_cost: entry [{i}, {j}] is {c[i, j]}; costs must be "
                               f">= 0")
        nb.setflags(write=False)
        c.setflags(write=False)
        object.__setattr__(self, "neighbours", nb)
        object.__setattr__(self, "neighbour_cost", c)
        if not callable(self.pair_cost):
            raise ProblemError(f"pair_cost: expected a callable pair_cost(src, dst) -> costs, "
                               f"got {type(self.pair_cost).__name__}")

        closed, start = check_closed_start(self.closed, self.start, n)
        object.__setattr__(self, "closed", closed)
        object.__setattr__(self, "start", start)
        if not isinstance(self.name, str):
            raise ProblemError(f"name: expected a string, got {self.name!r}")
        if self.features is not None:
            f = _check_features(self.features, n)
            object.__setattr__(self, "features", f)
        self._check_pair_cost()

    def _check_pair_cost(self) -> None:
        n, k = self.neighbours.shape
        rows = np.arange(n) if n <= _CHECK_ROWS else np.linspace(
            0, n - 1, _CHECK_ROWS).astype(np.int64)
        nb = self.neighbours[rows]
        ok = nb >= 0
        src = np.broadcast_to(rows[:, None], nb.shape)[ok]
        dst = nb[ok]
        if src.size == 0:  # no candidates at all: probe one arc so a broken callable shows
            if n < 2:
                return
            self.arc_costs(np.array([0]), np.array([1]))
            return
        got = self.arc_costs(src, dst)
        want = self.neighbour_cost[rows][ok]
        off = ~np.isclose(got, want, rtol=1e-9, atol=1e-12)
        if off.any():
            e = int(np.flatnonzero(off)[0])
            raise ProblemError(
                f"neighbour_cost: arc {src[e]} -> {dst[e]} costs {want[e]} in the lists but "
                f"{got[e]} by pair_cost; they must agree")

    # --- pricing ------------------------------------------------------------------------

    def arc_costs(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """``pair_cost(src, dst)`` as a checked float array (shape, finite, >= 0)."""
        s = np.asarray(src, dtype=np.int64).ravel()
        d = np.asarray(dst, dtype=np.int64).ravel()
        if s.size == 0:
            return np.zeros(0)
        try:
            raw = self.pair_cost(s, d)
            if np.iscomplexobj(raw):
                raise ProblemError("pair_cost: returned complex costs; expected real ones")
            out = np.asarray(raw, dtype=float)
        except ProblemError:
            raise
        except Exception as exc:  # a user callable: say which input broke it
            raise ProblemError(f"pair_cost: raised {type(exc).__name__}: {exc}") from None
        if out.shape != s.shape:
            raise ProblemError(f"pair_cost: returned shape {out.shape} for {s.size} pairs; "
                               f"expected ({s.size},)")
        bad = ~np.isfinite(out) | (out < 0)
        if bad.any():
            e = int(np.flatnonzero(bad)[0])
            raise ProblemError(f"pair_cost: arc {s[e]} -> {d[e]} costs {out[e]}; costs must "
                               f"be finite and >= 0")
        return out

    # --- the Problem-like interface -------------------------------------------------------

    @property
    def n(self) -> int:
        return int(self.neighbours.shape[0])

    @property
    def k(self) -> int:
        """Slots per candidate list."""
        return int(self.neighbours.shape[1])

    @property
    def coords(self) -> np.ndarray | None:
        return None if self.features is None else self.features[:, :2]

    def check_order(self, order: Sequence[int]) -> tuple[int, ...]:
        """``order`` as a tuple after checking it visits every node once from ``start``."""
        return check_permutation(order, self.n, self.start)

    def cost_of(self, order: Sequence[int]) -> float:
        """Cost of a complete order under ``pair_cost``, closed or open as the problem."""
        idx = np.asarray(self.check_order(order), dtype=np.int64)
        if idx.size <= 1:
            return 0.0
        src, dst = idx[:-1], idx[1:]
        if self.closed:
            src, dst = idx, np.roll(idx, -1)
        return float(np.sum(self.arc_costs(src, dst)))

    # --- conversions ----------------------------------------------------------------------

    def to_dense(self) -> Problem:
        """The dense ``Problem`` with every arc priced by ``pair_cost`` (n <= 5,000 only)."""
        n = self.n
        if n > DENSE_MAX_N:
            raise ProblemError(f"to_dense: n = {n} is above {DENSE_MAX_N}; an n x n matrix "
                               f"would take {8 * n * n / 1e9:.1f} GB")
        c = np.zeros((n, n))
        for lo in range(0, n, max(1, 2_000_000 // n)):
            rows = np.arange(lo, min(n, lo + max(1, 2_000_000 // n)))
            src = np.repeat(rows, n)
            dst = np.tile(np.arange(n), len(rows))
            off = src != dst
            block = np.zeros(src.size)
            block[off] = self.arc_costs(src[off], dst[off])
            c[rows] = block.reshape(len(rows), n)
        return Problem(c, closed=self.closed, start=self.start, features=self.features,
                       name=self.name)

    @classmethod
    def from_dense(cls, problem: Problem, k: int) -> SparseProblem:
        """The sparse form of a dense problem: each node's k cheapest successors (ties by index).

        ``pair_cost`` reads the matrix, so tours cost exactly what they cost densely; with
        ``k = n - 1`` the lists hold every arc. For tests and small-n comparisons.
        """
        if not isinstance(problem, Problem):
            raise ProblemError(f"from_dense: expected a solvers.Problem, got "
                               f"{type(problem).__name__}")
        n = problem.n
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ProblemError(f"k: expected a non-negative integer, got {k!r}")
        k = int(min(k, n - 1))
        c = problem.cost.copy()
        np.fill_diagonal(c, np.inf)
        nb = np.argsort(c, axis=1, kind="stable")[:, :k]
        cost = problem.cost
        return cls(nb, np.take_along_axis(problem.cost, nb, axis=1),
                   lambda s, d: cost[s, d], closed=problem.closed, start=problem.start,
                   features=problem.features, name=problem.name)


def check_permutation(order: Sequence[int], n: int, start: int | None) -> tuple[int, ...]:
    """``order`` as a tuple after checking it is a permutation of 0..n-1 beginning at start."""
    try:
        seq = tuple(int(v) for v in order)
    except (TypeError, ValueError):
        raise ProblemError(f"order: expected a sequence of node indices, got {order!r}") from None
    arr = np.asarray(seq, dtype=np.int64)
    ok = len(seq) == n and (n == 0 or (arr.min() >= 0 and arr.max() < n
                                       and np.unique(arr).size == n))
    if not ok:
        inside = arr[(arr >= 0) & (arr < n)] if arr.size else arr
        raise ProblemError(
            f"order: expected a permutation of 0..{n - 1} ({n} nodes), got {len(seq)} "
            f"entries covering {np.unique(inside).size} distinct nodes")
    if start is not None and seq[0] != start:
        raise ProblemError(f"order: must begin at the fixed start {start}, begins at {seq[0]}")
    return seq


def _check_features(features, n: int) -> np.ndarray:
    if np.iscomplexobj(features):
        raise ProblemError("features: expected real numbers, got complex ones")
    try:
        f = np.array(features, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise ProblemError(f"features: expected a numeric n x d array ({exc})") from None
    if f.ndim != 2 or f.shape[0] != n or f.shape[1] < 2:
        raise ProblemError(f"features: expected shape ({n}, d) with d >= 2, got {f.shape}")
    if not np.isfinite(f).all():
        i, j = np.argwhere(~np.isfinite(f))[0]
        raise ProblemError(f"features: entry [{i}, {j}] is {f[i, j]}; must be finite")
    f.setflags(write=False)
    return f


# --- the closed-tour form ---------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SparseClosedForm:
    """A closed tour over m nodes equivalent to a sparse problem (see the module docstring).

    nbr, ncost: (m, k') candidate lists of the closed form; empty slots hold the node itself
        with cost inf (so every move built from them is rejected as degenerate). With a dummy
        every real node also lists it (k' = k + 1) and the dummy's own row is empty.
    """

    problem: SparseProblem
    m: int
    dummy: int | None
    anchor: int | None
    nbr: np.ndarray
    ncost: np.ndarray

    def pair(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """Closed-form arc costs (0 for arcs at the dummy and, open with a start, into it)."""
        src = np.asarray(src, dtype=np.int64)
        dst = np.asarray(dst, dtype=np.int64)
        shape = src.shape
        s, d = src.ravel(), dst.ravel()
        out = np.zeros(s.size)
        live = s != d
        if self.dummy is not None:
            live &= (s != self.dummy) & (d != self.dummy)
        elif not self.problem.closed and self.problem.start is not None:
            live &= d != self.problem.start
        if live.any():
            out[live] = self.problem.arc_costs(s[live], d[live])
        return out.reshape(shape)

    def encode(self, order: Sequence[int]) -> np.ndarray:
        seq = np.asarray(order, dtype=np.int64)
        if self.dummy is not None:
            return np.concatenate([[self.dummy], seq]).astype(np.int64)
        return seq.copy()

    def decode(self, tour: Sequence[int]) -> tuple[int, ...]:
        t = np.asarray(tour, dtype=np.int64)
        first = self.dummy if self.dummy is not None else self.anchor
        t = np.roll(t, -int(np.flatnonzero(t == first)[0]))
        if self.dummy is not None:
            t = t[1:]
        return tuple(int(v) for v in t)

    def tour_cost(self, tour: np.ndarray) -> float:
        t = np.asarray(tour, dtype=np.int64)
        return float(np.sum(self.pair(t, np.roll(t, -1))))


def sparse_closed_form(problem: SparseProblem) -> SparseClosedForm:
    """The closed-tour form of a sparse problem (exact, like ``solvers.closed_form``)."""
    n = problem.n
    nb = np.array(problem.neighbours)
    nc = np.array(problem.neighbour_cost)
    if nb.shape[1] == 0:
        nb = np.full((n, 1), -1, dtype=np.int64)
        nc = np.full((n, 1), np.inf)
    empty = nb < 0
    nb[empty] = np.broadcast_to(np.arange(n)[:, None], nb.shape)[empty]
    nc[empty] = np.inf
    if problem.closed:
        return SparseClosedForm(problem, n, None, problem.start if problem.start is not None
                                else 0, nb, nc)
    if problem.start is not None:
        nc[(nb == problem.start) & ~empty] = 0.0
        return SparseClosedForm(problem, n, None, problem.start, nb, nc)
    # every node also lists the dummy (a 0-cost arc: ending the path there), so moves that
    # cut the path elsewhere or reverse it are in the neighbourhood; the dummy's row is empty
    nb = np.hstack([nb, np.full((n, 1), n, dtype=np.int64)])
    nc = np.hstack([nc, np.zeros((n, 1))])
    nb = np.vstack([nb, np.full((1, nb.shape[1]), n, dtype=np.int64)])
    nc = np.vstack([nc, np.full((1, nc.shape[1]), np.inf)])
    return SparseClosedForm(problem, n + 1, n, None, nb, nc)
