"""Windowed CP-SAT re-tiling of large regions: fewer shape and heading changes at any scale.

The exact CP-SAT tiler (:func:`htetran_opt.tiling.cpsat.tile_cpsat`) minimises the shape
and heading changes between neighbouring tiles, but only on regions small enough for one
model. :func:`improve_windows` takes any tiling (in ``auto``: the coverage tiler's, of a
region above ``exact_max_tiles``) and re-solves it window by window with the same objective:

- windows are cell boxes of ``span`` x ``span`` cells laid at ``stride`` cells (they overlap),
  bottom row first, left to right, over the free cells' bounding box, ``passes`` times (the
  default 4 x 4 at stride 3 overlaps by one cell: a tile, whose blocks lie within 3 x 3 cells,
  that straddles two overlaps is never released; 5 x 5 at stride 3 releases every tile but
  cost twice the CPU time for a tenth more gain);
- the tiles whose four wedges all lie in the window are released; every other tile stays;
- CP-SAT re-covers exactly the released wedges (each by exactly one placement on them), so
  coverage never changes: every wedge covered before is covered after, by the same count of
  tiles, and the uncovered wedges stay uncovered;
- the objective counts, over edge-neighbouring wedges of different cells (and the wedge pairs
  inside a cell), ``shape_weight`` per pair whose tiles differ in shape and ``heading_weight``
  per pair whose tiles differ in heading (the B2 wedge's side, as ``tile_cpsat``), including
  the pairs between a released wedge and a fixed tile across the window border; pairs with an
  uncovered wedge cost nothing;
- the incumbent is the solver's hint, and a window's solution is kept only when its changes,
  recounted from the tiles, are strictly fewer;
- a window whose pairs already cost nothing is not solved, nor (on a later pass) one solved
  since the last change in or next to it.

Small windows are mostly solved to optimality in tens of milliseconds, large ones are not:
on a generated warehouse 4 x 4 windows gained more per CPU second than 5 x 5 to 12 x 12 ones
(``benchmarks/results/windows.md``, the sweep).

Deterministic: CP-SAT runs on one worker and stops on deterministic time
(``window_time_limit`` per window), the windows come in a fixed order, and ``seed`` is
CP-SAT's seed, so the same seed gives the same tiling. ``cap_s`` is a safety cap on this
process's CPU time for the whole pass; a run cut by it is flagged (``capped``) because where
it stopped depends on the machine.
"""

from __future__ import annotations

import time

import numpy as np

from htetran_opt.errors import TilingError
from htetran_opt.tiling.cpsat import _b2_heading, _neighbour_pairs, _solve
from htetran_opt.tiling.model import Candidates, Tiling, candidates, from_choice

N_TYPES = 20  # placements per cell: 5 shapes x 4 rotations
LINEARIZATION = 1  # CP-SAT's linearization_level for the window models


def tiling_changes(tiling: Tiling, shape_weight: int = 4, heading_weight: int = 1) -> dict:
    """The shape/heading-change objective of ``tiling`` (as :func:`improve_windows` counts
    it): ``{"objective", "shape_changes", "heading_changes"}`` over neighbouring wedge pairs
    both covered by tiles."""
    ws = tiling.workspace
    owner = np.full(ws.free.size, -1, dtype=np.int64)
    owner[np.asarray(tiling.wedges, dtype=np.int64)] = np.arange(len(tiling))[:, None]
    heading = np.asarray(tiling.wedges, dtype=np.int64)[:, 1] % 4 if len(tiling) else owner[:0]
    a, b = _neighbour_pairs(ws.free, ws.free.shape[1])
    oa, ob = owner[a], owner[b]
    both = (oa >= 0) & (ob >= 0)
    oa, ob = oa[both], ob[both]
    shape = int((tiling.morph[oa] != tiling.morph[ob]).sum())
    head = int((heading[oa] != heading[ob]).sum())
    return {"objective": shape_weight * shape + heading_weight * head,
            "shape_changes": shape, "heading_changes": head}


