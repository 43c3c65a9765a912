"""Pose choice per tile: pick each tile's robot configuration together with the order.

A tile's footprint can often be occupied in more than one configuration (a square in four
rotations, a parallelogram in two; on this lattice the other shapes have one). Choosing the
configurations with the order is a generalised TSP. We solve it by alternation, which never
costs more than the fixed configuration it starts from:

1. tour the tiles in their tiler-given configurations;
2. for that order, choose every tile's configuration optimally — a shortest path through the
   layered graph of the tour (dynamic programming; for a closed tour, once per configuration
   of the first tile);
3. re-improve the order with the new configurations (the solver chain's improver, started
   from the current order), and repeat while the cost falls.

Travel lengths: the alternatives of one tile share its footprint, so a move's detour factor
(travel length / straight length) is taken from the tiles' original waypoints.
"""

from __future__ import annotations

import numpy as np

from htetran_opt.model.energy import EnergyModel
from htetran_opt.tiling import Tiling, candidates
from htetran_opt.tiling.waypoints import Tiles, tiles_from_tiling


def alternatives(tiling: Tiling) -> tuple[Tiles, np.ndarray, np.ndarray]:
    """Every configuration of every tile's footprint.

    Returns (expanded tiles, ``owner`` (m,) tile index of each configuration, ``base`` (n,)
    index in the expansion of each tile's current configuration).
    """
    ws = tiling.workspace
    cand = candidates(ws)
    key = {}
    for i, w4 in enumerate(cand.wedges):
        key.setdefault(tuple(sorted(w4.tolist())), []).append(i)
    rows, owner, base = [], [], []
    for t, w4 in enumerate(tiling.wedges):
        opts = key[tuple(sorted(w4.tolist()))]
        current = next(i for i in opts if cand.morph[i] == tiling.morph[t]
                       and cand.rot[i] == tiling.rot[t]
                       and (cand.offset[i] == tiling.offset[t]).all())
        base.append(len(rows) + opts.index(current))
        rows.extend(opts)
        owner.extend([t] * len(opts))
    # integer index arrays even when there are no tiles at all (a map nothing fits on)
    rows = np.array(rows, dtype=np.int64)
    owner = np.array(owner, dtype=np.int64)
    expanded = Tiling(ws, cand.morph[rows], cand.rot[rows], cand.offset[rows], cand.wedges[rows],
                      tiling.uncovered, tiling.region[owner], tiling.method)
    return tiles_from_tiling(expanded), owner, np.array(base, dtype=np.int64)


def best_configs(model: EnergyModel | None, alt: Tiles, options: list[np.ndarray], order,
                 closed: bool, factor=None, price=None) -> tuple[np.ndarray, float]:
    """Optimal configuration per position of ``order`` (indices into ``alt``) and its cost.

    ``options[t]``: indices into ``alt`` of tile t's configurations; ``factor[k]``: the
    translation scale of the k-th move of the tour. Moves are priced by ``model``'s cost
    weight, or by ``price(alt, src, dst)`` -> (m,) values of the moves ``src[i] -> dst[i]``
    when given (an objective's prices, :func:`htetran_opt.planning.objectives.move_values`;
    ``factor`` is then not used: each move drives between the alternatives' own waypoints).
    """
    order = list(order)
    n = len(order)
    moves = n if closed and n > 1 else n - 1
    factor = np.ones(moves) if factor is None else np.asarray(factor, dtype=float)

    def move_cost(k):  # (|opts of order[k]|, |opts of order[k+1]|)
        a, b = options[order[k]], options[order[(k + 1) % n]]
        src, dst = np.repeat(a, len(b)), np.tile(b, len(a))
        if price is not None:
            return np.asarray(price(alt, src, dst), dtype=float).reshape(len(a), len(b))
        fk = np.full(len(src), factor[k])
        return model.terms(alt, src, dst, fk).sum(axis=0).reshape(len(a), len(b))

    costs = [move_cost(k) for k in range(moves)]
    best_total, best_pick = np.inf, None
    firsts = range(len(options[order[0]])) if closed and n > 1 else [None]
    for first in firsts:
        if first is None:
            value = np.zeros(len(options[order[0]]))
        else:
            value = np.full(len(options[order[0]]), np.inf)
            value[first] = 0.0
        back = []
        for k in range(n - 1):
            total = value[:, None] + costs[k]
            back.append(np.argmin(total, axis=0))
            value = total.min(axis=0)
        if first is not None:
            value = value + costs[n - 1][:, first]
        last = int(np.argmin(value))
        if value[last] < best_total:
            pick = [last]
            for k in range(n - 2, -1, -1):
                pick.append(int(back[k][pick[-1]]))
            best_total, best_pick = float(value[last]), pick[::-1]
    chosen = np.array([options[order[k]][best_pick[k]] for k in range(n)])
    return chosen, best_total
