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
from htetran_opt.planning.travel import SparseTravel, sparse_travel
from htetran_opt.tiling.waypoints import Tiles


def sparse_problem(ws, sub: Tiles, model: EnergyModel, closed: bool, name: str, *,
                   travel: str = "geodesic", k: int = 16, graph=None):
    """(``solvers.SparseProblem``, travel or None) for the tiles ``sub`` of one region."""
    n = len(sub)
    if travel == "geodesic":
        tr = sparse_travel(ws, sub.xy, sub.blocks, k=k, graph=graph)
        nb, factor = tr.neighbours, tr.factor
    else:
        from scipy.spatial import cKDTree

        kk = min(k, n - 1)
        _, near = cKDTree(sub.xy).query(sub.xy, k=kk + 1)
        nb = np.array([[j for j in row if j != i][:kk] for i, row in enumerate(near)])
        factor, tr = np.ones(nb.shape), None
    keys = (np.arange(n)[:, None] * n + nb).ravel()
    order = np.argsort(keys)
    keys_sorted, factor_sorted = keys[order], factor.ravel()[order]

    def pair_factor(src, dst):
        key = np.asarray(src) * n + np.asarray(dst)
        pos = np.clip(np.searchsorted(keys_sorted, key), 0, len(keys_sorted) - 1)
        return np.where(keys_sorted[pos] == key, factor_sorted[pos], 1.0)

    def pair_cost(src, dst):
        return model.terms(sub, src, dst, pair_factor(src, dst)).sum(axis=0)

    a = np.repeat(np.arange(n), nb.shape[1])
    cost = pair_cost(a, nb.ravel()).reshape(nb.shape)
    problem = solvers.SparseProblem(nb, cost, pair_cost, closed=closed,
                                    features=sub.features(), name=name)
    return problem, tr


__all__ = ["SparseTravel", "sparse_problem"]