def candidate_rows(cand: Candidates, tiling: Tiling) -> np.ndarray:
    """The row of ``cand`` of every tile of ``tiling`` (a placement is its B1 wedge and type)."""
    key = cand.wedges[:, 0] * N_TYPES + cand.morph * 4 + cand.rot
    order = np.argsort(key, kind="stable")
    want = np.asarray(tiling.wedges, dtype=np.int64)[:, 0] * N_TYPES + (
        np.asarray(tiling.morph, dtype=np.int64) * 4 + np.asarray(tiling.rot, dtype=np.int64))
    pos = np.minimum(np.searchsorted(key[order], want), len(key) - 1)
    rows = order[pos] if len(key) else np.zeros(0, dtype=np.int64)
    if len(want) and not np.array_equal(key[rows], want):
        bad = int(np.flatnonzero(key[rows] != want)[0])
        raise TilingError(f"tile {bad} is not a placement on the workspace's free wedges")
    return rows.astype(np.int64)


def window_boxes(free: np.ndarray, span: int, stride: int) -> list[tuple[int, int, int, int]]:
    """Cell boxes (x0, y0, x1, y1), inclusive, ``span`` wide at ``stride`` over the bounding
    box of the free cells, bottom row first; the last row and column reach the box's edge."""
    if span < 2 or stride < 1:
        raise TilingError(f"window span {span} must be >= 2 and stride {stride} >= 1")
    cy, cx = np.nonzero(free.any(axis=2))
    if len(cx) == 0:
        return []

    def starts(lo, hi):
        last = max(lo, hi - span + 1)
        out = list(range(lo, last + 1, stride))
        if out[-1] != last:
            out.append(last)
        return out

    return [(x, y, x + span - 1, y + span - 1)
            for y in starts(int(cy.min()), int(cy.max()))
            for x in starts(int(cx.min()), int(cx.max()))]


def improve_windows(tiling: Tiling, *, span: int = 4, stride: int = 3, passes: int = 1,
                    window_time_limit: float = 0.02, cap_s: float = 120.0, seed: int = 0,
                    shape_weight: int = 4, heading_weight: int = 1) -> Tiling:
    """Re-solve ``tiling`` window by window (see the module docstring); the same tiles'
    wedges covered, with the shape/heading-change objective never higher. The result's
    ``stats["windows"]`` records the windows solved and improved, the objective before and
    after, the CPU time and whether ``cap_s`` cut the pass (``capped``)."""
    c0, t0 = time.process_time(), time.perf_counter()
    ws = tiling.workspace
    ny, nx, _ = ws.free.shape
    cand = candidates(ws)
    chosen = candidate_rows(cand, tiling)
    heading = _b2_heading(cand)
    owner = np.full(ws.free.size, -1, dtype=np.int64)  # wedge -> candidate row covering it
    owner[cand.wedges[chosen]] = chosen[:, None]
    pa, pb = _neighbour_pairs(ws.free, nx)
    cell_key = cand.offset[:, 1] * nx + cand.offset[:, 0]  # offset = B1's cell
    by_cell = np.argsort(cell_key, kind="stable")
    sorted_key = cell_key[by_cell]
    weights = ((cand.morph, shape_weight, 5), (heading, heading_weight, 4))
    before = tiling_changes(tiling, shape_weight, heading_weight)
    info = {"span": span, "stride": stride, "passes": passes,
            "window_time_limit": window_time_limit, "windows": 0, "optimal": 0, "improved": 0,
            "objective_before": before["objective"], "capped": False}
    boxes = window_boxes(ws.free, span, stride)
    stamp = np.zeros((ny, nx), dtype=np.int64)  # the last improvement that changed a cell
    solved_at = {}  # box -> the improvement count when it was last solved (or skipped)
    for _ in range(passes):
        for box in boxes:
            x0, y0, x1, y1 = box[0], box[1], min(box[2], nx - 1), min(box[3], ny - 1)
            # a window solved since the last change in or next to it would give the same
            if box in solved_at and stamp[max(0, y0 - 1):y1 + 2, max(0, x0 - 1):x1 + 2].max(
                    ) <= solved_at[box]:
                continue
            if time.process_time() - c0 > cap_s:
                info["capped"] = True
                break
            solved_at[box] = info["improved"]
            inwin = np.zeros(ws.free.size, dtype=bool)
            inwin.reshape(ny, nx, 4)[y0:y1 + 1, x0:x1 + 1] = True
            tiles = np.unique(owner[inwin & (owner >= 0)])
            released = tiles[inwin[cand.wedges[tiles]].all(axis=1)]
            if len(released) < 2:
                continue
            rel = np.zeros(ws.free.size, dtype=bool)
            rel[cand.wedges[released].ravel()] = True
            sel = rel[pa] | rel[pb]
            a, b = pa[sel], pb[sel]
            old = _local_score(owner, a, b, weights)
            if old == 0:  # nothing to gain
                continue
            rows = np.concatenate([by_cell[np.searchsorted(sorted_key, y * nx + x0):
                                           np.searchsorted(sorted_key, y * nx + x1, "right")]
                                   for y in range(y0, y1 + 1)])
            local = rows[rel[cand.wedges[rows]].all(axis=1)]
            picked, optimal = _solve_window(cand, local, released, rel, owner, a, b, weights,
                                            window_time_limit, seed)
            info["windows"] += 1
            info["optimal"] += int(optimal)
            if picked is None:
                continue
            trial = owner.copy()
            trial[cand.wedges[released]] = -1
            trial[cand.wedges[picked]] = picked[:, None]
            if not np.array_equal(trial >= 0, owner >= 0) or \
                    _local_score(trial, a, b, weights) >= old:
                continue
            owner = trial
            chosen = np.concatenate([chosen[~np.isin(chosen, released)], picked])
            info["improved"] += 1
            stamp[y0:y1 + 1, x0:x1 + 1] = info["improved"]
            solved_at[box] = info["improved"]
        if info["capped"]:
            break
    out = from_choice(ws, cand, chosen, tiling.method, dict(tiling.stats))
    after = tiling_changes(out, shape_weight, heading_weight)
    info.update({"objective_after": after["objective"],
                 "shape_changes_before": before["shape_changes"],
                 "shape_changes_after": after["shape_changes"],
                 "cpu_s": time.process_time() - c0, "wall_time_s": time.perf_counter() - t0})
    out.stats["windows"] = info
    return out


