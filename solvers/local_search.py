"""2-opt and Or-opt local search on closed tours, exact for asymmetric costs, in numpy.

Both run on the closed-tour form of the problem (``solvers.closed_form``), so open paths and
fixed starts need no special case. Every round evaluates the whole neighbourhood as an
array (in row blocks, to bound memory), then applies a batch of improving moves that touch
disjoint stretches of the tour (their gains add up exactly), best first.

2-opt on an asymmetric matrix: reversing the segment t[i..j] changes the two boundary arcs
and turns every arc inside the segment around, so the gain includes the difference between
the segment's backward and forward costs, read from prefix sums of forward and backward arc
costs. Reversing the complement of the segment gives a different tour when costs are
asymmetric; that neighbourhood is evaluated too (only one such move is applied per round).
"""

from __future__ import annotations

import time

import numpy as np

from .closed_form import ClosedForm, closed_form
from .problem import Problem
from .result import Outcome, Status

# Row block size: a block of the move matrix holds about this many entries.
_BLOCK_ENTRIES = 2_000_000


def _tolerance(d: np.ndarray) -> float:
    return 1e-9 * max(float(d.max()), 1e-300)


def _blocks(rows: int, cols: int):
    step = max(1, _BLOCK_ENTRIES // max(cols, 1))
    for lo in range(0, rows, step):
        yield slice(lo, min(rows, lo + step))


def two_opt_round(d: np.ndarray, dt: np.ndarray, t: np.ndarray, symmetric: bool,
                  tol: float) -> tuple[np.ndarray, float]:
    """One round of 2-opt on tour ``t`` (``dt`` = ``d.T`` contiguous): (new tour, gain)."""
    m = len(t)
    if m < 4:
        return t, 0.0
    nxt = np.roll(t, -1)
    f = d[t, nxt]
    b = d[nxt, t]
    fp = np.concatenate([[0.0], np.cumsum(f)])
    bp = np.concatenate([[0.0], np.cumsum(b)])
    ii = np.arange(1, m - 1)
    jj = np.arange(2, m)
    a, ti = t[ii - 1], t[ii]
    tj, bj = t[jj], t[(jj + 1) % m]
    base_i = -f[ii - 1] + fp[ii] - bp[ii]
    base_j = -f[jj] + bp[jj] - fp[jj]
    base2_i = bp[ii] - fp[ii] - b[ii - 1]
    base2_j = fp[jj] - bp[jj] - b[jj]
    const2 = bp[m] - fp[m]
    best_a = np.empty(len(ii))
    arg_a = np.empty(len(ii), dtype=np.intp)
    best_b, move_b = 0.0, None
    for blk in _blocks(len(ii), len(jj)):
        invalid = jj[None, :] <= ii[blk, None]
        delta = d[np.ix_(a[blk], tj)] + d[np.ix_(ti[blk], bj)]
        delta += base_i[blk, None] + base_j[None, :]
        delta[invalid] = np.inf
        arg = np.argmin(delta, axis=1)
        arg_a[blk] = arg
        best_a[blk] = delta[np.arange(len(arg)), arg]
        if not symmetric:
            delta = dt[np.ix_(a[blk], tj)] + dt[np.ix_(ti[blk], bj)]
            delta += base2_i[blk, None] + base2_j[None, :] + const2
            delta[invalid] = np.inf
            k = int(np.argmin(delta))
            if delta.flat[k] < best_b:
                r, c = divmod(k, delta.shape[1])
                best_b, move_b = float(delta.flat[k]), (int(ii[blk][r]), int(jj[c]))
    improving = np.flatnonzero(best_a < -tol)
    best_single_a = float(best_a[improving].min()) if improving.size else 0.0
    if move_b is not None and best_b < -tol and best_b < best_single_a:
        i, j = move_b
        return np.concatenate([t[i:j + 1], t[:i][::-1], t[j + 1:][::-1]]), -best_b
    if not improving.size:
        return t, 0.0
    order = improving[np.argsort(best_a[improving], kind="stable")]
    used = np.zeros(m + 1, dtype=bool)
    t = t.copy()
    gain = 0.0
    for r in order:
        i, j = int(ii[r]), int(jj[arg_a[r]])
        if used[i - 1:j + 2].any():
            continue
        used[i - 1:j + 2] = True
        t[i:j + 1] = t[i:j + 1][::-1].copy()
        gain -= float(best_a[r])
    return t, gain


def or_opt_round(d: np.ndarray, dt: np.ndarray, t: np.ndarray, segment_max: int,
                 tol: float) -> tuple[np.ndarray, float]:
    """One round of Or-opt (segments of 1..segment_max, no reversal): (new tour, gain)."""
    m = len(t)
    pos = np.arange(m)
    nxt_t = np.roll(t, -1)
    base_q = -d[t, nxt_t]
    moves = []  # (delta, p, L, q)
    for seg in range(1, segment_max + 1):
        if m < seg + 2:
            break
        first = t
        last = t[(pos + seg - 1) % m]
        prev = t[(pos - 1) % m]
        after = t[(pos + seg) % m]
        removal = d[prev, after] - d[prev, first] - d[last, after]
        for blk in _blocks(m, m):
            p = pos[blk]
            delta = dt[np.ix_(first[blk], t)] + d[np.ix_(last[blk], nxt_t)]
            delta += removal[blk, None] + base_q[None, :]
            off = (pos[None, :] - p[:, None]) % m
            delta[(off >= m - 1) | (off < seg)] = np.inf
            q = np.argmin(delta, axis=1)
            val = delta[np.arange(len(q)), q]
            good = np.flatnonzero(val < -tol)
            moves.extend((float(val[g]), int(p[g]), seg, int(q[g])) for g in good)
    if not moves:
        return t, 0.0
    moves.sort()
    used = np.zeros(m, dtype=bool)
    keys = np.arange(m, dtype=float)
    gain = 0.0
    for delta, p, seg, q in moves:
        touched = np.concatenate([(p - 1 + np.arange(seg + 2)) % m, [q, (q + 1) % m]])
        if used[touched].any():
            continue
        used[touched] = True
        keys[(p + np.arange(seg)) % m] = q + (np.arange(seg) + 1.0) / (seg + 1.0)
        gain -= delta
    return t[np.argsort(keys, kind="stable")], gain


def improve(cf: ClosedForm, tour: np.ndarray, moves: str, *, deadline: float | None = None,
            max_rounds: int | None = None, segment_max: int = 3) -> tuple[np.ndarray, int, bool]:
    """Run rounds of ``moves`` ("2opt" or "oropt") to a local optimum: (tour, rounds, timed out)."""
    d = cf.matrix
    dt = np.ascontiguousarray(d.T)
    tol = _tolerance(d)
    sym = cf.symmetric
    t = np.asarray(tour, dtype=np.intp)
    rounds = 0
    while max_rounds is None or rounds < max_rounds:
        if deadline is not None and time.perf_counter() >= deadline:
            return t, rounds, True
        if moves == "2opt":
            t, gain = two_opt_round(d, dt, t, sym, tol)
        else:
            t, gain = or_opt_round(d, dt, t, segment_max, tol)
        if gain <= 0.0:
            break
        rounds += 1
    return t, rounds, False


def _run(problem: Problem, init, time_limit, rng, moves: str, max_rounds, **kw) -> Outcome:
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    note = ""
    if init is None:
        from .construct import nearest

        init = nearest(problem, rng=rng).order
        note = "started from 'nearest'; "
    cf = closed_form(problem)
    before = cf.tour_cost(cf.encode(init))
    tour, rounds, timed_out = improve(cf, cf.encode(init), moves, deadline=deadline,
                                      max_rounds=max_rounds, **kw)
    after = cf.tour_cost(tour)
    status = Status.TIME_LIMIT if timed_out else Status.FEASIBLE
    return Outcome(cf.decode(tour), status,
                   message=f"{note}{rounds} improving round(s), {before:.6g} -> {after:.6g}")


def two_opt(problem: Problem, *, init=None, time_limit=None, rng, max_rounds=None) -> Outcome:
    """2-opt local search (see the module docstring); alone it starts from ``nearest``."""
    return _run(problem, init, time_limit, rng, "2opt", max_rounds)


def or_opt(problem: Problem, *, init=None, time_limit=None, rng, max_rounds=None,
           segment_max=3) -> Outcome:
    """Or-opt local search (see the module docstring); alone it starts from ``nearest``."""
    return _run(problem, init, time_limit, rng, "oropt", max_rounds, segment_max=int(segment_max))
