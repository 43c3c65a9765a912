"""LKH-3 on a ``SparseProblem`` by decomposition: partition, solve parts, stitch, polish.

A sparse problem (candidate lists + ``arc_costs``) is too large for one dense LKH matrix, so:

1. an initial order: ``init`` if given, else the sparse ``nearest`` (one start);
2. the order is cut into consecutive parts of at most ``part_size`` nodes (balanced sizes);
3. each part becomes a dense ATSP on its nodes (every arc priced by ``arc_costs``) whose
   path must start at the part's first node and end at its last: the arc last -> first costs
   0 and every other arc out of ``last`` or into ``first`` costs ``_BIG`` (10 x the part's
   dearest real arc, after scaling the real costs to integers <= ``_REAL_MAX_INT``), so the
   closed tour LKH finds is the path plus that arc. LKH runs through ``solvers.lkh.lkh`` (the
   size-chosen parameters, the child process, its time limit). A part's path replaces the
   initial one only when it keeps both ends and costs less (real costs); otherwise the initial
   path is kept and the message says so;
4. the paths are stitched in the initial order (the arcs between parts are unchanged, so
   ``start`` and open/closed are kept), then polished by the sparse ``ils`` for the rest of
   the budget -- unless ``polish=False``: then the stitched tour is returned as it is, a tour
   that no ``ils`` move touched.

The time limit covers everything (construction, pricing, LKH, polish): the parts share the
first ``_PARTS_SHARE`` of it (all of it but a reserve for the final pricing when
``polish=False``; each part gets what is left of that share over the parts left, its pricing
included; a part left with too little time keeps its initial path), the polish gets the rest.
A problem of at most ``part_size`` nodes is priced densely (``SparseProblem.to_dense``) and
solved by the dense ``lkh`` instead, said in the message.
"""

from __future__ import annotations

import time

import numpy as np

from .auto import final_reserve
from .lkh import _preprocess_estimate, lkh
from .problem import Problem
from .result import Outcome, Status
from .sparse import SparseProblem

_REAL_MAX_INT = 1e6  # the dearest real arc of a part, as an integer
_BIG = 10 * int(_REAL_MAX_INT)  # the arcs a part's path must not use (<= lkh.MAX_INT_COST)
_PARTS_SHARE = 0.7  # of the time limit, for the initial order and the parts
_MIN_LKH_S = 0.3  # a part with less LKH time than this (plus LKH's preprocessing) is skipped
_CHUNK_ARCS = 1 << 20  # arcs priced per arc_costs call when a part's matrix is filled


