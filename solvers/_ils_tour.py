"""Numba primitives of the iterated local search (``solvers.ils``): the tour and its edits.

The tour is an array ``t`` of m nodes with positions ``pos`` (a closed tour on the closed-tour
form). Every change to it is a reversal of a cyclic range of positions (``_reverse``), so a
change is undone by replaying its reversals backwards (the journal ``jour``) and a segment
move is three reversals (``_swap_blocks``).

Arc costs come from ``cs = (D, keys, vals, meta, miss)``: a dense matrix when ``meta[0] == 1``,
else an open-addressing hash table of the arcs a sparse problem may use (keys ``i * m + j``,
-1 in empty slots; ``build_table``), with ``meta = [dense, m, mask, dummy, zero_column]``:
arcs at the dummy node and into the zero column cost 0 (the sparse closed form). A missing
arc costs inf, so a move that needs one is not taken then; while ``miss[1] == 1`` its key is
noted in ``miss`` (``_missed``), so that the caller prices it and looks again.

``iv`` (int64): [prefix valid up to, queue head, queue tail, queue count, journal length,
journal overflowed, kicks done, moves done]. ``G`` holds prefix sums of (backward - forward)
arc costs along the tour, valid up to position ``iv[0]`` (``_revcost``). The queue of nodes to
look at (don't-look bits: ``inq``) is a ring of m slots. Random numbers: xorshift64* on ``rs``
(uint64[1]), so a seed fixes the whole run.

Only the entry points (``build_table``, ``table_insert``, ``nearest_tour`` here, and those of
``solvers._ils_kernel``) are cached on disk (``solvers._jit``); the helpers are compiled into
them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._jit import kernel

INF = np.inf


@njit
def _hash(key, mask):
    x = key * np.int64(-7046029254386353131)
    x ^= x >> 29
    return x & mask


@kernel
def build_table(src, dst, cost, m, bits):
    """The hash table (keys, vals) of arcs src -> dst (2**bits slots, load <= 1/2)."""
    size = 1 << bits
    keys = np.full(size, -1, dtype=np.int64)
    vals = np.zeros(size)
    table_insert(keys, vals, src, dst, cost, m)
    return keys, vals


@kernel
def table_insert(keys, vals, src, dst, cost, m):
    """Add arcs src -> dst to the table (the caller keeps its load <= 1/2)."""
    mask = keys.shape[0] - 1
    for e in range(src.shape[0]):
        key = src[e] * m + dst[e]
        h = _hash(key, mask)
        while keys[h] != -1 and keys[h] != key:
            h = (h + 1) & mask
        keys[h] = key
        vals[h] = cost[e]
    return keys, vals


@njit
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
            _missed(cs[4], key)
            return INF
        h = (h + 1) & mask


@njit
def _missed(miss, key):
    """Note an arc the table lacks (``miss`` = [count, recording, keys...]), to be priced."""
    c = miss[0]
    if miss[1] == 1 and c < miss.shape[0] - 2:
        miss[2 + c] = key
        miss[0] = c + 1


@njit
def _rand(rs):
    x = rs[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rs[0] = x
    return x * np.uint64(2685821657736338717)


@njit
def _randint(rs, n):
    """A uniform integer in 0..n-1."""
    return np.int64((_rand(rs) >> np.uint64(11)) % np.uint64(n))


@njit
def _push(queue, inq, iv, m, v):
    if inq[v] == 0:
        inq[v] = 1
        queue[iv[2]] = v
        iv[2] = (iv[2] + 1) % m
        iv[3] += 1


@njit
def _pop(queue, inq, iv, m):
    v = queue[iv[1]]
    iv[1] = (iv[1] + 1) % m
    iv[3] -= 1
    inq[v] = 0
    return v


@njit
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


@njit
def _swap_blocks(t, pos, iv, jour, s, l1, l2, m, record):
    """Blocks X = positions s..s+l1-1 and Y = the next l2 positions become Y X."""
    if l1 == 0 or l2 == 0:
        return
    _reverse(t, pos, iv, jour, s % m, (s + l1 - 1) % m, m, record)
    _reverse(t, pos, iv, jour, (s + l1) % m, (s + l1 + l2 - 1) % m, m, record)
    _reverse(t, pos, iv, jour, s % m, (s + l1 + l2 - 1) % m, m, record)


@njit
def _extend(cs, t, G, iv, m, e):
    p = iv[0]
    while p < e:
        q = p + 1 if p + 1 < m else 0
        G[p + 1] = G[p] + _arc(cs, t[q], t[p]) - _arc(cs, t[p], t[q])
        p += 1
    if e > iv[0]:
        iv[0] = e


@njit
def _revcost(cs, t, G, iv, m, sym, i, j):
    """Change in cost when the arcs inside the cyclic position range i..j turn around."""
    if sym:
        return 0.0
    narcs = (j - i) % m
    # the prefix sums are rebuilt from the first changed position (iv[0]) on demand; after a
    # local change far before the range, summing the range directly is cheaper (this keeps a
    # kick's local search O(its moves), not O(m), on asymmetric costs)
    need = (j if i <= j else m) - iv[0]
    if narcs <= 12 or 2 * narcs <= need:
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


@kernel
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
