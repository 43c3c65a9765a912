"""Maximum-coverage tiling for free space that cannot be tiled exactly.

A greedy pass of the backtracking search that leaves a wedge uncovered when no placement
is left for it (no backtracking), choosing each time the placement that strands the fewest
other wedges. Then small windows around the uncovered wedges are re-solved by CP-SAT
(maximum coverage inside the window, the rest of the tiling fixed) and kept when they cover
more. No block is ever put on an obstacle: candidates only use free wedges.

With ``max_pair_windows`` > 0 the repair goes on with bands joining two hole cells at most
``pair_reach`` cells apart (two holes whose wedges add up to a tile can only be joined by
moving the tiles between them); off by default: on generated offices it closed 8 of 52 wedges
left short of the upper bound at twice the repair time (benchmarks/results/coverage.md).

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
                  max_pair_windows: int = 0, pair_reach: int = 12,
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
            time_limit - (time.perf_counter() - t0), seed, max_pair_windows, pair_reach)
    stats = {
        "greedy_covered_wedges": greedy_covered,
        "repair_windows": windows,
        "repair_gained_wedges": gained,
        "wall_capped": capped,
        "wall_time_s": time.perf_counter() - t0,
    }
    return from_choice(ws, cand, chosen, "coverage", stats)


def _repair(ws, cand, chosen, radius, window_limit, max_windows, budget, seed,
            max_pair_windows=0, pair_reach=8):
    """Re-solve windows of (2·radius+1)² cells around uncovered wedges with CP-SAT, then
    (up to ``max_pair_windows``) bands joining two hole cells at most ``pair_reach`` apart."""
    t0 = time.perf_counter()
    windows = gained = 0
    tried: set[tuple[int, int]] = set()
    # a wedge no placement can cover ("dead") is a hole forever: no window around it helps
    coverable = np.zeros(ws.free.size, dtype=bool)
    coverable[cand.wedges.ravel()] = True
    while windows < max_windows:
        if time.perf_counter() - t0 > budget:
            return chosen, windows, gained, True
        cx, cy, _ = ws.wedge_of(_holes(ws, cand, chosen, coverable))
        centres = [(int(a), int(b)) for a, b in zip(cx, cy, strict=True) if (a, b) not in tried]
        if not centres:
            break
        c = centres[0]
        tried.add(c)
        win = np.zeros(ws.free.shape[:2], dtype=bool)
        win[max(0, c[1] - radius):c[1] + radius + 1, max(0, c[0] - radius):c[0] + radius + 1] = True
        better, released = _solve_window(ws, cand, chosen, win, window_limit, seed)
        windows += 1
        tried.update(_cells_of(ws, released))
        if better is not None:
            gained += 4 * (len(better) - len(chosen))
            chosen = better
            tried.clear()  # the neighbourhood changed: earlier windows may now improve
    else:
        return chosen, windows, gained, False
    # two holes far apart can often be joined: release the tiles along the band between a
    # pair of hole cells and re-solve it (the holes' wedges may add up to whole tiles)
    tried_pairs: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    while windows < max_windows + max_pair_windows:
        if time.perf_counter() - t0 > budget:
            return chosen, windows, gained, True
        cells = sorted(_cells_of(ws, _holes(ws, cand, chosen, coverable)))
        pairs = sorted(
            ((max(abs(a[0] - b[0]), abs(a[1] - b[1])), a, b)
             for i, a in enumerate(cells) for b in cells[i + 1:]
             if 1 < max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= pair_reach),
            key=lambda t: (t[0], t[1], t[2]))
        pairs = [(a, b) for _, a, b in pairs if (a, b) not in tried_pairs]
        if not pairs:
            break
        a, b = pairs[0]
        tried_pairs.add((a, b))
        better, _ = _solve_window(ws, cand, chosen, _band(ws.free.shape[:2], a, b, 1),
                                  window_limit, seed)
        windows += 1
        if better is not None:
            gained += 4 * (len(better) - len(chosen))
            chosen = better
            tried_pairs.clear()
    return chosen, windows, gained, False


def _holes(ws, cand, chosen, coverable):
    covered = np.zeros(ws.free.size, dtype=bool)
    covered[cand.wedges[chosen].ravel()] = True
    return np.flatnonzero(ws.free.ravel() & ~covered & coverable)


def _band(shape, a, b, radius):
    """Cells within ``radius`` (Chebyshev) of the segment between cells a and b."""
    ny, nx = shape
    n = max(abs(a[0] - b[0]), abs(a[1] - b[1])) + 1
    band = np.zeros(shape, dtype=bool)
    for t in np.linspace(0.0, 1.0, 2 * n):
        x = int(round(a[0] + t * (b[0] - a[0])))
        y = int(round(a[1] + t * (b[1] - a[1])))
        band[max(0, y - radius):min(ny, y + radius + 1),
             max(0, x - radius):min(nx, x + radius + 1)] = True
    return band


def _solve_window(ws, cand, chosen, win_cells, window_limit, seed):
    """Release the tiles touching the free wedges of ``win_cells`` (ny, nx) and re-solve that
    area for maximum coverage by CP-SAT; (the better choice or None, the released tiles)."""
    win_flat = (np.repeat(win_cells[:, :, None], 4, axis=2) & ws.free).ravel()
    inside = win_flat[cand.wedges[chosen]].any(axis=1)
    # tiles touching the window are released; their wedges join the window
    win_flat[cand.wedges[chosen[inside]].ravel()] = True
    keep = chosen[~inside]
    local_mask = win_flat[cand.wedges].all(axis=1)
    local_rows = np.flatnonzero(local_mask)
    before = int(inside.sum())
    hint = np.searchsorted(local_rows, chosen[inside])
    picked, _, _ = cover_max_cpsat(ws, time_limit=window_limit, seed=seed, hint=hint,
                                   cand=cand.subset(local_mask), workers=1)
    released = cand.wedges[chosen[inside]]
    if picked is not None and len(picked) > before:
        return np.concatenate([keep, local_rows[picked]]), released
    return None, released


def _cells_of(ws, wedges):
    cx, cy, _ = ws.wedge_of(wedges.ravel())
    return {(int(a), int(b)) for a, b in zip(cx, cy, strict=True)}
