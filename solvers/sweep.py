"""The paper's conventional baselines over waypoint coordinates: zigzag and spiral.

Both rank the waypoints by a sweep pattern over their x, y coordinates (``features[:, :2]``),
discretised into a grid of ``cell_m`` metres (default: the median nearest-neighbour spacing
of the waypoints; options are checked by the registry):

* zigzag (boustrophedon): rows of constant y (``axis="x"``; ``"y"`` sweeps columns), bottom
  row first, left to right, then right to left on the next row, and so on.
* spiral (outside-in): rings of grid cells peeled from the bounding box, outermost first;
  each ring counter-clockwise by angle about the box centre, starting from the bottom-left.

The paper adds a rule when linking waypoints: consecutive waypoints must be nearer than a
threshold (5, units not stated). With ``threshold_m`` set, the walk goes from each waypoint to
the unvisited waypoint of lowest sweep rank among those nearer than ``threshold_m``, and only
when none is that near jumps to the lowest-ranked unvisited one. Without it (the default), the
order is the pure sweep. The costs are not consulted. With a fixed start the order is rotated
to begin there (for an open path this adds the jump from the sweep's end to its beginning).
"""

from __future__ import annotations

import numpy as np

from .problem import Problem
from .result import Outcome


def _cell(xy: np.ndarray, cell_m: float | None) -> float:
    if cell_m is not None:
        return float(cell_m)
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(xy).query(xy, k=2)
    pos = dist[:, 1][dist[:, 1] > 0]
    return float(np.median(pos)) if pos.size else 1.0


def _grid(xy: np.ndarray, cell: float) -> np.ndarray:
    return np.rint((xy - xy.min(axis=0)) / cell).astype(np.int64)


def zigzag_rank(xy: np.ndarray, cell: float, axis: str = "x") -> np.ndarray:
    """Node indices in boustrophedon order."""
    g = _grid(xy, cell)
    along, across = (0, 1) if axis == "x" else (1, 0)
    row = g[:, across]
    pos = xy[:, along]
    direction = np.where(row % 2 == 0, 1.0, -1.0)
    return np.lexsort((xy[:, across], direction * pos, row))


def spiral_rank(xy: np.ndarray, cell: float) -> np.ndarray:
    """Node indices in outside-in spiral order."""
    g = _grid(xy, cell)
    hi = g.max(axis=0)
    ring = np.minimum.reduce([g[:, 0], hi[0] - g[:, 0], g[:, 1], hi[1] - g[:, 1]])
    lo = xy.min(axis=0)
    centre = (lo + xy.max(axis=0)) / 2.0
    first = np.arctan2(lo[1] - centre[1], lo[0] - centre[0])
    ang = np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0])
    ang = np.mod(ang - first + 1e-9, 2.0 * np.pi)  # from the bottom-left corner, anticlockwise
    rad = np.hypot(xy[:, 0] - centre[0], xy[:, 1] - centre[1])
    base = np.lexsort((-rad, ang, ring))
    # each inner ring begins at its node nearest to where the outer ring ended
    out = []
    for r in np.unique(ring):
        seq = base[ring[base] == r]
        if out:
            last = xy[out[-1][-1]]
            k = int(np.argmin(np.hypot(*(xy[seq] - last).T)))
            seq = np.roll(seq, -k)
        out.append(seq)
    return np.concatenate(out)


def threshold_walk(xy: np.ndarray, rank_order: np.ndarray, threshold: float) -> np.ndarray:
    """The paper's linking rule (see the module docstring) over a sweep ranking."""
    n = len(xy)
    rank = np.empty(n, dtype=np.int64)
    rank[rank_order] = np.arange(n)
    visited = np.zeros(n, dtype=bool)
    out = np.empty(n, dtype=np.intp)
    cur = int(rank_order[0])
    for k in range(n):
        out[k] = cur
        visited[cur] = True
        if k == n - 1:
            break
        near = np.hypot(*(xy - xy[cur]).T) < threshold
        cand = np.where(~visited & near, rank, np.iinfo(np.int64).max)
        j = int(np.argmin(cand))
        if cand[j] == np.iinfo(np.int64).max:
            j = int(np.argmin(np.where(~visited, rank, np.iinfo(np.int64).max)))
        cur = j
    return out


def _finish(problem: Problem, order: np.ndarray, threshold_m, label: str) -> Outcome:
    xy = problem.coords
    if threshold_m is not None:
        order = threshold_walk(xy, order, float(threshold_m))
    if problem.start is not None:
        order = np.roll(order, -int(np.flatnonzero(order == problem.start)[0]))
    return Outcome(tuple(int(v) for v in order), message=label)


def zigzag(problem: Problem, *, init=None, time_limit=None, rng=None, axis: str = "x",
           cell_m: float | None = None, threshold_m: float | None = None) -> Outcome:
    """Boustrophedon sweep over the coordinates (see the module docstring)."""
    xy = problem.coords
    cell = _cell(xy, cell_m)
    return _finish(problem, zigzag_rank(xy, cell, axis), threshold_m,
                   f"rows along {axis}, cell {cell:.4g} m")


def spiral(problem: Problem, *, init=None, time_limit=None, rng=None,
           cell_m: float | None = None, threshold_m: float | None = None) -> Outcome:
    """Outside-in spiral over the coordinates (see the module docstring)."""
    xy = problem.coords
    cell = _cell(xy, cell_m)
    return _finish(problem, spiral_rank(xy, cell), threshold_m, f"cell {cell:.4g} m")
