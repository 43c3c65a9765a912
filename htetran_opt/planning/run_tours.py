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
moves (segments of 1-3 tiles, either way round). The first tile stays first. Deterministic: no
random choices.

The candidates of a step are valued in two passes: first all at once from the current
tour's prefix sums (each candidate is at most four pieces of the current tour, some reversed,
and only the runs at the pieces' ends change), which is exact up to rounding; then the few
candidates within a rounding margin of the best are built and valued exactly
(:meth:`RunValue.__call__`, in chunks of CHUNK_MOVES moves) and the best of them is taken --
the same candidate, to the last bit of its value, as valuing every candidate exactly. A move
without a finite price makes the candidates using it infinite in both passes (the margin is
measured on the finite prices); if the current tour drives one, the candidates whose prefix
sums span it are valued exactly.

A step of a region of n tiles has some 5.5 n^2 candidates. Up to DENSE_TILES (150) tiles every
one is valued, as above. Larger regions value only the candidates :meth:`RunValue.near_rows`
gives for a tile's NEIGHBOURS (k = 8) nearest by the stop prices both ways (o the tour): a 2-opt
reversing positions i..j whose new move o[i-1] -> o[j] goes to one of o[i-1]'s k nearest or
o[i] -> o[j+1] to one of o[i]'s; an or-opt whose segment (first tile f, last l, as driven)
goes right after one of f's k nearest or right before one of l's. Some 12 k n of them, valued
from a piece table of only the pieces they use: a step in O(k n) time and memory, not O(n^2); the
best of them is taken as above (deterministic, ties to the lowest row). The O(n^2) left is
:class:`RunValue` itself (its per-pair tables). What this costs and gains, as measured when
it was written (one-off scripts, not kept), is in the messages of commits 9c61dc7 and 1a53aa1.
Regions above MAX_TILES are left as the solver toured them. Regions above the pipeline's
DENSE_MAX_TILES have sparse problems, which are not re-ordered at all.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from htetran_opt.model.energy import wrap_angle
from htetran_opt.planning.objectives import _prices, combine

#: Regions above this many tiles are left as the solver toured them: a call's time grows as
#: n^2 (steps as n, each O(NEIGHBOURS n)), 3.9 s of CPU on a nearest+oropt tour of 695 tiles.
MAX_TILES = 700
#: Improving steps at most (each one :meth:`RunValue.best_neighbour`).
MAX_STEPS = 200
#: Regions up to this many tiles value every candidate of a step; larger ones only those
#: :meth:`RunValue.near_rows` gives for NEIGHBOURS nearest tiles.
DENSE_TILES = 150
#: How many nearest tiles (by the stop prices both ways) :meth:`RunValue.near_rows` looks at.
NEIGHBOURS = 8
#: Directions closer than this (sine of the angle) count as one line, as in trajectories.runs.
COLLINEAR_SIN = 1e-9
#: Exact valuations work on at most this many tour moves at once (bounds their memory).
CHUNK_MOVES = 1 << 20
#: The prefix-sum values of a step are within this fraction of RunValue.scale of the exact
#: ones (their rounding is some 1e-16 of it, as measured); candidates within twice it of the
#: best are valued exactly.
MARGIN = 1e-8