def _part_costs(problem: SparseProblem, nodes: np.ndarray) -> np.ndarray:
    """Real costs (L x L, float, diagonal 0) of every arc among ``nodes``, priced by
    ``arc_costs`` a block of rows at a time (about ``_CHUNK_ARCS`` arcs a call): the index
    arrays of one call over all L^2 arcs took ~1.5 GB at L = 5000, this needs ~L^2 floats."""
    n_loc = nodes.size
    real = np.zeros((n_loc, n_loc))
    rows = max(1, _CHUNK_ARCS // max(n_loc, 1))
    cols = np.arange(n_loc)
    for r0 in range(0, n_loc, rows):
        r1 = min(r0 + rows, n_loc)
        ii = np.repeat(np.arange(r0, r1), n_loc)
        jj = np.tile(cols, r1 - r0)
        off = ii != jj
        block = real[r0:r1].reshape(-1)  # a view: rows r0..r1-1, row-major as ii, jj
        block[off] = problem.arc_costs(nodes[ii[off]], nodes[jj[off]])
    return real


def _part_matrix(problem: SparseProblem, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real costs (L x L, float) and the integer ATSP whose tours are first..last paths."""
    n_loc = nodes.size
    real = _part_costs(problem, nodes)
    top = float(real.max())
    if top > 0:
        ints = real * (_REAL_MAX_INT / top)
        np.rint(ints, out=ints)
    else:
        ints = np.zeros_like(real)
    ints[n_loc - 1, :] = _BIG
    ints[:, 0] = _BIG
    ints[n_loc - 1, 0] = 0
    np.fill_diagonal(ints, 0)
    return real, ints


def _path_cost(real: np.ndarray, local: np.ndarray) -> float:
    return float(real[local[:-1], local[1:]].sum())


def lkh_sparse(problem: SparseProblem, *, init=None, time_limit=None, rng: np.random.Generator,
               runs: int = 10, max_trials: int | None = None, isolate: bool = True,
               part_size: int = 1000, polish: bool = True) -> Outcome:
    """LKH on a sparse problem: dense when n <= part_size, else by decomposition (above)."""
    t0 = time.perf_counter()
    limit = None if time_limit is None else float(time_limit)
    n = problem.n
    if n <= part_size:
        dense = problem.to_dense()
        took = time.perf_counter() - t0
        left = None if limit is None else max(limit - took, 1e-3)
        out = lkh(dense, time_limit=left, rng=rng, runs=runs, max_trials=max_trials,
                  isolate=isolate)
        return Outcome(out.order, out.status,
                       message=f"sparse problem of n = {n} <= part_size {part_size}: priced "
                               f"densely ({n * (n - 1)} arcs, {took:.2f} s) and solved by "
                               f"dense LKH, no decomposition; {out.message}")
    from .ils import ils_sparse
    from .sparse_construct import nearest

    if init is None:
        order = np.asarray(nearest(problem, rng=rng, starts=1).order, dtype=np.int64)
        how = "sparse nearest (one start)"
    else:
        order = np.asarray(problem.check_order(init), dtype=np.int64)
        how = "the given order"
    cost0 = problem.cost_of(order)
    parts = np.array_split(order, -(-n // int(part_size)))
    if limit is None:
        parts_end = None
    elif polish:
        parts_end = t0 + _PARTS_SHARE * limit
    else:  # less a reserve for pricing the stitched tour
        parts_end = t0 + limit - final_reserve(limit)
    notes: list[str] = []
    solved = improved = skipped = 0
    timed = False  # a part LKH stopped at its time limit
    lkh_s = 0.0
    new_parts = []
    for p, nodes in enumerate(parts):
        t_part = time.perf_counter()
        if nodes.size <= 3:  # both ends fixed: nothing to choose
            new_parts.append(nodes)
            notes.append(f"#{p + 1} {nodes.size} nodes: fixed")
            continue
        budget = None
        if parts_end is not None:
            budget = (parts_end - t_part) / (len(parts) - p)
            # pricing ~ L^2 arcs; skip before pricing when even LKH's start-up cannot fit
            if budget < _MIN_LKH_S + _preprocess_estimate(nodes.size):
                skipped += 1
                new_parts.append(nodes)
                notes.append(f"#{p + 1} {nodes.size} nodes: skipped ({max(budget, 0):.2g} s "
                             f"left)")
                continue
        real, ints = _part_matrix(problem, nodes)
        priced = time.perf_counter() - t_part
        left = None if budget is None else budget - priced
        if left is not None and left < _MIN_LKH_S + _preprocess_estimate(nodes.size):
            skipped += 1
            new_parts.append(nodes)
            notes.append(f"#{p + 1} {nodes.size} nodes: priced in {priced:.2f} s, LKH skipped "
                         f"({max(left, 0):.2g} s left)")
            continue
        t_lkh = time.perf_counter()
        out = lkh(Problem(ints, closed=True, start=0), time_limit=left, rng=rng, runs=runs,
                  max_trials=max_trials, isolate=isolate)
        lkh_s += time.perf_counter() - t_lkh
        solved += 1
        timed = timed or out.status is Status.TIME_LIMIT
        before = _path_cost(real, np.arange(nodes.size))
        local = np.asarray(out.order, dtype=np.int64) if out.order else None
        if out.status is Status.FAILED or local is None or local[-1] != nodes.size - 1:
            why = out.message if out.status is Status.FAILED else "path broke its ends"
            new_parts.append(nodes)
            notes.append(f"#{p + 1} {nodes.size} nodes: LKH gave no usable path ({why}); "
                         f"initial path kept")
            continue
        after = _path_cost(real, local)
        if after < before:
            improved += 1
            new_parts.append(nodes[local])
        else:
            new_parts.append(nodes)
        notes.append(f"#{p + 1} {nodes.size} nodes: {before:.6g} -> {min(after, before):.6g} "
                     f"({time.perf_counter() - t_part:.1f} s)")
    stitched = np.concatenate(new_parts)
    cost1 = problem.cost_of(stitched)
    sizes = sorted({int(q.size) for q in parts})
    size_txt = f"{sizes[0]}" if len(sizes) == 1 else f"{sizes[0]}-{sizes[-1]}"
    msg = (f"LKH by decomposition (n = {n} > part_size {part_size}): initial order by {how}, "
           f"cost {cost0:.6g}; {len(parts)} parts of {size_txt} nodes, each a dense ATSP "
           f"first -> last (arc last -> first forced), LKH runs={runs} on {solved} part(s) "
           f"({improved} improved, {skipped} skipped for time; {lkh_s:.1f} s in LKH): "
           f"{'; '.join(notes)}; stitched cost {cost1:.6g}")
    if not polish:
        status = Status.TIME_LIMIT if skipped or timed else Status.FEASIBLE
        return Outcome(tuple(int(v) for v in stitched), status,
                       message=f"{msg}; no polish (polish=False): cost {cost0:.6g} -> "
                               f"{cost1:.6g} (parts)")
    t_pol = time.perf_counter()
    if limit is None:
        pol_limit = None
    else:  # less a reserve for pricing and decoding the final tour
        pol_limit = max(t0 + limit - t_pol - final_reserve(limit), 1e-3)
    pol = ils_sparse(problem, init=tuple(int(v) for v in stitched), time_limit=pol_limit,
                     rng=rng)
    cost2 = problem.cost_of(pol.order)
    final = pol.order if cost2 <= cost1 else tuple(int(v) for v in stitched)
    msg += (f"; polish by sparse ils ({time.perf_counter() - t_pol:.1f} s): {pol.message}; "
            f"cost {cost0:.6g} -> {cost1:.6g} (parts) -> {min(cost1, cost2):.6g} (polish)")
    status = (Status.TIME_LIMIT if pol.status is Status.TIME_LIMIT or skipped or timed
              else Status.FEASIBLE)
    return Outcome(final, status, message=msg)
