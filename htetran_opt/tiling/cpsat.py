"""Tilers on OR-Tools CP-SAT: optimising exact cover, and maximum coverage.

Exact: one Bool per placement, exactly one per free wedge; the objective counts shape
changes across neighbouring wedges of different tiles (the later tour pays an energy for
every change of shape between neighbours), plus a small weight on heading changes.
Coverage: at most one per wedge, maximise the covered wedges.

Reproducibility: CP-SAT runs single-threaded by default (``workers=1``) and stops on
*deterministic* time (``time_limit`` is in CP-SAT's deterministic units, about a second each
on these machines), so the same seed gives the same tiling whatever the load. Several workers
find better objectives (scenario2: 96 against 107 shape/heading changes) but even with
``interleave_search`` they were seen to return a different tiling under load (OR-Tools
9.15), so they are opt-in.
A wall-clock cap of ``3 * time_limit + 10`` s guards against pathological models; a run cut by
it is flagged in the stats (``wall_capped``) because it is no longer reproducible.
"""

from __future__ import annotations

import time

import numpy as np

from htetran_opt.errors import TilingError
from htetran_opt.limits import seed32
from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.tiling.model import Candidates, Tiling, candidates, from_choice
from solvers.stop import shield


def _neighbour_pairs(mask: np.ndarray, nx: int) -> tuple[np.ndarray, np.ndarray]:
    """Edge-adjacent pairs of wedges in ``mask`` that lie in different cells."""
    ny = mask.shape[0]
    ids = np.arange(mask.size).reshape(mask.shape)
    a = [ids[1:, :, 0][mask[1:, :, 0] & mask[:-1, :, 2]]]
    b = [ids[:-1, :, 2][mask[1:, :, 0] & mask[:-1, :, 2]]]
    a.append(ids[:, :-1, 1][mask[:, :-1, 1] & mask[:, 1:, 3]])
    b.append(ids[:, 1:, 3][mask[:, :-1, 1] & mask[:, 1:, 3]])
    for d in range(4):  # inside a cell, d ~ d+1 (two tiles may share a cell)
        m = mask[:, :, d] & mask[:, :, (d + 1) % 4]
        a.append(ids[:, :, d][m])
        b.append(ids[:, :, (d + 1) % 4][m])
    del ny
    return np.concatenate(a), np.concatenate(b)


def tile_cpsat(ws: Workspace, *, time_limit: float = 5.0, seed: int = 0, workers: int = 1,
               shape_weight: int = 4, heading_weight: int = 1,
               morphologies: tuple[str, ...] | None = None,
               cand: Candidates | None = None) -> Tiling:
    """Exact cover that prefers neighbouring tiles of equal shape and heading."""
    from ortools.sat.python import cp_model

    cand = candidates(ws, morphologies=morphologies) if cand is None else cand
    free_ids = np.flatnonzero(ws.free.ravel())
    n_w = ws.free.size
    model = cp_model.CpModel()
    x = [model.NewBoolVar(f"p{i}") for i in range(len(cand))]
    by_wedge: list[list[int]] = [[] for _ in range(n_w)]
    for i, ws4 in enumerate(cand.wedges):
        for w in ws4:
            by_wedge[w].append(i)
    for w in free_ids:
        if not by_wedge[w]:
            raise TilingError(f"wedge {tuple(int(v) for v in ws.wedge_of(w))} has no placement: "
                              "no exact tiling (use the coverage tiler)")
        model.AddExactlyOne(x[i] for i in by_wedge[w])
    objective = []
    if shape_weight or heading_weight:
        heading = _b2_heading(cand)
        a, b = _neighbour_pairs(ws.free, ws.free.shape[1])

        def indicator(w, values, v):
            return sum(x[i] for i in by_wedge[w] if values[i] == v)

        for wa, wb in zip(a.tolist(), b.tolist(), strict=True):
            for values, weight, levels in (
                (cand.morph, shape_weight, len(MORPHOLOGIES)), (heading, heading_weight, 4)
            ):
                if not weight:
                    continue
                diff = model.NewBoolVar("")
                for v in range(levels):
                    model.Add(indicator(wa, values, v) - indicator(wb, values, v) <= diff)
                objective.append(weight * diff)
        model.Minimize(sum(objective))
    chosen, info = _solve(model, x, time_limit, seed, workers)
    if chosen is None:
        raise TilingError(f"CP-SAT found no exact tiling ({info['status']} after "
                          f"{info['wall_time_s']:.1f} s)")
    return from_choice(ws, cand, chosen, "cpsat", info)


def _b2_heading(cand: Candidates) -> np.ndarray:
    return cand.wedges[:, 1] % 4


def cover_max_cpsat(ws: Workspace, *, allowed: np.ndarray | None = None,
                    time_limit: float = 10.0, seed: int = 0, workers: int = 1,
                    hint: np.ndarray | None = None, cand: Candidates | None = None,
                    at_least: int | None = None, linearization: int = 1):
    """Maximum coverage of the free (and allowed) wedges; returns (chosen rows, info, cand).

    ``hint``: rows of a known packing (every other row is hinted 0); ``at_least``: only
    packings of that many placements count (a window repair asks for one more than it has, so
    a window that cannot gain is proved so instead of re-solved); ``linearization``: CP-SAT's
    ``linearization_level`` (2 adds the packing's LP cuts, which settles small windows fast)."""
    from ortools.sat.python import cp_model

    cand = candidates(ws, allowed) if cand is None else cand
    model = cp_model.CpModel()
    x = [model.NewBoolVar(f"p{i}") for i in range(len(cand))]
    by_wedge: dict[int, list[int]] = {}
    for i, ws4 in enumerate(cand.wedges):
        for w in ws4:
            by_wedge.setdefault(int(w), []).append(i)
    for rows in by_wedge.values():
        if len(rows) > 1:
            model.AddAtMostOne(x[i] for i in rows)
    if at_least is not None:
        model.Add(sum(x) >= int(at_least))
    model.Maximize(sum(x))
    if hint is not None:
        on = np.zeros(len(cand), dtype=bool)
        on[np.asarray(hint, dtype=np.int64)] = True
        for i, v in enumerate(on.tolist()):
            model.AddHint(x[i], v)
    return _solve(model, x, time_limit, seed, workers, linearization) + (cand,)


def _solve(model, x, time_limit, seed, workers, linearization: int = 1):
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    params = solver.parameters
    params.linearization_level = int(linearization)
    params.max_deterministic_time = float(time_limit)
    params.max_time_in_seconds = 3.0 * float(time_limit) + 10.0
    params.random_seed = seed32(seed)  # CP-SAT takes a 31-bit seed
    params.num_workers = int(workers)
    params.interleave_search = int(workers) > 1
    params.catch_sigint_signal = False  # Ctrl-C stops the search through the shield
    t0 = time.perf_counter()
    with shield(solver.StopSearch):
        status = solver.Solve(model)
    wall = time.perf_counter() - t0
    info = {
        "status": solver.StatusName(status),
        "wall_time_s": wall,
        "wall_capped": wall >= params.max_time_in_seconds * 0.99,
        "objective": solver.ObjectiveValue() if status in (cp_model.OPTIMAL, cp_model.FEASIBLE)
        else None,
        "bound": solver.BestObjectiveBound() if status in (cp_model.OPTIMAL, cp_model.FEASIBLE)
        else None,
    }
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None, info
    chosen = np.array([i for i, v in enumerate(x) if solver.BooleanValue(v)], dtype=np.int64)
    return chosen, info
