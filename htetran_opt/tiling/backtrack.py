"""The paper's backtracking tiler: exact cover by robot placements, region by region.

Precomputed placements; branch on the most constrained open wedge; try only those of its
placements that leave every other open wedge at least one placement (the prune: a branch
dies as soon as some open wedge has none left), and drop a placement that cuts off a small
pocket of open wedges whose count is not a multiple of 4. Placements sharing a footprint
are one choice. Regions are solved independently, smallest first.

The order in which a branch tries its placements is the paper's "arbitrary" choice of shape
(Sect. 3: the morphologies "are arbitrarily set"): with a ``seed``, each branch draws a random
order of the five shapes and tries its placements shape by shape in that order (placements
of one shape in random order too), so different seeds give different valid tilings and the
same seed the same tiling. ``seed=None`` keeps the placements' own order.
"""

from __future__ import annotations

import time

import numpy as np

from htetran_opt.errors import TilingError
from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.cover import CoverState, wedge_neighbours
from htetran_opt.tiling.model import Candidates, Tiling, candidates, from_choice


def tile_backtrack(ws: Workspace, *, max_steps: int = 200_000, time_limit: float | None = None,
                   cand: Candidates | None = None, seed: int | None = None) -> Tiling:
    cand = candidates(ws) if cand is None else cand
    # placements with the same footprint (a square's 4 rotations, a parallelogram's 2) are
    # the same choice for an exact cover: branch on one of them only
    _, first = np.unique(np.sort(cand.wedges, axis=1), axis=0, return_index=True)
    cand = cand.subset(np.sort(first))
    neighbours = wedge_neighbours(ws.free.shape)
    labels, k = ws.regions()
    flat_labels = labels.ravel()
    sizes = np.bincount(flat_labels, minlength=k + 1)[1:]
    rng = None if seed is None else np.random.default_rng(seed)
    chosen: list[int] = []
    steps_total = 0
    t0 = time.perf_counter()
    for region in 1 + np.argsort(sizes, kind="stable"):
        size = int(sizes[region - 1])
        if size % 4:
            raise TilingError(
                f"region {region} has {size} free wedges, not a multiple of 4: no exact tiling "
                "(use the coverage tiler)"
            )
        rows = np.flatnonzero(flat_labels[cand.wedges[:, 0]] == region)
        sub, steps = _solve_region(cand.wedges[rows], ws.free.size, flat_labels == region,
                                   max_steps - steps_total, time_limit, t0, neighbours,
                                   cand.morph[rows], rng)
        steps_total += steps
        if sub is None:
            raise TilingError(
                f"region {region} ({size // 4} tiles): no exact tiling found "
                f"after {steps_total} backtracking steps"
            )
        chosen.extend(rows[sub].tolist())
    return from_choice(ws, cand, np.array(chosen, dtype=np.int64), "backtrack",
                       {"steps": steps_total, "wall_time_s": time.perf_counter() - t0,
                        "seed": seed})


def _arbitrary_order(options: np.ndarray, morph: np.ndarray,
                     rng: np.random.Generator) -> np.ndarray:
    """``options`` shape by shape in a random order of the shapes, each shape's in random order."""
    if len(options) < 2:
        return options
    shuffled = options[rng.permutation(len(options))]
    rank = rng.permutation(int(morph.max()) + 1)
    return shuffled[np.argsort(rank[morph[shuffled]], kind="stable")]


def _solve_region(wedges, n_wedges, open_mask, max_steps, time_limit, t0, neighbours,
                  morph=None, rng=None):
    """Depth-first search; returns (chosen local rows or None, steps)."""
    state = CoverState(wedges, n_wedges, open_mask)
    stack: list[list] = []  # frames: [options, next index, token]
    steps = 0
    while True:
        w = state.most_constrained()
        if w < 0:
            return [int(f[0][f[1] - 1]) for f in stack], steps
        options = state.rows_of(w)
        if len(options):
            dead = np.array([state.dead_after(int(r)) for r in options])
            options = options[dead == 0]
            if rng is not None:
                options = _arbitrary_order(options, morph, rng)
        stack.append([options, 0, None])
        while True:  # advance the top frame, backtracking as needed
            if steps >= max_steps or (
                time_limit is not None and time.perf_counter() - t0 > time_limit
            ):
                return None, steps
            frame = stack[-1]
            if frame[2] is not None:
                state.undo(frame[2])
                frame[2] = None
            if frame[1] < len(frame[0]):
                r = int(frame[0][frame[1]])
                frame[1] += 1
                frame[2] = state.take(r)
                steps += 1
                if state.pockets_ok(neighbours, wedges[r]):
                    break
                continue  # a pocket of the wrong size: try the next option
            stack.pop()
            if not stack:
                return None, steps
