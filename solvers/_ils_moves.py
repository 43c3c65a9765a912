"""Numba move evaluation of the iterated local search (``solvers.ils``): the best improving
move at a node (``_best_at``) and applying it (``_apply``).

Four move kinds, all exact for asymmetric costs, drawn from the neighbour lists ``out_nb``
(each node's cheapest successors) and ``in_nb`` (cheapest predecessors) with the gain
criterion (a new arc must be cheaper than the arc it replaces, so a sorted list is cut at
the first that is not):

1. 2-opt (``_two_opt``): two arcs replaced so that a stretch of the tour turns around, the
   turned arcs priced from the prefix sums of ``solvers._ils_tour._revcost``;
2. Or-opt: a segment of 1..``segment_max`` nodes that begins or ends at the node moves
   between a candidate and its neighbour, forwards or reversed (its two candidate loops are
   written out in ``_best_at``: a shared helper measured 30-50 % slower in numba);
3. or-3opt (segment insertion, ``_or3opt``): arcs a -> succ(a), pred(c) -> c, e -> succ(e) become
   a -> c, e -> succ(a), pred(c) -> succ(e): the block c..e moves, unreversed, after a.

``pk`` (int64): [symmetric, dummy or -1, segment_max, kick window, or3opt, kick swaps,
longest 2-opt reversal on asymmetric costs];
``fv`` (float64): [current cost, best cost, tolerance]. The arrays are those of
``solvers._ils_tour``.
"""

from __future__ import annotations

from numba import njit

from ._ils_tour import _arc, _push, _revcost, _reverse, _swap_blocks


@njit
def _dir(cs, u, v, fwd):
    """The arc u -> v (``fwd``) or v -> u."""
    return _arc(cs, u, v) if fwd else _arc(cs, v, u)


@njit
def _two_opt(cs, t, pos, G, iv, m, sym, rmax, nb, i, fwd, best, r1, r2):
    """2-opt at the node a in position i, for c in a's row of ``nb``. ``fwd``: arcs a -> succ(a) and
    c -> succ(c) become a -> c and succ(a) -> succ(c) (positions i+1 .. pos(c) turn round);
    else pred(a) -> a and pred(c) -> c become c -> a and pred(c) -> pred(a) (positions
    pos(c) .. i-1). On asymmetric costs only stretches of at most ``rmax`` positions turn
    (pricing a longer one costs O(its length)). Returns (best delta, r1, r2): the given ones
    unless a move beats them."""
    s = 1 if fwd else -1
    a = t[i]
    ix = (i + s) % m
    x = t[ix]
    dax = _dir(cs, a, x, fwd)
    for k in range(nb.shape[1]):  # (a row index, not a row view: no reference counting)
        c = nb[a, k]
        if c < 0:
            break
        dac = _dir(cs, a, c, fwd)
        if dac >= dax:
            break
        j = pos[c]
        off = (s * (j - i)) % m
        if off < 2 or off == m - 1 or (not sym and off > rmax):
            continue
        y = t[(j + s) % m]
        lo, hi = (ix, j) if fwd else (j, ix)
        d = (dac + _dir(cs, x, y, fwd) - dax - _dir(cs, c, y, fwd)
             + _revcost(cs, t, G, iv, m, sym, lo, hi))
        if d < best:
            best, r1, r2 = d, lo, hi
    return best, r1, r2


@njit
def _or3opt(cs, t, pos, m, out_nb, in_nb, i, best):
    """Segment insertion at the node a in position i: (best delta, pos(c), pos(e)), -1 -1
    unless a move beats ``best``."""
    a = t[i]
    a1 = t[(i + 1) % m]
    daa1 = _arc(cs, a, a1)
    r2, r3 = -1, -1
    for c in out_nb[a]:
        if c < 0:
            break
        dac = _arc(cs, a, c)
        g1 = daa1 - dac
        if g1 <= 0:
            break
        pc = pos[c]
        offc = (pc - i) % m
        if offc < 2:
            continue
        cp = t[pc - 1 if pc > 0 else m - 1]
        g1b = g1 + _arc(cs, cp, c)
        for ee in in_nb[a1]:
            if ee < 0:
                break
            dea1 = _arc(cs, ee, a1)
            if dea1 >= g1b:
                break
            pe = pos[ee]
            offe = (pe - i) % m
            if offe < offc or offe > m - 2:
                continue
            e1 = t[(pe + 1) % m]
            d = dea1 + _arc(cs, cp, e1) - _arc(cs, ee, e1) - g1b
            if d < best:
                best, r2, r3 = d, pc, pe
    return best, r2, r3


