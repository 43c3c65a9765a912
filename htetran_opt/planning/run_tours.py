"""Tours re-ordered for the straight runs the robot drives without stopping.

A tour's time is not a sum of per-move prices: consecutive pure translations (same shape and
heading) along one line are driven as one profile without stopping at the tiles between
(``trajectories.runs``), which saves the speed-up and slow-down of every inner stop. The
objective's matrix (:mod:`htetran_opt.planning.objectives`) can only price a pure translation
half way between stopping and passing; here a tour is valued as it is driven:

    value = sum over moves of the move's stop-to-stop price
            - sum over straight runs of (the run's moves priced apart - the run priced as one)

(the prices of :class:`~htetran_opt.motion.pricing.MovePricing`, combined as the objective
combines them), and the tour is improved on that value by best-improvement 2-opt and or-opt
moves (segments of 1-3 tiles, either way round), all candidates of a step valued at once. The
first tile stays first. Deterministic: no random choices.
"""

from __future__ import annotations

import numpy as np

from htetran_opt.model.energy import wrap_angle
from htetran_opt.planning.objectives import _prices, combine

#: Regions above this many tiles are left as the solver toured them (candidates grow as n^2).
MAX_TILES = 150
#: Improving steps at most (each values every candidate at once).
MAX_STEPS = 200
#: Directions closer than this (sine of the angle) count as one line, as in trajectories.runs.
COLLINEAR_SIN = 1e-9


class RunValue:
    """The driven value of tours over the tiles ``sub`` under ``objective``."""

    def __init__(self, cost: np.ndarray, sub, pricing, objective: str, closed: bool):
        n = len(sub)
        self.n, self.closed, self.xy = n, closed, np.asarray(sub.xy, dtype=float)
        self.pricing, self.objective = pricing, objective
        src, dst = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
        turn = np.abs(wrap_angle(sub.heading[dst] - sub.heading[src]))
        pure = (sub.morph[src] == sub.morph[dst]) & (turn < 1e-9) & (src != dst)
        # a pure translation the matrix prices as the straight drive (not a detour or a
        # searched move): the moves that can join a run
        half = combine(objective, pricing, *_prices(pricing, sub, src, dst))
        flat = np.asarray(cost, dtype=float).ravel()
        straight = pure & np.isclose(flat, half, rtol=1e-9, atol=1e-12)
        stop = flat.copy()
        if straight.any():
            t, e = pricing.direct(sub, src[straight], dst[straight])
            stop[straight] = combine(objective, pricing, t, e)
        self.stop = stop.reshape(n, n)
        self.straight = straight.reshape(n, n)

    def __call__(self, orders: np.ndarray) -> np.ndarray:
        """Values (m,) of m tours ``orders`` (m, n)."""
        o = np.atleast_2d(orders)
        a = o if self.closed else o[:, :-1]
        b = np.roll(o, -1, axis=1) if self.closed else o[:, 1:]
        value = self.stop[a, b].sum(axis=1)
        s = self.straight[a, b]
        d = self.xy[b] - self.xy[a]
        length = np.hypot(d[..., 0], d[..., 1])
        u, v = d[:, :-1], d[:, 1:]
        cross = np.abs(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])
        joins = (s[:, :-1] & s[:, 1:] & (cross <= COLLINEAR_SIN * length[:, :-1] * length[:, 1:])
                 & ((u * v).sum(axis=-1) > 0.0))
        if not joins.any():
            return value
        # run labels: a move starts a new run unless it joins the one before
        m, k = s.shape
        new = np.ones((m, k), dtype=bool)
        new[:, 1:] = ~joins
        label = np.cumsum(new.ravel()) - 1
        in_run = np.zeros((m, k), dtype=bool)
        in_run[:, 1:] |= joins
        in_run[:, :-1] |= joins
        lab = label[in_run.ravel()]
        run_len = np.bincount(lab, weights=length[in_run])
        used = np.unique(lab)
        t_apart, e_apart = self.pricing.drive(length[in_run])
        apart = combine(self.objective, self.pricing, t_apart, e_apart)
        apart_sum = np.bincount(lab, weights=apart)[used]
        one = combine(self.objective, self.pricing, *self.pricing.drive(run_len[used]))
        row = np.repeat(np.arange(m), k)[in_run.ravel()]
        row_of_run = np.zeros(label[-1] + 1, dtype=np.int64)
        row_of_run[lab] = row
        return value - np.bincount(row_of_run[used], weights=apart_sum - one, minlength=m)


