"""Maximum-coverage tiling for free space that cannot be tiled exactly.

A greedy pass of the backtracking search that leaves a wedge uncovered when no placement
is left for it (no backtracking). It branches on the most constrained open wedge and takes
the placement that strands the fewest other wedges, and among those the one with the fewest
open wedges around it (it hugs walls and tiles already laid, so holes are not scattered
through the room).

Then a repair focused on the holes. A hole of one to three wedges on its own can never be
filled: a window around it holds a count of free wedges that is not a multiple of 4. So each
window is the box around a hole and its nearest holes of the same region that together hold
at least 4 wedges (then 8, then 12), padded by one cell (then two). The tiles touching the
window are released, and CP-SAT re-solves the window for maximum coverage, asked for one tile
more than before. The window's LP bound (:func:`htetran_opt.tiling.bound.packing_lp`) skips windows
that cannot gain before CP-SAT is called. The cheapest windows are tried first. After a gain,
the windows near it are tried again, and the search falls back to the cheapest kind.
No block is ever put on an obstacle: candidates only use free wedges.

The repair stops after ``max_windows`` CP-SAT windows, or when no window of any kind can
gain. It is deterministic: the same seed gives the same tiling. ``time_limit`` is only a
safety cap on this process's CPU time (not wall time, which a shared machine inflates),
flagged in the stats (``wall_capped``) when hit.
"""

from __future__ import annotations

import math
import time

import numpy as np

from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.bound import packing_lp
from htetran_opt.tiling.cover import CoverState, wedge_neighbours
from htetran_opt.tiling.cpsat import cover_max_cpsat
from htetran_opt.tiling.model import Candidates, Tiling, candidates, from_choice

#: window kinds, cheapest first: (hole wedges the window must hold, padding in cells)
WINDOW_LEVELS = ((4, 1), (4, 2), (8, 1), (8, 2), (12, 2))


def greedy_cover(wedges: np.ndarray, n_wedges: int, open_mask: np.ndarray,
                 neighbours: np.ndarray | None = None) -> list[int]:
    """Greedy maximum coverage: rows of ``wedges`` taken, most constrained wedge first.
    ``neighbours`` (n_wedges, 3) (:func:`wedge_neighbours`) breaks ties between placements
    that strand equally few wedges: the fewest open wedges next to the placement."""
    state = CoverState(wedges, n_wedges, open_mask)
    chosen = []
    while True:
        w = state.most_constrained()
        if w < 0:
            return chosen
        options = state.rows_of(w)
        if len(options) == 0:
            state.skip(w)
            continue
        key = np.array([state.dead_after(int(r)) for r in options], dtype=np.int64)
        if neighbours is not None and len(options) > 1:
            mine = wedges[options]  # (k, 4)
            nb = neighbours[mine].reshape(len(options), -1)  # (k, 12)
            outside = ~(nb[:, :, None] == mine[:, None, :]).any(axis=2)
            contact = ((nb >= 0) & state.open[np.maximum(nb, 0)] & outside).sum(axis=1)
            key = key * 16 + contact  # at most 12 neighbours: stranding decides first
        r = int(options[int(np.argmin(key))])
        state.take(r)
        chosen.append(r)


def tile_coverage(ws: Workspace, *, repair: bool = True, window_time_limit: float = 0.2,
                  max_windows: int = 60, max_span: int = 12, time_limit: float = 60.0,
                  seed: int = 0, cand: Candidates | None = None, hug: bool = True) -> Tiling:
    """Greedy cover, then the hole-focused window repair (see the module docstring).

    ``window_time_limit``: CP-SAT's deterministic time per window; ``max_windows``: CP-SAT
    windows at most; ``max_span``: the widest window side [cells]; ``hug``: the greedy's
    tie-break by open neighbours (False: the first of the placements stranding the fewest
    wedges, the greedy before that tie-break); ``time_limit``: the cap on
    this process's CPU time [s] (a safety cap: a loaded machine does not cut the repair short,
    so the result stays the same)."""
    t0, c0 = time.perf_counter(), time.process_time()
    cand = candidates(ws) if cand is None else cand
    chosen = np.array(greedy_cover(cand.wedges, ws.free.size, ws.free.ravel(),
                                   wedge_neighbours(ws.free.shape) if hug else None),
                      dtype=np.int64)
    greedy_covered = 4 * len(chosen)
    stats = {"repair_windows": 0, "repair_skipped_by_lp": 0, "repair_gained_wedges": 0,
             "wall_capped": False}
    if repair:
        chosen = _repair(ws, cand, chosen, stats, window_time_limit, max_windows, max_span,
                         time_limit - (time.process_time() - c0), seed)
    stats.update({"greedy_covered_wedges": greedy_covered,
                  "wall_time_s": time.perf_counter() - t0})
    return from_choice(ws, cand, chosen, "coverage", stats)