class RunValue:
    """The driven value of tours over the tiles ``sub`` under ``objective``."""

    def __init__(self, cost: np.ndarray, sub, pricing, objective: str, closed: bool):
        n = len(sub)
        self.n, self.closed, self.xy = n, closed, np.asarray(sub.xy, dtype=float)
        self.pricing, self.objective = pricing, objective
        self._near = None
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
        # per pair: the straight distance and the drive over it priced alone (a run's moves
        # "priced apart"), element by element as a run's moves are
        d = self.xy[dst] - self.xy[src]
        self.dx, self.dy = d[:, 0].reshape(n, n), d[:, 1].reshape(n, n)
        self.length = np.hypot(d[:, 0], d[:, 1]).reshape(n, n)
        self.apart = self._one(self.length)
        # the prefix-sum form prices every move apart (stop - apart) and every run as one
        self.rest = self.stop - self.apart
        longest = self._one(np.array([self.length.max(initial=0.0) * max(n, 1)]))[0]
        #: the size of a tour's finite value terms, the unit of the rounding margin (a move
        #: without a finite price makes the candidates using it infinite in both passes)
        self.scale = 1.0 + n * (_finite_max(self.stop) + _finite_max(self.apart)) + abs(longest)

    def _one(self, length: np.ndarray) -> np.ndarray:
        """The objective value of straight drives of ``length`` [m] as one profile."""
        return combine(self.objective, self.pricing, *self.pricing.drive(length))

    def _joins(self, a, b, c) -> np.ndarray:
        """Whether the moves a -> b and b -> c are one straight run (elementwise)."""
        s = self.straight[a, b] & self.straight[b, c]
        return s & self._collinear(a * self.n + b, b * self.n + c)

    def _collinear(self, ab, bc) -> np.ndarray:
        """Whether the moves of flat pair indices ``ab`` then ``bc`` go one way along a line."""
        dx, dy, length = self.dx.ravel(), self.dy.ravel(), self.length.ravel()
        ux, uy, vx, vy = dx[ab], dy[ab], dx[bc], dy[bc]
        cross = np.abs(ux * vy - uy * vx)
        return (cross <= COLLINEAR_SIN * length[ab] * length[bc]) & (ux * vx + uy * vy > 0.0)

    def __call__(self, orders: np.ndarray) -> np.ndarray:
        """Values (m,) of m tours ``orders`` (m, n), valued exactly tour by tour (in chunks of
        at most CHUNK_MOVES moves; each tour's value does not depend on the chunking)."""
        o = np.atleast_2d(np.asarray(orders, dtype=np.int64))
        rows = max(1, CHUNK_MOVES // max(1, o.shape[1]))
        if len(o) <= rows:
            return self._exact(o)
        return np.concatenate([self._exact(o[i:i + rows]) for i in range(0, len(o), rows)])

    def _exact(self, o: np.ndarray) -> np.ndarray:
        a = o if self.closed else o[:, :-1]
        b = np.roll(o, -1, axis=1) if self.closed else o[:, 1:]
        pair = a * self.n + b
        value = self.stop.ravel()[pair].sum(axis=1)
        s = self.straight.ravel()[pair]
        both = s[:, :-1] & s[:, 1:]
        if not both.any():
            return value
        # the joins of consecutive straight moves (collinear, same way), where both are
        joins = np.zeros_like(both)
        joins[both] = self._collinear(pair[:, :-1][both], pair[:, 1:][both])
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
        run_pair = pair[in_run]
        run_len = np.bincount(lab, weights=self.length.ravel()[run_pair])
        # lab ascends: the labels used are the first of each stretch of equal ones
        first = np.ones(lab.size, dtype=bool)
        first[1:] = lab[1:] != lab[:-1]
        used = lab[first]
        apart_sum = np.bincount(lab, weights=self.apart.ravel()[run_pair])[used]
        one = self._one(run_len[used])
        row_of_run = np.nonzero(in_run)[0][first]
        return value - np.bincount(row_of_run, weights=apart_sum - one, minlength=m)

    def best_neighbour(self, order: np.ndarray, neighbours: int | None = None
                       ) -> tuple[int, np.ndarray, float]:
        """The best 2-opt / or-opt neighbour of ``order``: its row in :func:`_candidates`
        (the first of equal values), the tour and its exact value -- as the argmin of this
        object over every candidate, without valuing every candidate exactly. Regions above
        DENSE_TILES tiles, or any given ``neighbours``: the best of the candidates
        :meth:`near_rows` gives for that many neighbours (default NEIGHBOURS)."""
        order = np.asarray(order, dtype=np.int64)
        if order.ndim != 1 or order.size != self.n or order.size < 4:
            raise ValueError(f"best_neighbour needs one tour of all {self.n} tiles (at least 4),"
                             f" got shape {order.shape}")
        if self.n <= DENSE_TILES and neighbours is None:
            pieces, rev = _pieces(order.size)
            rows = None
        else:
            rows = self.near_rows(order, NEIGHBOURS if neighbours is None else neighbours)
            pieces, rev = _pieces_at(order.size, rows)
        with np.errstate(invalid="ignore"):  # inf - inf: a piece after an infinite move
            approx = self._approx(order, pieces, rev, sparse=rows is not None)
        finite = np.isfinite(approx)
        # NaN (or -inf): a piece's prefix sums span a move of ``order`` without a finite
        # price, its value unknown -- valued exactly; +inf: a candidate with such a move,
        # infinite exactly too; none finite: maybe all infinite, and then the first wins
        unknown = ~finite & (approx != np.inf)
        if finite.any():
            low = approx[finite].min()
            near = np.flatnonzero(unknown | (approx <= low + 2.0 * MARGIN * self.scale))
        else:
            unknown[0] = True
            near = np.flatnonzero(unknown)
        # the near candidates built and valued exactly in chunks of at most CHUNK_MOVES moves
        # (each value as valued alone); the first of equal values wins, as argmin takes it
        best = None
        step = max(1, CHUNK_MOVES // order.size)
        for at in range(0, near.size, step):
            part = near[at:at + step]
            tours = _assemble(order, pieces[part], rev[part])
            exact = self(tours)
            k = int(np.argmin(exact))
            if best is None or exact[k] < best[2]:
                best = (int(part[k]), tours[k], float(exact[k]))
        k, tour, val = best
        return (k if rows is None else int(rows[k])), tour, val

    def neighbours(self, k: int) -> np.ndarray:
        """(n, k): per tile the k others nearest by the stop prices both ways (their sum;
        ties by index)."""
        k = min(k, self.n - 1)
        if self._near is None or self._near.shape[1] < k:
            both = self.stop + self.stop.T
            np.fill_diagonal(both, np.inf)
            self._near = np.argsort(both, axis=1, kind="stable")[:, :max(k, 1)]
        return self._near[:, :k]

    def near_rows(self, order: np.ndarray, k: int) -> np.ndarray:
        """The rows (ascending, numbered as in :func:`_candidates`) of the candidates of
        ``order`` (o) with one of these new moves to or from a tile's k nearest
        (:meth:`neighbours`): a 2-opt reversing positions i..j whose new move o[i-1] -> o[j]
        goes to one of o[i-1]'s or o[i] -> o[j+1] (o[0] after a closed tour's last tile) to
        one of o[i]'s; an or-opt whose segment (first tile f, last l, as driven) goes right
        after one of f's or right before one of l's. k >= n - 1: every row."""
        o = np.asarray(order, dtype=np.int64)
        n = o.size
        near = self.neighbours(k)
        pos = np.empty(n, dtype=np.int64)
        pos[o] = np.arange(n)
        pos_next = pos.copy()  # the position a tile follows at: the first tile closes a tour
        pos_next[o[0]] = n if self.closed else -1
        sizes = _block_sizes(n)
        base = np.concatenate([[0], np.cumsum(sizes)])
        rows = []
        i = np.arange(1, n)[:, None]
        for j in (pos[near[o[i[:, 0] - 1]]], pos_next[near[o[i[:, 0]]]] - 1):
            ok = (j > i) & (j <= n - 1)
            ii, jj = np.broadcast_to(i, j.shape)[ok], j[ok]
            rows.append((ii - 1) * (n - 1) - (ii - 1) * ii // 2 + (jj - ii - 1))
        for b, (size, rv) in enumerate(_OR_OPT, start=1):
            i = np.arange(1, n - size + 1)[:, None]
            first, last = (o[i + size - 1], o[i]) if rv else (o[i], o[i + size - 1])
            for kk in (pos[near[first[:, 0]]], pos_next[near[last[:, 0]]] - 1):
                ok = (kk >= i + size) | ((kk >= 0) & (kk < i - 1))
                ii, kk = np.broadcast_to(i, kk.shape)[ok], kk[ok]
                rows.append(base[b] + (ii - 1) * (n - size - 1)
                            + np.where(kk < ii - 1, kk, kk - size - 1))
        return np.unique(np.concatenate(rows))

    def _approx(self, o: np.ndarray, pieces: np.ndarray, rev: np.ndarray,
                sparse: bool = False) -> np.ndarray:
        """The value of every candidate (``pieces`` of ``o``) from ``o``'s prefix sums: each
        move priced apart (stop - apart) plus every run, single moves included, as one.
        Not ``sparse``: ``pieces`` are every candidate (:func:`_pieces`), read from the whole
        piece table; ``sparse``: any of them, from the table of the pieces they use."""
        n, m = o.size, len(pieces)
        if sparse:
            index = _index_of(n, pieces, rev)
            used = np.unique(index)
            used = used[used < 2 * n * n]
            tab = self._piece_table(o, used)
            where = np.searchsorted(used, index)  # no piece: the table's last entry
        else:
            tab = self._piece_table(o)
            where = _piece_index(n)  # (4, m) entries of the table
        straight, length, rest = (x.ravel() for x in (self.straight, self.length, self.rest))
        value = np.zeros(m)
        closing_len, closing_who = [], []  # runs closed: their lengths and candidates
        is_open = np.zeros(m, dtype=bool)
        open_len = np.zeros(m)
        la = lb = np.zeros(m, dtype=np.int64)  # the last move so far

        def joined(present, b, c):
            """Whether the open run goes on with the move lb -> b -> c (b is lb)."""
            test = present & is_open
            ab, bc = la[test] * n + b[test], b[test] * n + c[test]
            both = straight[ab] & straight[bc]
            both[both] = self._collinear(ab[both], bc[both])
            test[test] = both
            return test

        def close(lengths, mask):
            closing_len.append(lengths[mask])
            closing_who.append(np.flatnonzero(mask))

        last_tile = None
        for k in range(4):
            e = where[k]
            has, first_tile = tab["has"][e], tab["first"][e]
            if k > 0:  # the move from the previous piece to this one
                pair = last_tile * n + first_tile
                one_move = length[pair]
                value[has] += rest[pair][has]
                j = joined(has, last_tile, first_tile)
                close(open_len, has & is_open & ~j)
                open_len = np.where(has, np.where(j, open_len, 0.0) + one_move, open_len)
                la, lb = np.where(has, last_tile, la), np.where(has, first_tile, lb)
                is_open = is_open | has
            last_tile = tab["last"][e] if k == 0 else np.where(has, tab["last"][e], last_tile)
            inner = tab["inner"][e]
            if not inner.any():
                continue
            value += tab["rest"][e]
            whole = tab["whole"][e]
            j = joined(inner, first_tile, tab["second"][e])
            close(open_len, inner & is_open & ~j)
            base = np.where(j, open_len, 0.0)
            part = inner & ~whole
            close(base + tab["first_len"][e], part)
            value += tab["mid"][e]
            open_len = np.where(inner, np.where(whole, base + tab["total"][e],
                                                tab["last_len"][e]), open_len)
            la = np.where(inner, tab["before_last"][e], la)
            lb = np.where(inner, last_tile, lb)
            is_open = is_open | inner
        if self.closed:  # the move back to the first tile
            pair = last_tile * n + o[0]
            value += rest[pair]
            j = joined(np.ones(m, dtype=bool), last_tile, np.full(m, o[0]))
            close(open_len, is_open & ~j)
            open_len = np.where(j, open_len, 0.0) + length[pair]
            is_open = np.ones(m, dtype=bool)
        close(open_len, is_open)
        lengths = np.concatenate(closing_len)
        who = np.concatenate(closing_who)
        return value + np.bincount(who, weights=self._one(lengths), minlength=m)

    def _piece_table(self, o: np.ndarray, entries: np.ndarray | None = None) -> dict:
        """Per piece of ``o`` (driven forwards or backwards, first and last position): its
        tiles and moves, the sum of its moves priced apart, its runs (the first and the last
        maybe cut by the piece's ends) -- entries as :func:`_piece_index` numbers them, the
        last one no piece. ``entries`` (ascending, below 2 n^2): only those, in that order
        (then the no-piece entry); None: every one."""
        n = o.size
        pre = self._prefix(o)
        if entries is None:
            p, q = np.arange(n)[:, None], np.arange(n)[None, :]
            parts = [self._piece_fields(o, pre, p, q, backwards, (n, n))
                     for backwards in (False, True)]
        else:
            back = entries >= n * n
            p, q = (entries // n) % n, entries % n
            parts = [self._piece_fields(o, pre, p[back == b], q[back == b], b, None)
                     for b in (False, True)]
        table = {}
        for key in parts[0]:
            nothing = np.zeros(1, dtype=parts[0][key].dtype)
            table[key] = np.concatenate([parts[0][key], parts[1][key], nothing])
        return table

    def _prefix(self, o: np.ndarray) -> dict:
        """The prefix sums of tour ``o`` the piece fields are read from (both ways round)."""
        n = o.size
        fa, fb = o[:-1], o[1:]
        zero = np.zeros(1)
        pl = np.concatenate([zero, np.cumsum(self.length[fa, fb])])
        pre = {"pl": pl}
        for backwards in (False, True):
            a, b = (fb, fa) if backwards else (fa, fb)
            rest = np.concatenate([zero, np.cumsum(self.rest[a, b])])
            j = (self._joins(o[2:], o[1:-1], o[:-2]) if backwards
                 else self._joins(o[:-2], o[1:-1], o[2:]))
            start = np.concatenate([[True], ~j])  # move x (o[x], o[x+1]) starts a run
            rid = np.cumsum(start) - 1
            st = np.flatnonzero(start)
            en = np.concatenate([st[1:] - 1, [n - 2]])
            pr = np.concatenate([zero, np.cumsum(self._one(pl[en + 1] - pl[st]))])
            pre[backwards] = (rest, rid, st, en, pr)
        return pre

    @staticmethod
    def _piece_fields(o, pre, p, q, backwards: bool, shape) -> dict:
        """The fields of the pieces from position ``p`` to ``q`` (broadcast; raveled from
        ``shape`` when given) driven ``backwards`` or not, elementwise."""
        n = o.size
        pl = pre["pl"]
        rest, rid, st, en, pr = pre[backwards]
        pc = np.minimum(np.broadcast_to(p, np.broadcast_shapes(np.shape(p), np.shape(q))),
                        n - 2)
        qc = np.clip(q - 1, p, n - 2)  # moves pc .. qc
        inner = q > p
        total = pl[qc + 1] - pl[pc]
        if backwards:  # driven from qc down to pc: runs rid[qc] down to rid[pc]
            r1, r2 = rid[qc], rid[pc]
            first_len = pl[qc + 1] - pl[np.maximum(st[r1], pc)]
            last_len = pl[np.minimum(en[r2], qc) + 1] - pl[pc]
            mid = pr[r1] - pr[np.minimum(r2 + 1, r1)]
            tiles = (o[q], o[np.maximum(q - 1, 0)], o[np.minimum(p + 1, n - 1)], o[p])
        else:
            r1, r2 = rid[pc], rid[qc]
            first_len = pl[np.minimum(en[r1], qc) + 1] - pl[pc]
            last_len = pl[qc + 1] - pl[np.maximum(st[r2], pc)]
            mid = pr[r2] - pr[np.minimum(r1 + 1, r2)]
            tiles = (o[p], o[np.minimum(p + 1, n - 1)], o[np.maximum(q - 1, 0)], o[q])
        fields = dict(has=q >= p, inner=inner, whole=r1 == r2, rest=rest[qc + 1] - rest[pc],
                      total=total, first_len=first_len, mid=mid, last_len=last_len)
        fields.update(zip(("first", "second", "before_last", "last"), tiles, strict=True))
        out = {}
        for key in ("has", "inner", "whole", "first", "second", "before_last", "last", "rest",
                    "total", "first_len", "mid", "last_len"):
            val = fields[key]
            if shape is not None:
                val = np.broadcast_to(val, shape)
            if key in ("rest", "mid"):
                val = np.where(inner, val, 0.0)
            out[key] = val.ravel()
        return out


def _finite_max(x: np.ndarray) -> float:
    """The largest absolute finite entry of ``x`` (0 if none)."""
    a = np.abs(x)
    return float(a[np.isfinite(a)].max(initial=0.0))


@lru_cache(maxsize=4)
def _piece_index(n: int) -> np.ndarray:
    """(4, m): the entry of each candidate's pieces in :meth:`RunValue._piece_table`."""
    index = _index_of(n, *_pieces(n))
    index.setflags(write=False)
    return index


def _index_of(n: int, pieces: np.ndarray, rev: np.ndarray) -> np.ndarray:
    """(4, m): the piece table's entry of each of the candidates' ``pieces``."""
    p, q = pieces[..., 0], pieces[..., 1]
    index = np.where(p <= q, (rev * n + np.minimum(p, n - 1)) * n + q, 2 * n * n)
    return np.ascontiguousarray(index.T)


#: The or-opt moves, in the order of their rows: segment size, reversed.
_OR_OPT = ((1, False), (2, False), (2, True), (3, False), (3, True))


def _block_sizes(n: int) -> list[int]:
    """How many rows of :func:`_candidates` the 2-opt moves and each or-opt move take."""
    return [(n - 1) * (n - 2) // 2] + [max(n - s, 0) * max(n - s - 1, 0) for s, _ in _OR_OPT]


def _pieces_at(n: int, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``pieces`` and ``rev`` as :func:`_pieces` gives them, for its ``rows`` only."""
    rows = np.asarray(rows, dtype=np.int64)
    base = np.cumsum([0, *_block_sizes(n)])
    block = np.searchsorted(base, rows, side="right") - 1
    pieces = np.empty((rows.size, 4, 2), dtype=np.int64)
    rev = np.zeros((rows.size, 4), dtype=bool)
    at = block == 0  # 2-opt: reverse positions i..j
    r = rows[at]
    first = np.arange(1, n - 1)
    first = (first - 1) * (n - 1) - (first - 1) * first // 2  # the first row of each i
    i = np.searchsorted(first, r, side="right")
    j = r - first[i - 1] + i + 1
    none = np.full(i.size, n)
    pieces[at] = np.stack([np.stack([0 * i, i - 1], 1), np.stack([i, j], 1),
                           np.stack([j + 1, none - 1], 1), np.stack([none, none - 1], 1)], 1)
    rev[at, 1] = True
    for b, (s, rv) in enumerate(_OR_OPT, start=1):
        at = block == b
        r = rows[at] - base[b]
        ii = r // max(n - s - 1, 1) + 1
        t = r % max(n - s - 1, 1)
        kk = np.where(t < ii - 1, t, t + s + 1)
        fwd = kk >= ii + s
        zero, end = 0 * ii, np.full(ii.size, n - 1)
        seg = np.stack([ii, ii + s - 1], 1)
        ahead = np.stack([np.stack([zero, ii - 1], 1), np.stack([ii + s, kk], 1), seg,
                          np.stack([kk + 1, end], 1)], 1)
        behind = np.stack([np.stack([zero, kk], 1), seg, np.stack([kk + 1, ii - 1], 1),
                           np.stack([ii + s, end], 1)], 1)
        pieces[at] = np.where(fwd[:, None, None], ahead, behind)
        rev[at, 2] = rv & fwd
        rev[at, 1] = rv & ~fwd
    return pieces, rev


@lru_cache(maxsize=4)
def _pieces(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The candidates of a tour of n tiles, in the rows of :func:`_candidates`, as four pieces
    of the tour each: ``pieces`` (m, 4, 2) first and last position (first > last: no piece;
    empty pieces come last) and ``rev`` (m, 4) whether the piece is driven backwards."""
    pieces, rev = _pieces_at(n, np.arange(sum(_block_sizes(n))))
    pieces.setflags(write=False)
    rev.setflags(write=False)
    return pieces, rev


def _assemble(order: np.ndarray, pieces: np.ndarray, rev: np.ndarray) -> np.ndarray:
    """The tours (rows) made of ``pieces`` of ``order``, as :func:`_pieces` describes them."""
    n = order.size
    pos = np.empty((len(pieces), n), dtype=np.int64)
    x = np.arange(n)
    at = np.zeros(len(pieces), dtype=np.int64)
    for k in range(4):
        p, q, r = pieces[:, k, 0, None], pieces[:, k, 1, None], rev[:, k, None]
        size = np.maximum(q - p + 1, 0)
        off = x - at[:, None]
        inside = (off >= 0) & (off < size)
        pos = np.where(inside, np.where(r, q - off, p + off), pos)
        at = at + size[:, 0]
    return order[pos]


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
        _, cand, val = value.best_neighbour(order)
        if val >= best - 1e-9 * max(1.0, abs(best)):
            break
        order, best = cand, val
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
