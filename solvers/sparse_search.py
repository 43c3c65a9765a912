"""Or-opt and 2-opt on a ``SparseProblem``: candidate-list moves, don't-look bits, exact deltas.

Both run on the closed-tour form (``solvers.sparse.sparse_closed_form``), so open paths and
fixed starts need no special case, and both work in vectorised rounds like the dense search:
each round evaluates the moves of the *active* nodes only, O(active x k) numpy work plus one
``pair_cost`` call per kind of new arc, then applies a batch of improving moves that touch
disjoint stretches of the tour (their gains add up exactly), best first. A node stays active
while moves at it may improve; after a batch only the nodes at arcs that changed are
re-activated (don't-look bits). When no node is active one full pass over every node checks
the tour is a local optimum of the candidate neighbourhood; if it finds moves the rounds go
on. Every arc a move creates is priced with ``pair_cost`` and every tour arc is kept with its
exact forward and backward cost, so deltas are exact for asymmetric costs; a batch whose
realised gain is not positive is undone and the search stops, so the result is never worse
than its start. Since arc costs are >= 0, a move's second new arc is priced only while the
part already known can still gain (the gain criterion): this prunes, it never changes which
move is chosen, and it roughly halves the ``pair_cost`` calls.

Or-opt: a segment of 1..segment_max nodes starting at an active position moves, unreversed,
next to a candidate: after c for c in the list of its first node (new arc c -> first), or
before c for c in the list of its last node (new arc last -> c; a list arc). The arc c ->
first of the first kind is not a list arc (lists are directed): the lists of first stand in
for its predecessors, a good guess when costs are near-symmetric, and the move is priced
exactly either way. On an open path with a free start every node also lists the dummy node
(the path's cut: moves that end the path elsewhere or turn it around are in reach), and the
dummy itself is also moved to the tour's most expensive arc.

2-opt: for an active node a and each candidate c the four reversals that join a and c: the
arcs leaving a and c replaced by a -> c and succ(a) -> succ(c) (or the mirror c -> a,
succ(c) -> succ(a)), and the arcs entering them replaced by pred(a) -> pred(c) and a -> c (or
the mirror). A reversal turns the arcs inside the segment around; their change in cost is read
from prefix sums of (backward - forward) tour-arc costs, rebuilt after each batch, so the
asymmetric delta is exact. On symmetric costs the two mirrors cost the same and the shorter
segment is reversed. After a reversal only the four end nodes are re-activated even though,
with asymmetric costs, the reversed arcs changed cost too (the final full pass catches what
this misses).
"""

from __future__ import annotations

import bisect
import time

import numpy as np

from .result import Outcome, Status
from .sparse import SparseClosedForm, SparseProblem, sparse_closed_form


class _Tour:
    """A closed tour with positions and exact forward/backward arc costs per position."""

    def __init__(self, cf: SparseClosedForm, t: np.ndarray) -> None:
        self.cf = cf
        self.m = len(t)
        self._set(np.asarray(t, dtype=np.int64), None)

    def _set(self, t: np.ndarray, old: tuple[np.ndarray, np.ndarray, np.ndarray] | None):
        m = self.m
        nxt = np.roll(t, -1)
        if old is None:
            f = self.cf.pair(t, nxt)
            b = self.cf.pair(nxt, t)
        else:
            osucc, of, ob = old
            f = np.empty(m)
            b = np.empty(m)
            same = osucc[t] == nxt
            rev = ~same & (osucc[nxt] == t)
            new = ~(same | rev)
            f[same], b[same] = of[t[same]], ob[t[same]]
            f[rev], b[rev] = ob[nxt[rev]], of[nxt[rev]]
            if new.any():
                f[new] = self.cf.pair(t[new], nxt[new])
                b[new] = self.cf.pair(nxt[new], t[new])
        self.t = t
        self.pos = np.empty(m, dtype=np.int64)
        self.pos[t] = np.arange(m)
        self.f, self.b = f, b
        self.cost = float(f.sum())

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.t, self.pos, self.f, self.b

    def restore(self, snap) -> None:
        self.t, self.pos, self.f, self.b = snap
        self.cost = float(self.f.sum())

    def replace(self, t_new: np.ndarray) -> None:
        """Move to a new tour, reusing the arc costs of arcs it shares (either direction)."""
        succ = np.empty(self.m, dtype=np.int64)
        succ[self.t] = np.roll(self.t, -1)
        of = np.empty(self.m)
        ob = np.empty(self.m)
        of[self.t], ob[self.t] = self.f, self.b
        self._set(t_new, (succ, of, ob))


