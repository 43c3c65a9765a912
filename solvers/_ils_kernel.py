"""Numba entry points of the iterated local search (``solvers.ils``): the local search and
the kick rounds.

``local_search`` pops nodes from the queue (don't-look bits) and applies the best improving
move at each (``solvers._ils_moves``) until the queue is empty; on an open path with a free
start the dummy node (the cut) then moves to the tour's most expensive arc. ``ils`` runs
rounds of a kick (``pk[5]`` random double bridges near each other: two adjacent blocks of
1..window positions change places; on a sparse problem only kicks whose new arcs are all
known) and a local search from the nodes the kick touched; a round that ends worse is undone
by replaying its journal backwards. The array layout is that of ``solvers._ils_tour``.

The entry points here, and ``build_table`` and ``nearest_tour`` (re-exported from
``solvers._ils_tour``), are cached on disk by numba (``solvers._jit``); ``HELPER_SOURCES``
is the digest of the helper files compiled into them (a test checks it is current).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._ils_moves import _apply, _best_at
from ._ils_tour import (
    _arc,
    _pop,
    _push,
    _randint,
    _reverse,
    build_table,
    nearest_tour,
    table_insert,
)
from ._jit import kernel

__all__ = ["build_table", "ils", "local_search", "nearest_tour", "queue_nodes", "table_insert"]

# solvers._jit.helper_digest("_ils_tour.py", "_ils_moves.py", "_jit.py"): update it when
# those files change, so that numba recompiles the entry points below
HELPER_SOURCES = "6555aa8df08cc82b"


@njit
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


@kernel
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


@njit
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


@kernel
def ils(cs, t, pos, G, iv, fv, queue, inq, jour, out_nb, in_nb, pk, rs, best_t, kicks):
    """``kicks`` rounds of kick + local search; a round that ends worse is undone."""
    m = t.shape[0]
    tol = fv[2]
    miss = cs[4]
    rec = miss[1]
    for _ in range(kicks):
        iv[4] = 0
        iv[5] = 0
        before = fv[0]
        miss[1] = 0  # a kick draws again where an arc is unknown: nothing to price
        at = _kick(cs, t, pos, iv, fv, jour, queue, inq, out_nb, in_nb, pk, rs, -1)
        if at < 0:
            miss[1] = rec
            iv[6] += 1
            continue
        for _ in range(pk[5] - 1):
            _kick(cs, t, pos, iv, fv, jour, queue, inq, out_nb, in_nb, pk, rs, pos[at])
        miss[1] = rec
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


@kernel
def queue_nodes(queue, inq, iv, nodes):
    """Put ``nodes`` in the queue (those not in it yet), to be looked at again."""
    m = queue.shape[0]
    for v in nodes:
        _push(queue, inq, iv, m, v)
