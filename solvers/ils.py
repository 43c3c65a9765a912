"""Iterated local search, compiled with numba: the strong licence-free heuristic.

One local search with four move kinds, all exact for asymmetric costs, on the closed-tour
form of the problem (so open paths and fixed starts need no special case):

* 2-opt: two arcs replaced so that a stretch of the tour turns around; the cost of the arcs
  inside it turning round is read from prefix sums of (backward - forward) arc costs, kept
  lazily valid from the first position a change touched;
* Or-opt: a segment of 1..``segment_max`` nodes that begins or ends at the node moved next to
  a candidate, forwards or reversed;
* or-3opt (segment insertion): arcs a -> succ(a), pred(c) -> c, e -> succ(e) replaced by
  a -> c, e -> succ(a), pred(c) -> succ(e): the block c..e moves, unreversed, after a;
* on an open path with a free start, the dummy node (the cut) moves to the tour's most
  expensive arc.

Moves are drawn from neighbour lists (the ``neighbours`` cheapest successors and
predecessors of each node, sorted) with the gain criterion (a new arc must be cheaper than
the arc it replaces) and don't-look bits (a queue of nodes whose surroundings changed). The
search then repeats: a kick (``kick_swaps`` random double bridges near each other: two
adjacent blocks of 1..``window`` positions change places), a local search from the nodes
the kick touched, and the round is kept when the tour is no worse, undone otherwise (every
change is a reversal of a position range, so undoing replays them backwards).

Sparse problems (``SparseProblem``): the moves use only arcs in a hash table of the
candidate arcs, their reverses and the arcs between nodes up to ``window`` + 1 apart on the
start tour (both directions), priced once by ``pair_cost`` (O(n (k + window)) arcs); a kick
is drawn until all its new arcs are in the table.

Stopping: after ``kicks`` rounds, or at the time limit, checked between batches of rounds
(sized to about 1/50 of the limit), so it is honoured within a few milliseconds once the
kernels are compiled (numba caches them on disk after the first run on a machine; that
first run compiles for several seconds, counted against the limit). The same seed gives
the same tour when ``kicks`` stops the run; a run cut by the time limit depends on speed.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .closed_form import closed_form
from .problem import Problem
from .result import Outcome, Status
from .sparse import SparseProblem, sparse_closed_form

# Rounds without a time limit and kicks=None: this many per node (at least _MIN_KICKS).
KICKS_PER_NODE = 50
_MIN_KICKS = 2_000
# On asymmetric costs a 2-opt move turns at most this many positions round: pricing the
# turned arcs costs O(length) after each change, which made every kick O(m) at scale.
REVERSE_MAX = 1_000


def _kernel():
    from . import _ils_kernel

    return _ils_kernel


_WARM = False


def warm() -> float:
    """Load (or, on a machine's first run, compile) every kernel on a tiny problem; returns
    the seconds it took (0 once done in this process). ``auto`` calls it before it splits its
    budget, so the start-up cost is counted once and does not eat the search's share."""
    global _WARM
    if _WARM:
        return 0.0
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    p = Problem(rng.random((6, 6)))
    ils(p, rng=rng, kicks=4)
    ils_sparse(SparseProblem.from_dense(p, 3), rng=rng, kicks=4)
    _WARM = True
    return time.perf_counter() - t0


def _lists(d: np.ndarray, k: int, axis: int) -> np.ndarray:
    """The k cheapest successors (axis 1) or predecessors (axis 0) of each node, sorted."""
    m = d.shape[0]
    out = np.empty((m, k), dtype=np.int64)
    step = max(1, 4_000_000 // max(m, 1))
    for lo in range(0, m, step):
        hi = min(m, lo + step)
        block = np.array(d[lo:hi] if axis == 1 else d[:, lo:hi].T, dtype=float)
        block[np.arange(hi - lo), np.arange(lo, hi)] = np.inf
        if k < m - 1:
            part = np.argpartition(block, k, axis=1)[:, :k]
        else:
            part = np.argsort(block, axis=1, kind="stable")[:, :k]
        vals = np.take_along_axis(block, part, axis=1)
        order = np.argsort(vals, axis=1, kind="stable")
        out[lo:hi] = np.take_along_axis(part, order, axis=1)
    return out


def _reverse_lists(nb: np.ndarray, cost: np.ndarray, k: int, m: int) -> np.ndarray:
    """Predecessor lists from successor lists: for each node its k cheapest listed arcs in."""
    src = np.repeat(np.arange(m), nb.shape[1])
    dst = nb.ravel()
    c = cost.ravel()
    ok = dst >= 0
    src, dst, c = src[ok], dst[ok], c[ok]
    order = np.lexsort((c, dst))
    src, dst = src[order], dst[order]
    starts = np.searchsorted(dst, np.arange(m + 1))
    rank = np.arange(dst.size) - starts[dst]
    keep = rank < k
    out = np.full((m, max(k, 1)), -1, dtype=np.int64)
    out[dst[keep], rank[keep]] = src[keep]
    return out


class _State:
    """The arrays the kernels share (see ``solvers._ils_kernel``)."""

    def __init__(self, cs, tour: np.ndarray, out_nb, in_nb, pk, seed: int, tol: float):
        m = len(tour)
        self.cs, self.out_nb, self.in_nb, self.pk = cs, out_nb, in_nb, pk
        self.t = np.ascontiguousarray(tour, dtype=np.int64)
        self.pos = np.empty(m, dtype=np.int64)
        self.pos[self.t] = np.arange(m)
        self.G = np.zeros(m + 1)
        self.iv = np.zeros(8, dtype=np.int64)
        self.fv = np.zeros(3)
        self.queue = np.empty(m, dtype=np.int64)
        self.inq = np.zeros(m, dtype=np.uint8)
        self.jour = np.zeros((max(1000, 8 * m), 2), dtype=np.int64)
        self.rs = np.array([(seed * 0x9E3779B97F4A7C15 + 0x632BE59BD9B4E019) % 2**64 or 1],
                           dtype=np.uint64)
        self.fv[2] = tol

    def queue_all(self, order: np.ndarray) -> None:
        m = len(self.t)
        self.queue[:] = order
        self.inq[:] = 1
        self.iv[1], self.iv[2], self.iv[3] = 0, 0, m

    def local_search(self, max_moves: int) -> int:
        k = _kernel()
        return int(k.local_search(self.cs, self.t, self.pos, self.G, self.iv, self.fv,
                                  self.queue, self.inq, self.jour, self.out_nb, self.in_nb,
                                  self.pk, max_moves, False))

    def kicks(self, best_t: np.ndarray, n: int) -> None:
        _kernel().ils(self.cs, self.t, self.pos, self.G, self.iv, self.fv, self.queue,
                      self.inq, self.jour, self.out_nb, self.in_nb, self.pk, self.rs, best_t, n)


class _Table:
    """A sparse problem's arc table, grown by the arcs the local search missed: after each
    kernel call the missed arcs are priced (``pair``), added, and the nodes around them
    queued again, so a move that needed an arc outside the table is looked at again."""

    def __init__(self, keys: np.ndarray, vals: np.ndarray, n: int, m: int, pair) -> None:
        self.keys, self.vals, self.n, self.m, self.pair = keys, vals, n, m, pair
        self.priced = 0

    def refresh(self, st: _State) -> int:
        d, _, _, meta, miss = st.cs
        count = int(miss[0])
        if count == 0:
            return 0
        k, m = _kernel(), self.m
        key = miss[2:2 + count]
        miss[0] = 0
        # with its reverse: the table stays closed under reversal, as a symmetric 2-opt move
        # turns tour arcs round (an unknown tour arc would price a removal at -inf)
        key = np.unique(np.concatenate([key, (key % m) * m + key // m]))
        src, dst = key // m, key % m
        cost = np.asarray(self.pair(src, dst), dtype=float)
        if 2 * (self.n + key.size) > self.keys.size:  # grow to a load of at most 1/4
            old = self.keys >= 0
            allk = np.concatenate([self.keys[old], key])
            allv = np.concatenate([self.vals[old], cost])
            bits = max(4, int(math.ceil(math.log2(4 * allk.size))))
            self.keys, self.vals = k.build_table(allk // m, allk % m, allv, m, bits)
            meta[2] = (1 << bits) - 1
            st.cs = (d, self.keys, self.vals, meta, miss)
        else:
            k.table_insert(self.keys, self.vals, src, dst, cost, m)
        self.n += key.size
        self.priced += key.size
        ends = np.concatenate([src, dst])
        p = st.pos[ends]
        around = np.concatenate([ends, st.t[(p + 1) % m], st.t[(p - 1) % m]])
        k.queue_nodes(st.queue, st.inq, st.iv, np.unique(around))
        return key.size


def _run(cs, m: int, tour: np.ndarray, out_nb, in_nb, *, symmetric: bool, dummy: int | None,
         segment_max: int, window: int, or3opt: bool, kick_swaps: int, reverse_max: int,
         kicks: int | None, deadline, rng: np.random.Generator, exact_cost,
         table: _Table | None = None) -> tuple[np.ndarray, dict]:
    pk = np.array([int(symmetric), -1 if dummy is None else dummy, segment_max, window,
                   int(or3opt), kick_swaps, max(2, min(reverse_max, m))], dtype=np.int64)
    start_cost = exact_cost(tour)
    tol = 1e-9 * max(start_cost / max(m, 1), 1e-300)
    st = _State(cs, tour, out_nb, in_nb, pk, int(rng.integers(1, 2**62)), tol)
    st.fv[0] = start_cost
    st.queue_all(rng.permutation(m).astype(np.int64))
    timed_out = False
    budget = 200 if deadline is None else 20
    # the first local search, in batches of moves so that the deadline is checked
    while True:
        t0 = time.perf_counter()
        done = st.local_search(budget)
        priced = table.refresh(st) if table is not None else 0
        if st.iv[3] == 0 and done < budget and not priced:
            break
        if deadline is not None:
            now = time.perf_counter()
            if now >= deadline:
                timed_out = True
                break
            rate = done / max(now - t0, 1e-6)
            budget = int(min(max(20, rate * min(0.05, (deadline - now) / 2)), 1 << 30))
        else:
            budget = min(budget * 2, 1 << 30)
    st.fv[1] = st.fv[0]
    best_t = st.t.copy()
    ls_moves = int(st.iv[7])
    target = None if kicks is None and deadline is not None else (
        int(kicks) if kicks is not None else max(_MIN_KICKS, KICKS_PER_NODE * m))
    done = 0
    batch = 16
    if not timed_out and m >= 5:
        while target is None or done < target:
            n = batch if target is None else min(batch, target - done)
            t0 = time.perf_counter()
            st.kicks(best_t, n)
            if table is not None:
                table.refresh(st)
            done += n
            if deadline is not None:
                now = time.perf_counter()
                if now >= deadline:
                    timed_out = target is None or done < target
                    break
                rate = n / max(now - t0, 1e-6)
                left = deadline - now
                batch = int(max(1, min(rate * min(0.05, left / 2), 1 << 20)))
            else:
                batch = min(batch * 2, 4096)
    end_cost = exact_cost(best_t)
    info = {"start": start_cost, "end": end_cost, "kicks": done, "ls_moves": ls_moves,
            "timed_out": timed_out, "priced": 0 if table is None else table.priced}
    return best_t, info


def _message(note: str, info: dict, extra: str = "") -> str:
    cut = " (stopped by the time limit)" if info["timed_out"] else ""
    return (f"{note}{extra}first local search {info['ls_moves']} move(s); {info['kicks']} "
            f"kick(s){cut}; {info['start']:.6g} -> {info['end']:.6g}")


def ils(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
        kicks: int | None = None, neighbours: int = 10, segment_max: int = 3,
        window: int = 30, or3opt: bool = True, kick_swaps: int = 4,
        reverse_max: int = REVERSE_MAX) -> Outcome:
    """Iterated local search on a dense problem (see the module docstring)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    k = _kernel()
    cf = closed_form(problem)
    m = cf.m
    d = np.ascontiguousarray(cf.matrix, dtype=float)
    note = ""
    if init is None:
        first = cf.dummy if cf.dummy is not None else cf.anchor
        tour = k.nearest_tour(d, int(first))
        note = "started from nearest neighbour; "
    else:
        tour = cf.encode(init).astype(np.int64)
    kk = int(min(neighbours, max(m - 1, 1)))
    out_nb = _lists(d, kk, 1)
    in_nb = _lists(d, kk, 0)
    meta = np.array([1, m, 0, -1, -1], dtype=np.int64)
    cs = (d, np.zeros(1, dtype=np.int64), np.zeros(1), meta, np.zeros(2, dtype=np.int64))
    best, info = _run(cs, m, tour, out_nb, in_nb, symmetric=cf.symmetric, dummy=cf.dummy,
                      segment_max=int(segment_max), window=int(window), or3opt=bool(or3opt),
                      kick_swaps=int(kick_swaps), reverse_max=int(reverse_max), kicks=kicks,
                      deadline=deadline, rng=rng,
                      exact_cost=cf.tour_cost)
    status = Status.TIME_LIMIT if info["timed_out"] else Status.FEASIBLE
    return Outcome(cf.decode(best), status, message=_message(note, info))


def ils_sparse(problem: SparseProblem, *, init=None, time_limit=None,
               rng: np.random.Generator, kicks: int | None = None, neighbours: int = 10,
               segment_max: int = 3, window: int = 30, or3opt: bool = True,
               kick_swaps: int = 4, reverse_max: int = REVERSE_MAX) -> Outcome:
    """Iterated local search on a ``SparseProblem`` (moves on the candidate arcs only)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    k = _kernel()
    note = ""
    if init is None:
        from .sparse_construct import nearest

        init = nearest(problem, rng=rng, starts=1).order  # one walk: the search does the rest
        note = "started from sparse 'nearest' (one start); "
    cf = sparse_closed_form(problem)
    m = cf.m
    tour = cf.encode(init).astype(np.int64)
    nb = cf.nbr.copy()
    nc = cf.ncost.copy()
    nb[~np.isfinite(nc)] = -1
    kk = int(min(neighbours, nb.shape[1]))
    order = np.argsort(np.where(nb >= 0, nc, np.inf), axis=1, kind="stable")
    nb = np.take_along_axis(nb, order, axis=1)[:, :max(kk, 1)]
    nc = np.take_along_axis(nc, order, axis=1)[:, :max(kk, 1)]
    if cf.dummy is not None:  # the dummy is always listed (its arcs are free), kept first
        nb[cf.dummy] = -1
    out_nb = np.ascontiguousarray(nb)
    in_nb = _reverse_lists(out_nb, nc, max(kk, 1), m)
    # the table: listed arcs, their reverses, the start tour's arcs both ways
    src = np.repeat(np.arange(m), out_nb.shape[1])
    dst = out_nb.ravel()
    ok = dst >= 0
    src, dst = src[ok], dst[ok]
    # and the arcs between nodes up to ``window`` + 1 apart on the start tour, where the kicks
    # draw their new arcs
    reach = int(min(int(window) + 1, max(1, (m - 1) // 2)))
    near_s = np.tile(tour, reach)
    near_d = np.concatenate([np.roll(tour, -o) for o in range(1, reach + 1)])
    s_all = np.concatenate([src, dst, near_s, near_d])
    d_all = np.concatenate([dst, src, near_d, near_s])
    keep = s_all != d_all
    if cf.dummy is not None:
        keep &= (s_all != cf.dummy) & (d_all != cf.dummy)
    key = np.unique(s_all[keep] * m + d_all[keep])
    s_u, d_u = key // m, key % m
    cost = cf.pair(s_u, d_u)
    bits = max(4, int(math.ceil(math.log2(max(2 * key.size, 16)))))
    keys, vals = k.build_table(s_u, d_u, cost, m, bits)
    zcol = (problem.start if (not problem.closed and problem.start is not None) else -1)
    meta = np.array([0, m, (1 << bits) - 1, -1 if cf.dummy is None else cf.dummy, zcol],
                    dtype=np.int64)
    miss = np.zeros(2 + 4 * m + 1024, dtype=np.int64)
    miss[1] = 1  # note the arcs the local search misses (solvers._ils_tour._missed)
    cs = (np.zeros((1, 1)), keys, vals, meta, miss)
    table = _Table(keys, vals, int(key.size), m, cf.pair)
    # the table holds every arc's reverse too (key is sorted), so symmetry needs no pricing
    rev = np.searchsorted(key, d_u * m + s_u)
    symmetric = bool(np.array_equal(cost, cost[np.minimum(rev, key.size - 1)])
                     and np.array_equal(key[np.minimum(rev, key.size - 1)], d_u * m + s_u))
    best, info = _run(cs, m, tour, out_nb, in_nb, symmetric=symmetric, dummy=cf.dummy,
                      segment_max=int(segment_max), window=int(window), or3opt=bool(or3opt),
                      kick_swaps=int(kick_swaps), reverse_max=int(reverse_max), kicks=kicks,
                      deadline=deadline, rng=rng, exact_cost=cf.tour_cost, table=table)
    status = Status.TIME_LIMIT if info["timed_out"] else Status.FEASIBLE
    return Outcome(cf.decode(best), status,
                   message=_message(note, info, f"sparse (k = {problem.k}, {key.size} arcs "
                                                f"priced, {info['priced']} more on demand); "))
