"""Sparse energy problems for regions too large for a dense n x n matrix.

Each tile keeps its ``k`` nearest neighbours as candidate successors, priced with the energy
model and their obstacle-aware travel factor (``travel.sparse_travel``); any other move is
priced on demand with a straight translation (an estimate the plan replaces by the routed
length once a tour uses that move).
"""

from __future__ import annotations

import numpy as np

import solvers
from htetran_opt.model.energy import EnergyModel
from htetran_opt.planning.travel import SparseTravel, nearest, sparse_travel
from htetran_opt.tiling.waypoints import Tiles


class ListedPairs:
    """Values of the listed moves ``i -> nb[i, c]`` of a sparse problem, looked up by pair."""

    def __init__(self, nb: np.ndarray, values: np.ndarray):
        n = len(nb)
        listed = (np.asarray(nb) >= 0).ravel()  # padding (-1) would alias pair (i-1, n-1)
        keys = (np.arange(n)[:, None] * n + nb).ravel()[listed]
        order = np.argsort(keys)
        self.n, self.keys = n, keys[order]
        self.values = np.asarray(values).ravel()[listed][order]

    def get(self, src, dst, default):
        """(m,) the listed value of each move src[i] -> dst[i], ``default`` (a value or an
        (m,) array) where the move is not listed."""
        key = np.asarray(src) * self.n + np.asarray(dst)
        if len(self.keys) == 0:
            return np.broadcast_to(np.asarray(default, dtype=float), key.shape).copy()
        pos = np.clip(np.searchsorted(self.keys, key), 0, len(self.keys) - 1)
        return np.where(self.keys[pos] == key, self.values[pos], default)


def sparse_problem(ws, sub: Tiles, model: EnergyModel, closed: bool, name: str, *,
                   travel: str = "geodesic", k: int = 16, graph=None):
    """(``solvers.SparseProblem``, travel or None) for the tiles ``sub`` of one region."""
    if travel == "geodesic":
        tr = sparse_travel(ws, sub.xy, sub.blocks, k=k, graph=graph)
        nb, factor = tr.neighbours, tr.factor
    else:
        nb = nearest(sub.xy, k)
        factor, tr = np.ones(nb.shape), None
    listed = ListedPairs(nb, factor)

    def pair_cost(src, dst):
        return model.terms(sub, src, dst, listed.get(src, dst, 1.0)).sum(axis=0)

    a = np.repeat(np.arange(len(sub)), nb.shape[1])
    cost = pair_cost(a, nb.ravel()).reshape(nb.shape)
    problem = solvers.SparseProblem(nb, cost, pair_cost, closed=closed,
                                    features=sub.features(), name=name)
    return problem, tr


__all__ = ["ListedPairs", "SparseTravel", "sparse_problem"]
