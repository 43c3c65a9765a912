"""An upper bound on how many free wedges any tiling of a workspace can cover.

Per free region (regions cannot share a tile), the LP relaxation of the set packing over robot
placements: maximise the number of placements x_p in [0, 1] with at most one placement on
every wedge (HiGHS through ``scipy.optimize.linprog``). A region covers 4 wedges per tile, so
it covers at most 4 · floor(LP) wedges, and never more than 4 · floor(coverable / 4), where
coverable counts its wedges that some placement covers (a "dead" wedge never is).

The bound is what the coverage figures are measured against: ``gap = (bound - covered) /
bound`` says how much better any tiler could possibly do.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.model import Candidates, candidates


@dataclass(frozen=True)
class CoverageBound:
    """``bound_wedges``: no tiling covers more; per region (label order) the LP value, the
    coverable wedge count and the region's bound; ``lp_wedges`` = 4 · LP before rounding."""

    bound_wedges: int
    lp_wedges: float
    free_wedges: int
    regions: tuple[dict, ...]
    wall_time_s: float

    def gap(self, covered_wedges: int) -> float:
        """(bound - covered) / bound: the share of the bound a tiling leaves on the table."""
        if not self.bound_wedges:
            return 0.0
        return (self.bound_wedges - covered_wedges) / self.bound_wedges


def packing_lp(wedges: np.ndarray) -> float:
    """The LP relaxation of packing the placements ``wedges`` (k, 4): the most placements,
    each in [0, 1], with at most one on every wedge. No packing has more (a valid bound)."""
    from scipy.optimize import linprog
    from scipy.sparse import csr_matrix

    if len(wedges) == 0:
        return 0.0
    wedge_ids, col = np.unique(wedges.ravel(), return_inverse=True)
    a = csr_matrix((np.ones(wedges.size), (col, np.repeat(np.arange(len(wedges)), 4))),
                   shape=(len(wedge_ids), len(wedges)))
    res = linprog(-np.ones(len(wedges)), A_ub=a, b_ub=np.ones(len(wedge_ids)), bounds=(0, 1),
                  method="highs")
    if res.status != 0:  # cannot happen for a bounded packing LP; stay a valid bound
        return float(len(wedges))
    return float(-res.fun)


def coverage_bound(ws: Workspace, cand: Candidates | None = None) -> CoverageBound:
    t0 = time.perf_counter()
    cand = candidates(ws) if cand is None else cand
    labels, k = ws.regions()
    flat = labels.ravel()
    region_of_cand = flat[cand.wedges[:, 0]] if len(cand) else np.zeros(0, dtype=np.int64)
    coverable = np.zeros(ws.free.size, dtype=bool)
    coverable[cand.wedges.ravel()] = True
    records, total, lp_total = [], 0, 0.0
    for r in range(1, k + 1):
        rows = np.flatnonzero(region_of_cand == r)
        n_cov = int((coverable & (flat == r)).sum())
        free_r = int((flat == r).sum())
        if len(rows) == 0:
            records.append({"region": r, "free_wedges": free_r, "coverable_wedges": n_cov,
                            "lp_tiles": 0.0, "bound_wedges": 0})
            continue
        lp = packing_lp(cand.wedges[rows])
        bound = 4 * min(math.floor(lp + 1e-6), n_cov // 4)
        records.append({"region": r, "free_wedges": free_r, "coverable_wedges": n_cov,
                        "lp_tiles": lp, "bound_wedges": bound})
        total += bound
        lp_total += 4 * lp
    return CoverageBound(int(total), lp_total, ws.n_free, tuple(records),
                         time.perf_counter() - t0)