@njit
def _best_at(cs, t, pos, G, iv, fv, out_nb, in_nb, pk, i):
    """The best improving move at the node in position i: (delta, kind, p1, p2, p3, p4),
    kind 0 when there is none (kinds: 1 2-opt, 2 Or-opt, 3 or-3opt, as ``_apply`` reads)."""
    m = t.shape[0]
    sym = pk[0] == 1
    best = -fv[2]
    kind = 0
    r1, r2, r3, r4 = 0, 0, 0, 0
    # (the direction flags are literals, so numba compiles each direction on its own)
    b, q1, q2 = _two_opt(cs, t, pos, G, iv, m, sym, pk[6], out_nb, i, True, best, r1, r2)
    if b < best:
        best, kind, r1, r2 = b, 1, q1, q2
    b, q1, q2 = _two_opt(cs, t, pos, G, iv, m, sym, pk[6], in_nb, i, False, best, r1, r2)
    if b < best:
        best, kind, r1, r2 = b, 1, q1, q2
    segmax = pk[2]
    tol = fv[2]
    # Or-opt: segments of 1..segmax nodes that begin or end at a, moved next to a candidate,
    # forwards or reversed
    for L in range(1, segmax + 1):
        if L > m - 3:
            break
        for end in range(2):
            if end == 1 and L == 1:
                continue
            s = i if end == 0 else (i - L + 1) % m
            e = (s + L - 1) % m
            s1 = t[s]
            sl = t[e]
            p = t[s - 1 if s > 0 else m - 1]
            nx = t[(e + 1) % m]
            rem = _arc(cs, p, s1) + _arc(cs, sl, nx) - _arc(cs, p, nx)
            if rem <= tol:
                continue
            rin = 0.0
            if L >= 2:
                rin = _revcost(cs, t, G, iv, m, sym, s, e)
            for rev in range(2 if L >= 2 else 1):
                head = s1 if rev == 0 else sl   # the node that follows c
                tail = sl if rev == 0 else s1   # the node that precedes c1
                extra = 0.0 if rev == 0 else rin
                for c in in_nb[head]:
                    if c < 0:
                        break
                    d1 = _arc(cs, c, head)
                    if d1 >= rem:
                        break
                    pc = pos[c]
                    if (pc - s) % m < L or c == p:
                        continue
                    c1 = t[(pc + 1) % m]
                    d = d1 + _arc(cs, tail, c1) - _arc(cs, c, c1) + extra - rem
                    if d < best:
                        best, kind, r1, r2, r3, r4 = d, 2, s, L, pc, rev
                for c1 in out_nb[tail]:
                    if c1 < 0:
                        break
                    d2 = _arc(cs, tail, c1)
                    if d2 >= rem:
                        break
                    pc1 = pos[c1]
                    if (pc1 - s) % m < L or c1 == nx:
                        continue
                    pc = pc1 - 1 if pc1 > 0 else m - 1
                    c = t[pc]
                    d = _arc(cs, c, head) + d2 - _arc(cs, c, c1) + extra - rem
                    if d < best:
                        best, kind, r1, r2, r3, r4 = d, 2, s, L, pc, rev
    if pk[4] == 1:
        b, q2, q3 = _or3opt(cs, t, pos, m, out_nb, in_nb, i, best)
        if q2 >= 0:
            best, kind, r1, r2, r3, r4 = b, 3, i, q2, q3, 0
    return best, kind, r1, r2, r3, r4


@njit
def _apply(t, pos, iv, jour, queue, inq, pk, kind, r1, r2, r3, r4, record):
    """Apply a move found by ``_best_at`` (or a kick) and queue the nodes it touched."""
    m = t.shape[0]
    sym = pk[0] == 1
    if kind == 1:
        x, y = r1, r2
        nodes = (t[(x - 1) % m], t[x], t[y], t[(y + 1) % m], t[x], t[x], t[x])
        n = (y - x) % m + 1
        if sym and 2 * n > m:
            _reverse(t, pos, iv, jour, (y + 1) % m, (x - 1) % m, m, record)
        else:
            _reverse(t, pos, iv, jour, x, y, m, record)
    elif kind == 2:
        s, L, pc, rev = r1, r2, r3, r4
        e = (s + L - 1) % m
        nodes = (t[(s - 1) % m], t[s], t[e], t[(e + 1) % m], t[pc], t[(pc + 1) % m], t[s])
        d_f = (pc - e) % m          # nodes after the segment up to c
        d_b = (s - 1 - pc) % m      # nodes after c up to the segment
        if d_f <= d_b:
            _swap_blocks(t, pos, iv, jour, s, L, d_f, m, record)
            ns = (s + d_f) % m
        else:
            _swap_blocks(t, pos, iv, jour, (pc + 1) % m, d_b, L, m, record)
            ns = (pc + 1) % m
        if rev == 1:
            _reverse(t, pos, iv, jour, ns, (ns + L - 1) % m, m, record)
    else:  # kind 3: a at r1, C = positions r2 .. r3 moves between a and B
        i, pc, pe = r1, r2, r3
        nodes = (t[i], t[(i + 1) % m], t[(pc - 1) % m], t[pc], t[pe], t[(pe + 1) % m], t[i])
        lb = (pc - i - 1) % m
        lc = (pe - pc) % m + 1
        lr = m - 1 - lb - lc
        if lb + lc <= lc + lr + 1:
            _swap_blocks(t, pos, iv, jour, (i + 1) % m, lb, lc, m, record)
        else:
            _swap_blocks(t, pos, iv, jour, pc, lc, lr + 1, m, record)
    for v in nodes:
        _push(queue, inq, iv, m, v)