def _local_score(owner, a, b, weights) -> int:
    oa, ob = owner[a], owner[b]
    both = (oa >= 0) & (ob >= 0)
    oa, ob = oa[both], ob[both]
    return int(sum(w * int((vals[oa] != vals[ob]).sum()) for vals, w, _ in weights if w))


def _solve_window(cand, local, released, rel, owner, a, b, weights, time_limit, seed):
    """CP-SAT: exactly one of the ``local`` rows on every released wedge, fewest weighted
    changes over the pairs (a, b); the rows picked, or None."""
    from ortools.sat.python import cp_model

    model = cp_model.CpModel()
    x = [model.new_bool_var("") for _ in range(len(local))]
    by_wedge: dict[int, list[int]] = {}
    for i, ws4 in enumerate(cand.wedges[local].tolist()):
        for w in ws4:
            by_wedge.setdefault(w, []).append(i)
    for w in np.flatnonzero(rel).tolist():
        model.add_exactly_one([x[i] for i in by_wedge[w]])
    for xi, v in zip(x, np.isin(local, released).tolist(), strict=True):
        model.add_hint(xi, v)
    obj_vars, obj_coefs, constant = [], [], 0
    for vals, weight, _ in weights:
        if not weight:
            continue
        lv = vals[local].tolist()
        # per released wedge: value -> the placements on it with that value
        ind: dict[int, dict[int, list]] = {}
        for w, rows in by_wedge.items():
            groups: dict[int, list] = {}
            for i in rows:
                groups.setdefault(lv[i], []).append(x[i])
            ind[w] = groups
        val_of = vals[np.maximum(owner, 0)]
        for p, q in zip(a.tolist(), b.tolist(), strict=True):
            if rel[p] and rel[q]:
                diff = model.new_bool_var("")
                for v, on_p in ind[p].items():
                    on_q = ind[q].get(v, [])
                    model.add(cp_model.LinearExpr.weighted_sum(
                        on_p + on_q + [diff], [1] * len(on_p) + [-1] * len(on_q) + [-1]) <= 0)
                model.add_hint(diff, bool(val_of[p] != val_of[q]))
                obj_vars.append(diff)
                obj_coefs.append(weight)
            else:  # one side is a fixed tile (or uncovered: no cost)
                free_side, fixed = (p, q) if rel[p] else (q, p)
                if owner[fixed] < 0:
                    continue
                same = ind[free_side].get(int(val_of[fixed]), [])  # weight * (1 - sum(same))
                constant += weight
                obj_vars += same
                obj_coefs += [-weight] * len(same)
    model.minimize(cp_model.LinearExpr.weighted_sum(obj_vars, obj_coefs) + constant)
    picked, info = _solve(model, x, time_limit, seed, 1, LINEARIZATION)
    return (None if picked is None else local[picked]), info["status"] == "OPTIMAL"