# --- Or-opt -----------------------------------------------------------------------------

def _pair_where(cf: SparseClosedForm, src: np.ndarray, dst: np.ndarray,
                need: np.ndarray) -> np.ndarray:
    """Arc costs where ``need``, inf elsewhere (arrays broadcast to ``need``'s shape)."""
    out = np.full(need.shape, np.inf)
    if need.any():
        out[need] = cf.pair(np.broadcast_to(src, need.shape)[need],
                            np.broadcast_to(dst, need.shape)[need])
    return out


def _or_opt_moves(tour: _Tour, P: np.ndarray, segment_max: int, tol: float):
    """The best improving Or-opt move of each active position (list of (delta, p, L, q)).

    Arc costs are >= 0, so a move whose known part already gains nothing is dropped before
    its other new arc is priced (the gain criterion): pruning, not approximation.
    """
    cf, m, t, pos, f = tour.cf, tour.m, tour.t, tour.pos, tour.f
    moves = []
    for L in range(1, segment_max + 1):
        if m < L + 3 or P.size == 0:
            break
        first = t[P]
        lastp = (P + L - 1) % m
        last = t[lastp]
        prevp = (P - 1) % m
        prev, after = t[prevp], t[(P + L) % m]
        rem = f[prevp] + f[lastp] - cf.pair(prev, after)  # what taking the segment out saves
        bar = rem[:, None] - tol                           # a move must add less than this
        # A: after c, c in list(first): new arcs c -> first, last -> succ(c)
        ca = cf.nbr[first]
        qa = pos[ca]
        off_a = (qa - P[:, None]) % m
        ok_a = (off_a >= L) & (off_a <= m - 2) & (-f[qa] < bar)
        c_first = _pair_where(cf, ca, first[:, None], ok_a)
        add_a = c_first - f[qa]
        add_a = add_a + _pair_where(cf, last[:, None], t[(qa + 1) % m], ok_a & (add_a < bar))
        # B: before c, c in list(last): new arcs pred(c) -> first, last -> c (a list arc)
        cb = cf.nbr[last]
        qb = (pos[cb] - 1) % m
        off_b = (qb - P[:, None]) % m
        add_b = cf.ncost[last] - f[qb]
        ok_b = (off_b >= L) & (off_b <= m - 2) & (add_b < bar)
        add_b = add_b + _pair_where(cf, t[qb], first[:, None], ok_b)
        q = np.hstack([qa, qb])
        delta = np.hstack([add_a, add_b]) - rem[:, None]
        j = np.argmin(delta, axis=1)
        r = np.arange(P.size)
        val = delta[r, j]
        good = np.flatnonzero(val < -tol)
        moves.extend(zip(val[good].tolist(), P[good].tolist(), [L] * good.size,
                         q[r[good], j[good]].tolist(), strict=True))
    if cf.dummy is not None and m >= 4:
        pd = int(pos[cf.dummy])
        prev, after = t[(pd - 1) % m], t[(pd + 1) % m]
        gain_rm = f[(pd - 1) % m] + f[pd] - float(cf.pair(np.array([prev]), np.array([after]))[0])
        score = f.copy()
        score[[(pd - 1) % m, pd]] = -np.inf
        q = int(np.argmax(score))
        delta = -f[q] - gain_rm
        if delta < -tol:
            moves.append((float(delta), pd, 1, q))
    return moves


def _apply_or_opt(tour: _Tour, moves) -> tuple[list[int], int]:
    m, t = tour.m, tour.t
    moves.sort()
    used = bytearray(m)
    keys = np.arange(m, dtype=float)
    changed: list[int] = []
    count = 0
    for _, p, L, q in moves:
        touched = [(p - 1 + i) % m for i in range(L + 2)] + [q, (q + 1) % m]
        if any(used[x] for x in touched):
            continue
        for x in touched:
            used[x] = 1
        for i in range(L):
            keys[(p + i) % m] = q + (i + 1.0) / (L + 1.0)
        changed.extend(int(t[x]) for x in touched)
        count += 1
    tour.replace(t[np.argsort(keys, kind="stable")])
    return changed, count


