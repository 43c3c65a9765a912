"""Tilers on OR-Tools CP-SAT: optimising exact cover, and maximum coverage.

Exact: one Bool per placement, exactly one per free wedge; the objective counts shape
changes across neighbouring wedges of different tiles (the later tour pays an energy for
every change of shape between neighbours), plus a small weight on heading changes, through
difference indicators whose LP is tight enough to prove the optimum of rooms of about 100
tiles (:func:`_change_terms`); an exact cover found first is the optimisation's hint.
Coverage: at most one per wedge, maximise the covered wedges.

Reproducibility: CP-SAT runs single-threaded by default (``workers=1``) and stops on
*deterministic* time (``time_limit`` is in CP-SAT's deterministic units, about a second each
on these machines), so the same seed gives the same tiling whatever the load. Several workers
are opt-in: even with ``interleave_search`` they were seen to return a different tiling under
load (OR-Tools 9.15).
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
               cand: Candidates | None = None, linearization: int = 2) -> Tiling:
    """Exact cover that prefers neighbouring tiles of equal shape and heading.

    CP-SAT first finds any exact cover (no objective), the hint of the optimisation, which
    gets the rest of ``time_limit`` (at least 5 % of it); should it find no solution in that
    time, the first cover is the result (``stats["kept_first_cover"]``, objective None).
    ``linearization``: CP-SAT's ``linearization_level`` of the optimisation; 2 (default)
    keeps the LP of the difference indicators (:func:`_change_terms`), with CP-SAT's extra
    cuts off (``cut_level`` 0: they slowed the proofs 2-5x here). That proves scenario1 and
    scenario2 optimal in 0.3 and 0.6 deterministic units; the former formulation at level 1
    proved neither in 5."""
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
    # an exact cover first (no objective: found in a small share of the time), the hint of
    # the optimisation, which then starts from a tiling however large the model
    chosen, info = _solve(model, x, time_limit, seed, workers, 1)
    if chosen is not None and (shape_weight or heading_weight):
        cover = info
        terms, indicators = _change_terms(model, x, by_wedge, cand, ws.free, shape_weight,
                                          heading_weight)
        model.Minimize(sum(terms))
        _hint(model, x, indicators, chosen, len(cand))
        left = max(float(time_limit) - cover["deterministic_time"], 0.05 * float(time_limit))
        got, info = _solve(model, x, left, seed, workers, linearization, cuts=False)
        if got is not None:
            chosen = got
        else:  # no solution in its time (its hint not taken): the cover stays, said so
            info["kept_first_cover"] = True
        info["first_cover"] = {k: cover[k] for k in ("status", "wall_time_s",
                                                      "deterministic_time")}
        info["wall_time_s"] += cover["wall_time_s"]
        info["deterministic_time"] += cover["deterministic_time"]
    if chosen is None:
        raise TilingError(f"CP-SAT found no exact tiling ({info['status']} after "
                          f"{info['wall_time_s']:.1f} s)")
    return from_choice(ws, cand, chosen, "cpsat", info)


def _change_terms(model, x, by_wedge, cand: Candidates, free: np.ndarray, shape_weight: int,
                  heading_weight: int):
    """The objective's terms and its indicators ``(t, rows on a, rows on b)``: per
    neighbouring wedge pair (a, b), ``weight`` x [a's shape (heading) is not b's], as a sum of
    *difference indicators* t_v >= s_a(v) - s_b(v), one per value v that a can take (s_w(v):
    the placements on wedge w with value v; exactly one is chosen). In an exact cover the
    positive parts of a pair are all 0 or a single 1, so at the optimum its t add up to the
    change; in the LP they add up to half the L1 distance of the two wedges' value
    distributions, a far tighter bound than one indicator above every difference."""
    a, b = _neighbour_pairs(free, free.shape[1])
    heading = _b2_heading(cand)
    terms, indicators = [], []
    for values, weight, levels in ((cand.morph, shape_weight, len(MORPHOLOGIES)),
                                   (heading, heading_weight, 4)):
        if not weight:
            continue
        groups: dict[tuple[int, int], np.ndarray] = {}  # (wedge, value) -> placement rows

        def group(w, v, values=values, groups=groups):
            if (w, v) not in groups:
                groups[(w, v)] = np.array([i for i in by_wedge[w] if values[i] == v],
                                          dtype=np.int64)
            return groups[(w, v)]

        for wa, wb in zip(a.tolist(), b.tolist(), strict=True):
            for v in range(levels):
                on_a = group(wa, v)
                if not len(on_a):  # s_a(v) = 0: no positive part
                    continue
                on_b = group(wb, v)
                if not len(on_b):  # the positive part is s_a(v) itself
                    terms.append(weight * sum(x[i] for i in on_a.tolist()))
                    continue
                t = model.NewBoolVar("")
                model.Add(sum(x[i] for i in on_a.tolist())
                          - sum(x[i] for i in on_b.tolist()) <= t)
                terms.append(weight * t)
                indicators.append((t, on_a, on_b))
    return terms, indicators


def _hint(model, x, indicators, chosen: np.ndarray, n: int) -> None:
    """Hint the placements ``chosen`` (every other 0) and each indicator at its value there."""
    on = np.zeros(n, dtype=np.int64)
    on[chosen] = 1
    model.clear_hints()
    for var, v in zip(x, on.tolist(), strict=True):
        model.AddHint(var, v)
    for t, on_a, on_b in indicators:
        model.AddHint(t, max(0, int(on[on_a].sum() - on[on_b].sum())))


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


def _solve(model, x, time_limit, seed, workers, linearization: int = 1, cuts: bool = True):
    """Solve on one worker (by default) and deterministic time; ``cuts=False``: no cuts
    beyond the LP of the model (CP-SAT's ``cut_level`` 0)."""
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    params = solver.parameters
    params.linearization_level = int(linearization)
    if not cuts:
        params.cut_level = 0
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
        "deterministic_time": solver.deterministic_time,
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
