"""Maximum-coverage tiling for free space that cannot be tiled exactly.

A greedy pass of the backtracking search that leaves a wedge uncovered when no placement
is left for it (no backtracking), choosing each time the placement that strands the fewest
other wedges. Then small windows around the uncovered wedges are re-solved by CP-SAT
(maximum coverage inside the window, the rest of the tiling fixed) and kept when they cover
more. No block is ever put on an obstacle: candidates only use free wedges.

The repair stops after ``max_windows`` windows (deterministic, so the same seed gives the
same tiling); ``time_limit`` is only a wall-clock safety cap, flagged in the stats when hit.
"""

from __future__ import annotations

import time

import numpy as np

from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.cover import CoverState
from htetran_opt.tiling.cpsat import cover_max_cpsat
from htetran_opt.tiling.model import Candidates, Tiling, candidates, from_choice


def greedy_cover(wedges: np.ndarray, n_wedges: int, open_mask: np.ndarray) -> list[int]:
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
        dead = [state.dead_after(int(r)) for r in options]
        r = int(options[int(np.argmin(dead))])
        state.take(r)
        chosen.append(r)


def tile_coverage(ws: Workspace, *, repair: bool = True, window: int = 3,
                  window_time_limit: float = 0.2, max_windows: int = 60,
                  time_limit: float = 60.0, seed: int = 0,
                  cand: Candidates | None = None) -> Tiling:
    t0 = time.perf_counter()
    cand = candidates(ws) if cand is None else cand
    chosen = np.array(greedy_cover(cand.wedges, ws.free.size, ws.free.ravel()), dtype=np.int64)
    greedy_covered = 4 * len(chosen)
    windows = gained = 0
    capped = False
    if repair:
        chosen, windows, gained, capped = _repair(
            ws, cand, chosen, window, window_time_limit, max_windows,
            time_limit - (time.perf_counter() - t0), seed)
    stats = {
        "greedy_covered_wedges": greedy_covered,
        "repair_windows": windows,
        "repair_gained_wedges": gained,
        "wall_capped": capped,
        "wall_time_s": time.perf_counter() - t0,
    }
    return from_choice(ws, cand, chosen, "coverage", stats)


def _repair(ws, cand, chosen, radius, window_limit, max_windows, budget, seed):
    """Re-solve windows of (2·radius+1)² cells around uncovered wedges with CP-SAT."""
    t0 = time.perf_counter()
    windows = gained = 0
    tried: set[tuple[int, int]] = set()
    # a wedge no placement can cover ("dead") is a hole forever: no window around it helps
    coverable = np.zeros(ws.free.size, dtype=bool)
    coverable[cand.wedges.ravel()] = True
    while windows < max_windows:
        if time.perf_counter() - t0 > budget:
            return chosen, windows, gained, True
        covered = np.zeros(ws.free.size, dtype=bool)
        covered[cand.wedges[chosen].ravel()] = True
        holes = np.flatnonzero(ws.free.ravel() & ~covered & coverable)
        cx, cy, _ = ws.wedge_of(holes)
        centres = [(int(a), int(b)) for a, b in zip(cx, cy, strict=True) if (a, b) not in tried]
        if not centres:
            break
        c = centres[0]
        tried.add(c)
        win = np.zeros_like(ws.free)
        win[max(0, c[1] - radius):c[1] + radius + 1, max(0, c[0] - radius):c[0] + radius + 1] = True
        win &= ws.free
        win_flat = win.ravel()
        inside = win_flat[cand.wedges[chosen]].any(axis=1)
        # tiles touching the window are released; their wedges join the window
        for r in chosen[inside]:
            win_flat[cand.wedges[r]] = True
        keep = chosen[~inside]
        local_mask = win_flat[cand.wedges].all(axis=1)
        local_rows = np.flatnonzero(local_mask)
        before = int(inside.sum())
        hint = np.searchsorted(local_rows, chosen[inside])
        sub = cand.subset(local_mask)
        picked, _, _ = cover_max_cpsat(ws, time_limit=window_limit, seed=seed, hint=hint,
                                       cand=sub, workers=1)
        windows += 1
        tried.update(_cells_of(ws, cand.wedges[chosen[inside]]))
        if picked is not None and len(picked) > before:
            gained += 4 * (len(picked) - before)
            chosen = np.concatenate([keep, local_rows[picked]])
            tried.clear()  # the neighbourhood changed: earlier windows may now improve
    return chosen, windows, gained, False


def _cells_of(ws, wedges):
    cx, cy, _ = ws.wedge_of(wedges.ravel())
    return {(int(a), int(b)) for a, b in zip(cx, cy, strict=True)}