# --- 2-opt ------------------------------------------------------------------------------

def _seg_g(tour: _Tour, x: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Sum of (b - f) over the L - 1 arcs inside the segment of positions x+1 .. x+L."""
    m = tour.m
    gp = tour.gp
    s = (x + 1) % m
    e = s + L - 1
    wrap = e > m
    out = np.where(wrap, gp[m] - gp[s] + gp[np.where(wrap, e - m, 0)],
                   gp[np.minimum(e, m)] - gp[s])
    return out


def _two_opt_moves(tour: _Tour, P: np.ndarray, tol: float):
    """The best improving 2-opt move of each active position (list of (delta, x, y)).

    Move (x, y) reverses the segment of positions x+1 .. y (cyclic): arcs x and y go, arcs
    t[x] -> t[y] and t[x+1] -> t[y+1] come, the L - 1 arcs inside turn around. Pruned by the
    gain criterion like Or-opt: the second new arc is priced only while the move can gain.
    """
    cf, m, t, pos, f = tour.cf, tour.m, tour.t, tour.pos, tour.f
    if m < 4 or P.size == 0:
        return []
    tour.gp = np.concatenate([[0.0], np.cumsum(tour.b - f)])
    a = t[P]
    c = cf.nbr[a]
    pa = np.broadcast_to(P[:, None], c.shape)
    pc = pos[c]
    pra, prc = (pa - 1) % m, (pc - 1) % m
    # the four reversals joining a and c: (x, y) and the mirror (y, x), on the arcs leaving
    # a and c (new arcs a -> c, sa -> sc, or c -> a, sc -> sa) and on the arcs entering them
    # (new arcs pred a -> pred c, a -> c, or pred c -> pred a, c -> a)
    xs = [pa, pc, pra, prc]
    ys = [pc, pa, prc, pra]
    base = []
    for x, y in zip(xs, ys, strict=True):
        L = (y - x) % m
        ok = (L >= 2) & (L <= m - 1)  # L = m - 1 turns the whole tour around
        g = _seg_g(tour, x, np.where(ok, L, 2))
        base.append(np.where(ok, g - f[x] - f[y], np.inf))
    bar = -tol
    ac = cf.ncost[a]  # a -> c, a list arc (inf in empty slots)
    ca = _pair_where(cf, c, a[:, None], (base[1] < bar) | (base[3] < bar))  # c -> a
    known = [ac, ca, ac, ca]
    other = [(t[(pa + 1) % m], t[(pc + 1) % m]), (t[(pc + 1) % m], t[(pa + 1) % m]),
             (t[pra], t[prc]), (t[prc], t[pra])]
    deltas = []
    for i in range(4):
        d = base[i] + known[i]
        d = d + _pair_where(cf, other[i][0], other[i][1], d < bar)
        deltas.append(d)
    x = np.hstack(xs)
    y = np.hstack(ys)
    delta = np.hstack(deltas)
    L = (y - x) % m
    # prefer the shorter segment among equal deltas (symmetric mirrors)
    score = delta + (L / m) * 1e-12 * float(f.max())
    j = np.argmin(score, axis=1)
    r = np.arange(P.size)
    val = delta[r, j]
    good = np.flatnonzero(val < -tol)
    return list(zip(val[good].tolist(), x[r[good], j[good]].tolist(),
                    y[r[good], j[good]].tolist(), strict=True))


class _Intervals:
    """Disjoint intervals on a cycle of m positions (each stored as one or two linear ones)."""

    def __init__(self, m: int) -> None:
        self.m = m
        self.lo: list[int] = []
        self.hi: list[int] = []  # inclusive ends, parallel to lo, sorted by lo

    def _parts(self, s: int, n: int):
        e = s + n - 1
        if e < self.m:
            return [(s, e)]
        return [(s, self.m - 1), (0, e - self.m)]

    def free(self, s: int, n: int) -> bool:
        for lo, hi in self._parts(s, n):
            i = bisect.bisect_right(self.lo, hi)
            if i and self.hi[i - 1] >= lo:
                return False
        return True

    def add(self, s: int, n: int) -> None:
        for lo, hi in self._parts(s, n):
            i = bisect.bisect_right(self.lo, lo)
            self.lo.insert(i, lo)
            self.hi.insert(i, hi)


def _apply_two_opt(tour: _Tour, moves) -> tuple[list[int], int]:
    m = tour.m
    t = tour.t.copy()
    moves.sort()
    spans = _Intervals(m)
    changed: list[int] = []
    count = 0
    for _, x, y in moves:
        L = (y - x) % m
        span = min(L + 2, m)
        if not spans.free(x, span):
            continue
        spans.add(x, span)
        idx = (x + 1 + np.arange(L)) % m
        changed += [int(t[x]), int(t[(x + 1) % m]), int(t[y]), int(t[(y + 1) % m])]
        t[idx] = t[idx[::-1]]
        count += 1
    tour.replace(t)
    return changed, count


# --- the driver -------------------------------------------------------------------------

def improve(cf: SparseClosedForm, tour: np.ndarray, moves: str, *,
            deadline: float | None = None, max_rounds: int | None = None,
            segment_max: int = 3) -> tuple[np.ndarray, int, bool, int]:
    """Rounds of ``moves`` ("2opt" or "oropt") to a local optimum of the candidate
    neighbourhood: (tour, improving rounds, timed out, moves applied)."""
    tr = _Tour(cf, tour)
    m = tr.m
    reach = segment_max if moves == "oropt" else 1
    active = np.ones(m, dtype=bool)  # by node
    full = True
    rounds = applied = 0
    while max_rounds is None or rounds < max_rounds:
        if deadline is not None and time.perf_counter() >= deadline:
            return tr.t, rounds, True, applied
        tol = 1e-9 * max(float(tr.f.max()), 1e-300)
        P = np.flatnonzero(active[tr.t])
        if moves == "oropt":
            cand = _or_opt_moves(tr, P, segment_max, tol)
        else:
            cand = _two_opt_moves(tr, P, tol)
        if not cand:
            if full:
                break
            full = True
            active[:] = True
            continue
        snap = tr.snapshot()
        before = tr.cost
        if moves == "oropt":
            changed, count = _apply_or_opt(tr, cand)
        else:
            changed, count = _apply_two_opt(tr, cand)
        if not tr.cost < before:  # rounding beat the predicted gain: undo and stop
            tr.restore(snap)
            break
        rounds += 1
        applied += count
        full = False
        active[:] = False
        at = tr.pos[np.asarray(changed, dtype=np.int64)]
        near = (at[:, None] + np.arange(-reach, 2)[None, :]) % m
        active[tr.t[near.ravel()]] = True
    return tr.t, rounds, False, applied


def _run(problem: SparseProblem, init, time_limit, rng, moves: str, max_rounds,
         **kw) -> Outcome:
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    note = ""
    if init is None:
        from .sparse_construct import nearest

        init = nearest(problem, rng=rng).order
        note = "started from 'nearest'; "
    cf = sparse_closed_form(problem)
    start = cf.encode(init)
    before = cf.tour_cost(start)
    tour, rounds, timed_out, applied = improve(cf, start, moves, deadline=deadline,
                                               max_rounds=max_rounds, **kw)
    after = cf.tour_cost(tour)
    if not after <= before:  # never worse than the start, whatever rounding did
        tour, after = start, before
    status = Status.TIME_LIMIT if timed_out else Status.FEASIBLE
    return Outcome(cf.decode(tour), status,
                   message=f"{note}sparse (k = {problem.k}): {rounds} improving round(s), "
                           f"{applied} move(s), {before:.6g} -> {after:.6g}")


def two_opt(problem: SparseProblem, *, init=None, time_limit=None, rng,
            max_rounds=None) -> Outcome:
    """Candidate-list 2-opt (see the module docstring); alone it starts from ``nearest``."""
    return _run(problem, init, time_limit, rng, "2opt", max_rounds)


def or_opt(problem: SparseProblem, *, init=None, time_limit=None, rng, max_rounds=None,
           segment_max=3) -> Outcome:
    """Candidate-list Or-opt (see the module docstring); alone it starts from ``nearest``."""
    return _run(problem, init, time_limit, rng, "oropt", max_rounds,
                segment_max=int(segment_max))