def _candidates(order: np.ndarray) -> np.ndarray:
    """Every 2-opt and or-opt neighbour of ``order`` keeping its first tile first."""
    n = order.size
    x = np.arange(n)[None, :]
    rows = []
    i, j = np.triu_indices(n, k=1)
    keep = (i >= 1) & (j - i >= 1)
    i, j = i[keep, None], j[keep, None]
    rows.append(np.where((x >= i) & (x <= j), i + j - x, x))  # 2-opt: reverse i..j
    for s in (1, 2, 3):
        for rev in (False, True):
            if rev and s == 1:
                continue
            ii, kk = np.meshgrid(np.arange(1, n - s + 1), np.arange(n), indexing="ij")
            ii, kk = ii.ravel()[:, None], kk.ravel()[:, None]
            fwd = kk >= ii + s  # insert the segment after position k, ahead of it
            back = kk < ii - 1
            ok = (fwd | back).ravel()
            ii, kk, fwd = ii[ok], kk[ok], fwd[ok]
            lo = np.where(fwd, kk - s + 1, kk + 1)  # where the segment lands
            off = x - lo
            seg = ii + (s - 1 - off if rev else off)
            pos_f = np.where(x < ii, x, np.where(x < lo, x + s, np.where(x <= kk, seg, x)))
            pos_b = np.where(x <= kk, x, np.where(x < lo + s, seg,
                                                  np.where(x < ii + s, x - s, x)))
            rows.append(np.where(fwd, pos_f, pos_b))
    return order[np.concatenate(rows)]


def refine(order, cost: np.ndarray, sub, pricing, objective: str, closed: bool
           ) -> tuple[list[int], float, float]:
    """The tour ``order`` (region-local indices) improved on its driven value; returns the
    new order and the value before and after. Regions above MAX_TILES are returned as they
    are."""
    order = np.asarray(order, dtype=np.int64)
    value = RunValue(cost, sub, pricing, objective, closed)
    start = best = float(value(order)[0])
    if order.size < 4 or order.size > MAX_TILES:
        return order.tolist(), start, best
    for _ in range(MAX_STEPS):
        cand = _candidates(order)
        vals = value(cand)
        k = int(np.argmin(vals))
        if vals[k] >= best - 1e-9 * max(1.0, abs(best)):
            break
        order, best = cand[k], float(vals[k])
    return order.tolist(), start, best


def refine_result(result, problem, sub, robot, objective: str, closed: bool):
    """``result`` (a solver's tour of the dense ``problem`` over the tiles ``sub``) with its
    order improved on the driven value (:func:`refine`), as a new ``solvers.Result`` whose
    cost is the new order's matrix cost and whose steps record the refinement."""
    from dataclasses import replace

    from htetran_opt.motion.pricing import MovePricing

    pricing = MovePricing.of(robot)
    order, before, after = refine(list(result.order), problem.cost, sub, pricing, objective,
                                  closed)
    if after >= before:
        return result
    cost = np.asarray(problem.cost, dtype=float)
    o = np.asarray(order)
    nxt = np.roll(o, -1) if closed else o[1:]
    matrix_cost = float(cost[o if closed else o[:-1], nxt].sum())
    step = {"solver": "runs", "status": "feasible", "cost": matrix_cost, "lower_bound": None,
            "wall_time_s": 0.0,
            "message": f"re-ordered for straight runs: driven value {before:.6g} -> {after:.6g}"}
    # a proof of the matrix optimum does not carry over to the re-ordered tour
    status = result.status if result.status.value != "optimal" else "feasible"
    return replace(result, order=tuple(order), cost=matrix_cost, status=status,
                   steps=(*result.steps, step),
                   message=(result.message + "; " if result.message else "") + step["message"])
