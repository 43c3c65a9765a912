"""Compiled kernels of the iterated local search (``solvers.ils``), in numba.

The tour is an array ``t`` of m nodes with positions ``pos`` (a closed tour on the closed-tour
form). Every change to it is a reversal of a cyclic range of positions, so a change is undone
by replaying its reversals backwards (the journal) and a segment move is three reversals.

Arc costs come from ``cs = (D, keys, vals, meta)``: a dense matrix when ``meta[0] == 1``,
else an open-addressing hash table of the arcs a sparse problem may use (keys ``i * m + j``,
-1 in empty slots), with ``meta = [dense, m, mask, dummy, zero_column]``: arcs at the dummy
node and into the zero column cost 0 (the sparse closed form). A missing arc costs inf, so a
move that needs one is never taken.

``iv`` (int64): [prefix valid up to, queue head, queue tail, queue count, journal length,
journal overflowed, kicks done, moves done]. ``fv`` (float64): [current cost, best cost,
tolerance]. ``pk`` (int64): [symmetric, dummy or -1, segment_max, kick window, or3opt].
Random numbers: xorshift64* on ``rs`` (uint64[1]), so a seed fixes the whole run.
"""

from __future__ import annotations

import numpy as np
from numba import njit

INF = np.inf


@njit(cache=True)
def _hash(key, mask):
    x = key * np.int64(-7046029254386353131)
    x ^= x >> 29
    return x & mask


@njit(cache=True)
def build_table(src, dst, cost, m, bits):
    """The hash table (keys, vals) of arcs src -> dst (2**bits slots, load <= 1/2)."""
    size = 1 << bits
    mask = size - 1
    keys = np.full(size, -1, dtype=np.int64)
    vals = np.zeros(size)
    for e in range(src.shape[0]):
        key = src[e] * m + dst[e]
        h = _hash(key, mask)
        while keys[h] != -1 and keys[h] != key:
            h = (h + 1) & mask
        keys[h] = key
        vals[h] = cost[e]
    return keys, vals


@njit(cache=True)
def _arc(cs, i, j):
    if i == j:
        return 0.0
    meta = cs[3]
    if meta[0] == 1:
        return cs[0][i, j]
    if i == meta[3] or j == meta[3] or j == meta[4]:
        return 0.0
    key = i * meta[1] + j
    mask = meta[2]
    keys = cs[1]
    h = _hash(key, mask)
    while True:
        k = keys[h]
        if k == key:
            return cs[2][h]
        if k == -1:
            return INF
        h = (h + 1) & mask


