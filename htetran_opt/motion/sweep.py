"""Swept bodies on the lattice, in cell units: what a motion part covers, as wedges.

A move is built from three kinds of *parts*, each exactly one phase of a sequential
trajectory segment (so what is checked here is what the trajectory drives):

- ``swing``: one hinge turns from one servo value to another, B2 still;
- ``spin``: the heading turns by a multiple of 90 deg about the pose point (B2's centroid),
  hinges still, the short way (the trajectory turns the short way, so each spin is +-90 deg);
- ``drive``: a straight translation in a fixed configuration.

A part is swept as convex hulls: a drive is exactly the hull of each block triangle at its
start and end; a swing or spin is sampled every ``STEP_RAD`` and each block's hull of two
consecutive samples is taken, which leaves out at most ``r (1 - cos(STEP/2))`` (< 1e-5 cells)
of the arc. A wedge is *swept* when a hull overlaps it by more than ``OVERLAP_EPS`` cells
(positive area: touching along an edge is not swept). Everything here is in cell units with
the lattice point (0, 0) at the origin; callers shift by whole cells (the lattice is invariant
under whole-cell shifts, so a part's sweep relative to its start placement is the same
everywhere).
"""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.model.lattice import MORPHOLOGIES, placement_table, wedge_centroid
from htetran_opt.motion.footprint import _sat_depth, block_vertices, wedge_vertices

#: Sample step of swings and spins [rad]: a chord leaves out at most 2 (1 - cos 1 deg) < 3.1e-4
#: cells (0.09 mm) of the arc of a point 2 cells from the pivot, far inside the 1 mm contact
#: tolerance.
STEP_RAD = math.radians(2.0)
#: Overlap [cells] above which a hull counts as entering a wedge (positive area).
OVERLAP_EPS = 1e-6


