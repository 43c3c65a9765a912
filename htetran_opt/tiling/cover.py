"""Incremental exact-cover state shared by the backtracking and greedy coverage tilers.

Free wedges are columns, candidate placements rows (each covers 4 wedges). ``count[w]`` is
the number of live placements that could still cover the open wedge ``w``.
"""

from __future__ import annotations

import numpy as np


class CoverState:
    def __init__(self, wedges: np.ndarray, n_wedges: int, open_mask: np.ndarray):
        self.rows = wedges  # (k, 4) wedge ids
        k = len(wedges)
        flat = wedges.ravel()
        order = np.argsort(flat, kind="stable")
        self.col_rows = (order // 4).astype(np.int64)  # rows touching each wedge, grouped
        self.indptr = np.zeros(n_wedges + 1, dtype=np.int64)
        np.add.at(self.indptr, flat + 1, 1)
        np.cumsum(self.indptr, out=self.indptr)
        self.alive = np.ones(k, dtype=bool)
        self.count = np.diff(self.indptr).astype(np.int64)
        self.open = open_mask.copy()  # free wedges still to decide
        self.big = np.iinfo(np.int64).max

    def rows_of(self, w: int) -> np.ndarray:
        rs = self.col_rows[self.indptr[w]:self.indptr[w + 1]]
        return rs[self.alive[rs]]

    def most_constrained(self) -> int:
        """The open wedge with the fewest live placements, or -1 when none is open."""
        key = np.where(self.open, self.count, self.big)
        w = int(np.argmin(key))
        return w if self.open[w] else -1

    def _conflicts(self, r: int) -> np.ndarray:
        ws = self.rows[r]
        rs = np.concatenate([self.col_rows[self.indptr[w]:self.indptr[w + 1]] for w in ws])
        rs = np.unique(rs)
        return rs[self.alive[rs]]

    def dead_after(self, r: int) -> int:
        """How many open wedges (outside row r) would have no placement left after taking r."""
        killed = self._conflicts(r)
        hit, times = np.unique(self.rows[killed].ravel(), return_counts=True)
        mine = np.isin(hit, self.rows[r])
        zero = (self.count[hit] - times == 0) & self.open[hit] & ~mine
        return int(zero.sum())

    def take(self, r: int):
        killed = self._conflicts(r)
        self.alive[killed] = False
        np.subtract.at(self.count, self.rows[killed].ravel(), 1)
        covered = self.rows[r]
        self.open[covered] = False
        return killed, covered

    def undo(self, token) -> None:
        killed, covered = token
        self.alive[killed] = True
        np.add.at(self.count, self.rows[killed].ravel(), 1)
        self.open[covered] = True

    def pockets_ok(self, neighbours: np.ndarray, around: np.ndarray, limit: int = 64) -> bool:
        """False if taking the last placement cut off a pocket of open wedges whose size is
        not a multiple of 4 (it can never be covered exactly). Pockets are searched from the
        open neighbours of ``around`` up to ``limit`` wedges; larger ones are not judged."""
        seen: set[int] = set()
        for start in neighbours[around].ravel().tolist():
            if start < 0 or start in seen or not self.open[start]:
                continue
            stack, pocket = [start], {start}
            while stack and len(pocket) <= limit:
                w = stack.pop()
                for v in neighbours[w].tolist():
                    if v >= 0 and v not in pocket and self.open[v]:
                        pocket.add(v)
                        stack.append(v)
            seen |= pocket
            if len(pocket) <= limit and len(pocket) % 4:
                return False
        return True

    def skip(self, w: int) -> None:
        """Leave wedge w uncovered for good (greedy coverage only)."""
        self.open[w] = False


def wedge_neighbours(shape) -> np.ndarray:
    """(ny*nx*4, 3) wedge ids of the three edge neighbours of every wedge (-1 off the map)."""
    ny, nx, _ = shape
    cy, cx, d = np.meshgrid(np.arange(ny), np.arange(nx), np.arange(4), indexing="ij")
    wid = (cy * nx + cx) * 4
    inside = [wid + (d + 1) % 4, wid + (d + 3) % 4]
    # across the cell edge: S -> N of the cell below, E -> W of the right cell, ...
    dx = np.array([0, 1, 0, -1])[d]
    dy = np.array([-1, 0, 1, 0])[d]
    ox, oy = cx + dx, cy + dy
    ok = (ox >= 0) & (ox < nx) & (oy >= 0) & (oy < ny)
    across = np.where(ok, (oy * nx + ox) * 4 + (d + 2) % 4, -1)
    return np.stack(inside + [across], axis=-1).reshape(-1, 3)