@njit(cache=True)
def _rand(rs):
    x = rs[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rs[0] = x
    return x * np.uint64(2685821657736338717)


@njit(cache=True)
def _randint(rs, n):
    """A uniform integer in 0..n-1."""
    return np.int64((_rand(rs) >> np.uint64(11)) % np.uint64(n))


@njit(cache=True)
def _push(queue, inq, iv, m, v):
    if inq[v] == 0:
        inq[v] = 1
        queue[iv[2]] = v
        iv[2] = (iv[2] + 1) % m
        iv[3] += 1


@njit(cache=True)
def _pop(queue, inq, iv, m):
    v = queue[iv[1]]
    iv[1] = (iv[1] + 1) % m
    iv[3] -= 1
    inq[v] = 0
    return v


@njit(cache=True)
def _reverse(t, pos, iv, jour, i, j, m, record):
    """Reverse the cyclic range of positions i..j (inclusive)."""
    n = (j - i) % m + 1
    a = i
    b = j
    for _ in range(n // 2):
        va = t[a]
        vb = t[b]
        t[a] = vb
        pos[vb] = a
        t[b] = va
        pos[va] = b
        a += 1
        if a == m:
            a = 0
        b -= 1
        if b < 0:
            b = m - 1
    # G[p] sums the arcs before position p; arc i - 1 enters the range, so G[i] changes too
    lo = i - 1 if (i <= j and i > 0) else 0
    if lo < iv[0]:
        iv[0] = lo
    if record:
        k = iv[4]
        if k < jour.shape[0]:
            jour[k, 0] = i
            jour[k, 1] = j
            iv[4] = k + 1
        else:
            iv[5] = 1


@njit(cache=True)
def _swap_blocks(t, pos, iv, jour, s, l1, l2, m, record):
    """Blocks X = positions s..s+l1-1 and Y = the next l2 positions become Y X."""
    if l1 == 0 or l2 == 0:
        return
    _reverse(t, pos, iv, jour, s % m, (s + l1 - 1) % m, m, record)
    _reverse(t, pos, iv, jour, (s + l1) % m, (s + l1 + l2 - 1) % m, m, record)
    _reverse(t, pos, iv, jour, s % m, (s + l1 + l2 - 1) % m, m, record)


@njit(cache=True)
def _extend(cs, t, G, iv, m, e):
    p = iv[0]
    while p < e:
        q = p + 1 if p + 1 < m else 0
        G[p + 1] = G[p] + _arc(cs, t[q], t[p]) - _arc(cs, t[p], t[q])
        p += 1
    if e > iv[0]:
        iv[0] = e


@njit(cache=True)
def _revcost(cs, t, G, iv, m, sym, i, j):
    """Change in cost when the arcs inside the cyclic position range i..j turn around."""
    if sym:
        return 0.0
    narcs = (j - i) % m
    if narcs <= 12:
        s = 0.0
        p = i
        for _ in range(narcs):
            q = p + 1 if p + 1 < m else 0
            s += _arc(cs, t[q], t[p]) - _arc(cs, t[p], t[q])
            p = q
        return s
    if i <= j:
        _extend(cs, t, G, iv, m, j)
        return G[j] - G[i]
    _extend(cs, t, G, iv, m, m)
    return G[m] - G[i] + G[j]


@njit(cache=True)
def _best_at(cs, t, pos, G, iv, fv, out_nb, in_nb, pk, i):
    """The best improving move at the node in position i: (delta, kind, p1, p2, p3, p4)."""
    m = t.shape[0]
    sym = pk[0] == 1
    segmax = pk[2]
    tol = fv[2]
    a = t[i]
    ip = i - 1 if i > 0 else m - 1
    inx = i + 1 if i + 1 < m else 0
    a1 = t[inx]
    ap = t[ip]
    best = -tol
    kind = 0
    r1 = 0
    r2 = 0
    r3 = 0
    r4 = 0
    daa1 = _arc(cs, a, a1)
    dapa = _arc(cs, ap, a)
    # 2-opt, new arcs a -> c and a1 -> c1: reverse positions i+1 .. pos(c)
    for c in out_nb[a]:
        if c < 0:
            break
        dac = _arc(cs, a, c)
        if dac >= daa1:
            break
        j = pos[c]
        off = (j - i) % m
        if off < 2 or off == m - 1:
            continue
        c1 = t[(j + 1) % m]
        d = dac + _arc(cs, a1, c1) - daa1 - _arc(cs, c, c1) + _revcost(cs, t, G, iv, m, sym,
                                                                      inx, j)
        if d < best:
            best, kind, r1, r2 = d, 1, inx, j
    # 2-opt, new arcs c -> a and pred(c) -> pred(a): reverse positions pos(c) .. i-1
    for c in in_nb[a]:
        if c < 0:
            break
        dca = _arc(cs, c, a)
        if dca >= dapa:
            break
        j = pos[c]
        off = (i - j) % m
        if off < 2 or off == m - 1:
            continue
        cp = t[j - 1 if j > 0 else m - 1]
        d = dca + _arc(cs, cp, ap) - dapa - _arc(cs, cp, c) + _revcost(cs, t, G, iv, m, sym,
                                                                      j, ip)
        if d < best:
            best, kind, r1, r2 = d, 1, j, ip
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
    # or-3opt (segment insertion, no reversal): new arcs a -> c, e -> a1, pred(c) -> succ(e)
    if pk[4] == 1:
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
                    best, kind, r1, r2, r3, r4 = d, 3, i, pc, pe, 0
    return best, kind, r1, r2, r3, r4


@njit(cache=True)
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


@njit(cache=True)
def _relocate_dummy(cs, t, pos, iv, fv, jour, queue, inq, pk, record):
    """Open path, free start: move the dummy node onto the tour's most expensive arc."""
    m = t.shape[0]
    dm = pk[1]
    pd = pos[dm]
    prv = t[(pd - 1) % m]
    nxt = t[(pd + 1) % m]
    best_q = -1
    best_c = -1.0
    for q in range(m):
        if q == pd or (q + 1) % m == pd:
            continue
        c = _arc(cs, t[q], t[(q + 1) % m])
        if c > best_c:
            best_c = c
            best_q = q
    if best_q < 0:
        return False
    d = _arc(cs, prv, nxt) - best_c
    if d < -fv[2]:
        _apply(t, pos, iv, jour, queue, inq, pk, 2, pd, 1, best_q, 0, record)
        fv[0] += d
        return True
    return False


@njit(cache=True)
def local_search(cs, t, pos, G, iv, fv, queue, inq, jour, out_nb, in_nb, pk, max_moves,
                 record):
    """Improve until no queued node has an improving move (or ``max_moves`` moves)."""
    m = t.shape[0]
    moves = 0
    while moves < max_moves:
        if iv[3] == 0:
            if pk[1] >= 0 and _relocate_dummy(cs, t, pos, iv, fv, jour, queue, inq, pk,
                                              record):
                moves += 1
                continue
            break
        a = _pop(queue, inq, iv, m)
        d, kind, r1, r2, r3, r4 = _best_at(cs, t, pos, G, iv, fv, out_nb, in_nb, pk, pos[a])
        if kind != 0:
            _apply(t, pos, iv, jour, queue, inq, pk, kind, r1, r2, r3, r4, record)
            fv[0] += d
            _push(queue, inq, iv, m, a)
            moves += 1
    iv[7] += moves
    return moves


@njit(cache=True)
def _kick(cs, t, pos, iv, fv, jour, queue, inq, out_nb, in_nb, pk, rs, center):
    """A random segment swap (double bridge): two adjacent blocks of 1..window positions
    change places; on a sparse problem, tries until every new arc is a known one. Returns
    whether a kick was applied (its cost change is added to fv[0])."""
    m = t.shape[0]
    w = min(pk[3], (m - 2) // 2)
    if w < 1:
        return False
    for attempt in range(64):
        if center >= 0:
            i = (center + _randint(rs, 4 * w + 1) - 2 * w) % m
        else:
            i = _randint(rs, m)
        if attempt % 2 == 0 or pk[4] == 0:
            lb = 1 + _randint(rs, w)
            lc = 1 + _randint(rs, w)
            pc = (i + lb + 1) % m
            pe = (pc + lc - 1) % m
        else:  # built from candidate arcs a -> c and e -> a1
            a = t[i]
            a1 = t[(i + 1) % m]
            c = out_nb[a, _randint(rs, out_nb.shape[1])]
            ee = in_nb[a1, _randint(rs, in_nb.shape[1])]
            if c < 0 or ee < 0:
                continue
            pc = pos[c]
            pe = pos[ee]
            offc = (pc - i) % m
            offe = (pe - i) % m
            if offc < 2 or offe < offc or offe > m - 2:
                continue
        a = t[i]
        a1 = t[(i + 1) % m]
        c = t[pc]
        cp = t[(pc - 1) % m]
        ee = t[pe]
        e1 = t[(pe + 1) % m]
        d = (_arc(cs, a, c) + _arc(cs, ee, a1) + _arc(cs, cp, e1)
             - _arc(cs, a, a1) - _arc(cs, cp, c) - _arc(cs, ee, e1))
        if not np.isfinite(d):
            continue
        _apply(t, pos, iv, jour, queue, inq, pk, 3, i, pc, pe, 0, True)
        fv[0] += d
        return t[i]
    return -1


@njit(cache=True)
def ils(cs, t, pos, G, iv, fv, queue, inq, jour, out_nb, in_nb, pk, rs, best_t, kicks):
    """``kicks`` rounds of kick + local search; a round that ends worse is undone."""
    m = t.shape[0]
    tol = fv[2]
    for _ in range(kicks):
        iv[4] = 0
        iv[5] = 0
        before = fv[0]
        at = _kick(cs, t, pos, iv, fv, jour, queue, inq, out_nb, in_nb, pk, rs, -1)
        if at < 0:
            iv[6] += 1
            continue
        for _ in range(pk[5] - 1):
            _kick(cs, t, pos, iv, fv, jour, queue, inq, out_nb, in_nb, pk, rs, pos[at])
        local_search(cs, t, pos, G, iv, fv, queue, inq, jour, out_nb, in_nb, pk,
                     1 << 60, True)
        if fv[0] < fv[1] - tol:
            fv[1] = fv[0]
            best_t[:] = t
        elif fv[0] > before + tol:
            if iv[5] == 0:
                for k in range(iv[4] - 1, -1, -1):
                    _reverse(t, pos, iv, jour, jour[k, 0], jour[k, 1], m, False)
                fv[0] = before
            else:
                t[:] = best_t
                for p in range(m):
                    pos[t[p]] = p
                iv[0] = 0
                fv[0] = fv[1]
        iv[6] += 1
    return iv[6]


@njit(cache=True)
def nearest_tour(D, first):
    """Nearest-neighbour closed tour on a dense matrix from ``first`` (ties: lowest index)."""
    m = D.shape[0]
    t = np.empty(m, dtype=np.int64)
    seen = np.zeros(m, dtype=np.uint8)
    t[0] = first
    seen[first] = 1
    cur = first
    for k in range(1, m):
        best = INF
        bj = -1
        for j in range(m):
            if seen[j] == 0 and D[cur, j] < best:
                best = D[cur, j]
                bj = j
        if bj < 0:
            for j in range(m):
                if seen[j] == 0:
                    bj = j
                    break
        t[k] = bj
        seen[bj] = 1
        cur = bj
    return t