def placement_pose(config: int, offset, servo: np.ndarray) -> np.ndarray:
    """(6,) pose in cell units of placement ``config`` (4 * morph + rot) at cell ``offset``."""
    rel = placement_table()[config]
    b2 = rel[1]
    x, y = wedge_centroid((int(b2[0] + offset[0]), int(b2[1] + offset[1]), int(b2[2])))
    return np.array([x, y, math.pi / 2 * int(b2[2]), *servo[config // 4]])


def placement_triangles(config: int, offset) -> np.ndarray:
    """(4, 3, 2) block triangles of a placement (cell units), from the lattice."""
    rel = placement_table()[config].copy()
    rel[:, 0] += offset[0]
    rel[:, 1] += offset[1]
    return wedge_vertices(rel, 1.0, (0.0, 0.0))


def _samples(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Poses from q0 to q1 (one DoF group changes) at most STEP_RAD apart in angle."""
    k = max(1, math.ceil(np.abs(q1[2:] - q0[2:]).max() / STEP_RAD))
    s = np.linspace(0.0, 1.0, k + 1)[:, None]
    return q0[None, :] + s * (q1 - q0)[None, :]


def part_hulls(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """(m, 6, 2) hull point sets covering the body's sweep from pose q0 to q1 (cell units).

    Exactly one of: translation, heading, or hinges changes between q0 and q1."""
    if np.abs(q1[2:] - q0[2:]).max() < 1e-12:
        v = block_vertices(np.stack([q0, q1]), 1.0)  # (2, 4, 3, 2)
        return np.concatenate([v[0], v[1]], axis=1)  # (4, 6, 2)
    v = block_vertices(_samples(q0, q1), 1.0)
    return np.concatenate([v[:-1], v[1:]], axis=2).reshape(-1, 6, 2)


def hull_wedges_many(hulls: np.ndarray, owner: np.ndarray, n: int) -> list[np.ndarray]:
    """Per owner g, the (k, 3) sorted unique wedges (cx, cy, d) that its hulls (hull i belongs
    to ``owner[i]``) overlap with positive area: every candidate pair (hull, wedge in its box)
    is tested until one enters, a few pairs per wedge at a time, all owners at once."""
    lo = np.floor(hulls.min(axis=1)).astype(np.int64)
    hi = np.floor(hulls.max(axis=1) - 1e-12).astype(np.int64)
    # every (hull, wedge) of the cells in the hull's box: 4 wedges per cell
    size = hi - lo + 1
    count = 4 * size[:, 0] * size[:, 1]
    h = np.repeat(np.arange(len(hulls)), count)
    k = np.arange(len(h)) - np.repeat(np.cumsum(count) - count, count)
    cell, d = k // 4, k % 4
    w = np.column_stack([lo[h, 0] + cell % size[h, 0], lo[h, 1] + cell // size[h, 0], d])
    tri = wedge_vertices(w, 1.0, (0.0, 0.0))
    hh = hulls[h]
    # boxes first (x and y are separating axes too), then one wedge at a time is enough
    box = ((hh.max(1) - tri.min(1) > OVERLAP_EPS) & (tri.max(1) - hh.min(1) > OVERLAP_EPS)).all(1)
    h, w, tri, hh = h[box], w[box], tri[box], hh[box]
    own = np.asarray(owner)[h]
    key = ((own * 4096 + (w[:, 0] + 2048)) * 4096 + (w[:, 1] + 2048)) * 4 + w[:, 2]
    order = np.argsort(key, kind="stable")
    key, w, tri, hh, own = key[order], w[order], tri[order], hh[order], own[order]
    first = np.r_[True, key[1:] != key[:-1]] if len(key) else np.zeros(0, dtype=bool)
    start = np.flatnonzero(first)
    group = np.cumsum(first) - 1  # the (owner, wedge) of each pair
    swept = np.zeros(len(start), dtype=bool)
    _mark_entered(swept, group, lambda part: _sat_depth(hh[part], tri[part]), OVERLAP_EPS,
                  (1, 4, 16, 64, np.inf), 100_000, start)
    sw, so = w[start[swept]], own[start[swept]]
    return [sw[so == g].reshape(-1, 3) for g in range(n)]


def _mark_entered(flag: np.ndarray, group: np.ndarray, depth, eps: float, bands,
                  chunk: int, start: np.ndarray | None = None) -> None:
    """Set ``flag[group[k]]`` where pair k's overlap ``depth(indices)[..]`` exceeds ``eps``.
    ``group`` (one label per pair, equal labels adjacent) ranks the pairs within their group;
    the pairs of rank below ``bands[0]`` are tested first, then those up to ``bands[1]``, ...,
    each band only for the groups not yet flagged, ``chunk`` pairs a call: most groups are
    settled by their first pairs, so their other pairs are never tested. ``start``: the first
    pair of each group where the caller has them."""
    n = len(group)
    if start is None:
        start = (np.flatnonzero(np.r_[True, group[1:] != group[:-1]]) if n
                 else np.zeros(0, dtype=np.int64))
    rank = np.arange(n) - np.repeat(start, np.diff(np.r_[start, n]))
    todo = np.arange(n)  # the pairs of groups not flagged yet, in order
    lo_rank = 0
    for hi_rank in bands:
        todo = todo[~flag[group[todo]]]  # drop the pairs of the groups flagged so far
        r = rank[todo]
        sel = todo[(r >= lo_rank) & (r < hi_rank)]
        for k in range(0, len(sel), chunk):
            part = sel[k:k + chunk]
            flag[group[part[depth(part) > eps]]] = True
        lo_rank = hi_rank


class BlockedGrid:
    """Blocked wedges of a workspace in cell units (outside the map is blocked), with a
    summed-area table so that hulls far from any obstacle are cleared without geometry, and
    the blocked wedges listed by cell so that each hull meets only those in its box."""

    #: Cells of blocked border kept around the map: wider than any hull's box reaches out.
    PAD = 8

    def __init__(self, free: np.ndarray):
        self.free = np.asarray(free, dtype=bool)
        ny, nx, _ = self.free.shape
        self.nx, self.ny = nx, ny
        blocked_cell = (~self.free).any(axis=2).astype(np.int64)
        self.sat = np.zeros((ny + 1, nx + 1), dtype=np.int64)
        self.sat[1:, 1:] = blocked_cell.cumsum(0).cumsum(1)
        p = self.PAD
        blocked = np.ones((ny + 2 * p, nx + 2 * p, 4), dtype=bool)
        blocked[p:p + ny, p:p + nx] = ~self.free
        cy, cx, d = np.nonzero(blocked)  # row-major: sorted by (y, x)
        self._width = nx + 2 * p
        self._key = cy * self._width + cx
        self._wedges = np.stack([cx - p, cy - p, d], axis=1)
        # each blocked wedge's triangle and box, computed once for every hull that meets it
        self._tri = wedge_vertices(self._wedges, 1.0, (0.0, 0.0))
        self._tri_lo, self._tri_hi = self._tri.min(axis=1), self._tri.max(axis=1)

    def _any_blocked(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(p,) True where cells lo..hi (inclusive) hold a blocked wedge or leave the map."""
        out = (lo[:, 0] < 0) | (lo[:, 1] < 0) | (hi[:, 0] >= self.nx) | (hi[:, 1] >= self.ny)
        x0, y0 = np.clip(lo[:, 0], 0, self.nx), np.clip(lo[:, 1], 0, self.ny)
        x1, y1 = np.clip(hi[:, 0] + 1, 0, self.nx), np.clip(hi[:, 1] + 1, 0, self.ny)
        s = self.sat
        count = s[y1, x1] - s[y0, x1] - s[y1, x0] + s[y0, x0]
        return out | (count > 0)

    def _beyond(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(p,) True where the box lo..hi leaves the blocked border: ``_pairs`` clips it onto
        the border, so a body wholly past it would meet no wedge; it is counted blocked."""
        p = self.PAD
        return ((lo < -p).any(axis=1) | (hi[:, 0] >= self.nx + p) | (hi[:, 1] >= self.ny + p))

    def _pairs(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(box index, wedge row of ``_wedges``) of every blocked wedge in the cells lo..hi
        (inclusive) of each box, found row by row in the sorted wedge list (boxes are clipped
        to the blocked border: a body reaching past it overlaps the border's wedges)."""
        p = self.PAD
        top = np.array([self._width - 1, self.ny + 2 * p - 1])
        lo = np.clip(lo + p, 0, top)
        hi = np.clip(hi + p, 0, top)
        rows = np.maximum(hi[:, 1] - lo[:, 1] + 1, 0)
        box = np.repeat(np.arange(len(lo)), rows)
        first = np.repeat(np.cumsum(rows) - rows, rows)
        y = lo[box, 1] + np.arange(len(box)) - first
        a = np.searchsorted(self._key, y * self._width + lo[box, 0], "left")
        b = np.searchsorted(self._key, y * self._width + hi[box, 0], "right")
        count = b - a
        start = np.repeat(np.cumsum(count) - count, count)
        return np.repeat(box, count), np.repeat(a, count) + np.arange(int(count.sum())) - start

    def groups_hit(self, hulls: np.ndarray, group: np.ndarray, n: int,
                   eps: float = OVERLAP_EPS, chunk: int = 50_000) -> np.ndarray:
        """(n,) True where some hull of group g (hull i is in ``group[i]``) enters a blocked
        wedge by more than ``eps`` cells. A group's pairs (hull, blocked wedge in its box) are
        tested a few at a time, and no more of them once one enters."""
        hulls = np.asarray(hulls, dtype=float)
        hit = np.zeros(n, dtype=bool)
        if len(hulls) == 0:
            return hit
        lo = np.floor(hulls.min(axis=1)).astype(np.int64)
        hi = np.floor(hulls.max(axis=1) - 1e-12).astype(np.int64)
        hit[np.asarray(group)[self._beyond(lo, hi)]] = True
        near = np.flatnonzero(self._any_blocked(lo, hi))
        if len(near) == 0:
            return hit
        hu, grp = hulls[near], np.asarray(group)[near]
        h, w = self._pairs(lo[near], hi[near])
        # boxes first (x and y are separating axes too)
        box = ((hu.max(1)[h] - self._tri_lo[w] > eps)
               & (self._tri_hi[w] - hu.min(1)[h] > eps)).all(1)
        h, w = h[box], w[box]
        order = np.argsort(grp[h], kind="stable")
        h, tri = h[order], self._tri[w[order]]
        _mark_entered(hit, grp[h], lambda part: _sat_depth(hu[h[part]], tri[part]), eps,
                      (4, 16, 64, np.inf), chunk)
        return hit

    def clearance(self, hulls: np.ndarray, cap: float = 0.5) -> float:
        """Smallest distance [cells] from the hulls to a blocked wedge, at most ``cap``;
        negative values are penetration depths."""
        hulls = np.asarray(hulls, dtype=float).reshape(-1, 6, 2)
        return float(self.clearances(hulls, np.zeros(len(hulls), dtype=np.int64), 1, cap)[0])

    def clearances(self, hulls: np.ndarray, owner: np.ndarray, n: int,
                   cap: float = 0.5) -> np.ndarray:
        """(n,) per owner the smallest distance [cells] of its hulls (hull i belongs to
        ``owner[i]``) from a blocked wedge, at most ``cap``; negative: penetration depth (at
        most ``-cap`` for a hull reaching past the blocked border around the map)."""
        out = np.full(n, float(cap))
        hulls = np.asarray(hulls, dtype=float).reshape(-1, 6, 2)
        if len(hulls) == 0:
            return out
        lo = np.floor(hulls.min(axis=1) - cap).astype(np.int64)
        hi = np.floor(hulls.max(axis=1) + cap).astype(np.int64)
        out[np.asarray(owner)[self._beyond(lo, hi)]] = -float(cap)
        near = np.flatnonzero(self._any_blocked(lo, hi))
        if len(near) == 0:
            return out
        hu, own = hulls[near], np.asarray(owner)[near]
        h, w = self._pairs(lo[near], hi[near])
        if len(h) == 0:
            return out
        tri = self._tri[w]
        near = group_min_distance(hu, tri, h, np.arange(len(h)), own[h], n, cap)
        return np.minimum(out, near)


def group_min_distance(hulls: np.ndarray, tris: np.ndarray, hi: np.ndarray, ti: np.ndarray,
                       group: np.ndarray, n: int, cap: float, chunk: int = 20_000) -> np.ndarray:
    """(n,) per group g the smallest :func:`_pair_distance` of the pairs (hulls[hi[k]],
    tris[ti[k]]) with group[k] == g, at most ``cap``. Exact, with pairs pruned first: a pair
    whose boxes lie farther apart than ``cap``, or than the nearest vertex pair of its group
    (an upper bound of the group's distance), cannot be the nearest."""
    out = np.full(n, float(cap))
    if len(hi) == 0:
        return out
    h_lo, h_hi = hulls.min(1), hulls.max(1)
    t_lo, t_hi = tris.min(1), tris.max(1)
    gap = np.maximum(np.maximum(t_lo[ti] - h_hi[hi], h_lo[hi] - t_hi[ti]), 0.0)
    lb = np.sqrt((gap * gap).sum(1))
    keep = np.flatnonzero(lb < cap)
    hi, ti, group, lb = hi[keep], ti[keep], group[keep], lb[keep]
    ub = np.full(n, float(cap))
    for start in range(0, len(hi), chunk):
        sl = slice(start, start + chunk)
        d = hulls[hi[sl]][:, :, None, :] - tris[ti[sl]][:, None, :, :]
        np.minimum.at(ub, group[sl], np.sqrt((d * d).sum(-1)).min(axis=(1, 2)))
    keep = np.flatnonzero(lb <= ub[group] + 1e-12)
    hi, ti, group = hi[keep], ti[keep], group[keep]
    for start in range(0, len(hi), chunk):
        sl = slice(start, start + chunk)
        np.minimum.at(out, group[sl], _pair_distance(hulls[hi[sl]], tris[ti[sl]]))
    return np.minimum(out, cap)


_PAIRS = np.array([(i, j) for i in range(6) for j in range(i + 1, 6)])


def _pair_distance(h: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(p,) distance between the convex hulls h[i] (6 points) and triangles t[i] (cell units),
    or ``-depth`` where they overlap (separating-axis depth)."""
    dep = _sat_depth(h, t)
    # disjoint convex sets: the distance is hull point -> triangle edge or triangle vertex ->
    # hull edge (every chord between hull points lies inside the hull)
    tri_edges = np.stack([t, np.roll(t, -1, axis=1)], axis=2)
    chords = np.stack([h[:, _PAIRS[:, 0]], h[:, _PAIRS[:, 1]]], axis=2)
    dist = np.minimum(_pt_seg(h, tri_edges), _pt_seg(t, chords))
    return np.where(dep > 0, -dep, dist)


def _pt_seg(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """(p,) smallest distance from ``points`` (p, k, 2) to segments ``segs`` (p, s, 2, 2)."""
    a, b = segs[:, :, 0], segs[:, :, 1]
    ab = b - a  # (p, s, 2)
    ap = points[:, :, None, :] - a[:, None, :, :]  # (p, k, s, 2)
    t = np.clip((ap * ab[:, None]).sum(-1) / np.maximum((ab * ab).sum(-1)[:, None], 1e-300),
                0, 1)
    d = ap - t[..., None] * ab[:, None]
    return np.sqrt((d * d).sum(-1)).min(axis=(1, 2)) if len(points) else np.zeros(0)


__all__ = ["MORPHOLOGIES", "BlockedGrid", "OVERLAP_EPS", "STEP_RAD", "group_min_distance",
           "hull_wedges_many", "part_hulls", "placement_pose", "placement_triangles"]