def _repair(ws, cand, chosen, stats, window_limit, max_windows, max_span, budget, seed):
    c0 = time.process_time()
    # a wedge no placement can cover ("dead") is a hole forever: it never counts
    coverable = np.zeros(ws.free.size, dtype=bool)
    coverable[cand.wedges.ravel()] = True
    labels = ws.regions()[0].ravel()
    ny, nx = ws.free.shape[:2]
    tried: set[tuple[int, int, int, int]] = set()
    level = 0
    while level < len(WINDOW_LEVELS) and stats["repair_windows"] < max_windows:
        need, pad = WINDOW_LEVELS[level]
        gained = None
        for rect in _hole_windows(ws, _holes(ws, cand, chosen, coverable), labels, need, pad,
                                  max_span):
            if time.process_time() - c0 > budget:
                stats["wall_capped"] = True
                return chosen
            if rect in tried:
                continue
            tried.add(rect)
            better = _solve_window(ws, cand, chosen, rect, window_limit, seed, stats)
            if better is not None:
                stats["repair_gained_wedges"] += 4 * (len(better) - len(chosen))
                chosen, gained = better, rect
                break
            if stats["repair_windows"] >= max_windows:
                break
        if gained is None:
            level += 1
            continue
        # the tiles near the gain changed: windows there may gain now; back to the cheapest
        x0, y0, x1, y1 = gained
        tried = {t for t in tried if t[0] > x1 + 2 or t[2] < x0 - 2 or t[1] > y1 + 2
                 or t[3] < y0 - 2}
        level = 0
    return chosen


def _holes(ws, cand, chosen, coverable):
    covered = np.zeros(ws.free.size, dtype=bool)
    covered[cand.wedges[chosen].ravel()] = True
    return np.flatnonzero(ws.free.ravel() & ~covered & coverable)


def _hole_windows(ws, holes, labels, need, pad, max_span):
    """Per hole cell (bottom row first), the cell box (x0, y0, x1, y1) around it and its
    nearest hole cells of the same region holding ``need`` hole wedges in all, padded by
    ``pad`` cells; boxes wider than ``max_span`` cells are left out."""
    if len(holes) < need:
        return
    cx, cy, _ = ws.wedge_of(holes)
    cells, counts = np.unique(np.column_stack([cy, cx, labels[holes]]), axis=0,
                              return_counts=True)  # rows (cy, cx, region), sorted
    ny, nx = ws.free.shape[:2]
    for y, x, region in cells.tolist():
        dist = np.maximum(np.abs(cells[:, 1] - x), np.abs(cells[:, 0] - y))
        dist[cells[:, 2] != region] = ny + nx  # holes of other regions never join
        order = np.lexsort((cells[:, 1], cells[:, 0], dist))
        k = int(np.searchsorted(np.cumsum(counts[order]), need))
        if k >= len(order) or dist[order[k]] >= ny + nx:
            continue
        group = cells[order[:k + 1]]
        x0, x1 = int(group[:, 1].min()) - pad, int(group[:, 1].max()) + pad
        y0, y1 = int(group[:, 0].min()) - pad, int(group[:, 0].max()) + pad
        if max(x1 - x0, y1 - y0) + 1 > max_span:
            continue
        yield max(0, x0), max(0, y0), min(nx - 1, x1), min(ny - 1, y1)


def _solve_window(ws, cand, chosen, rect, window_limit, seed, stats):
    """Release the tiles touching the free wedges of the cell box ``rect`` and re-solve that
    area for maximum coverage by CP-SAT; the better choice, or None."""
    x0, y0, x1, y1 = rect
    win = np.zeros(ws.free.shape, dtype=bool)
    win[y0:y1 + 1, x0:x1 + 1] = True
    win_flat = (win & ws.free).ravel()
    inside = win_flat[cand.wedges[chosen]].any(axis=1)
    # tiles touching the window are released; their wedges join the window
    win_flat[cand.wedges[chosen[inside]].ravel()] = True
    local_mask = win_flat[cand.wedges].all(axis=1)
    local = cand.subset(local_mask)
    before = int(inside.sum())
    if math.floor(packing_lp(local.wedges) + 1e-6) <= before:
        stats["repair_skipped_by_lp"] += 1
        return None
    local_rows = np.flatnonzero(local_mask)
    stats["repair_windows"] += 1
    picked, _, _ = cover_max_cpsat(ws, time_limit=window_limit, seed=seed, cand=local,
                                   hint=np.searchsorted(local_rows, chosen[inside]),
                                   at_least=before + 1, linearization=2, workers=1)
    if picked is None or len(picked) <= before:
        return None
    return np.concatenate([chosen[~inside], local_rows[picked]])
