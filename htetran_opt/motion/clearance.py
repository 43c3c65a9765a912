"""Clearance of planned moves: the smallest distance of the swept body from a blocked wedge.

A swing or a spin made at a lattice placement sweeps the same body wherever it is made (the
lattice is invariant under whole-cell shifts), so its distance to each wedge near it is
measured once per primitive, with the same hulls and distances as :class:`~htetran_opt.
motion.sweep.BlockedGrid` (the first time that wedge is blocked where the part is made); at a
placement its clearance is then the smallest tabled distance among the wedges blocked there,
a mask look-up. Drives, and any part not made at a placement, are measured on the fly from
their hulls.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from htetran_opt.model.lattice import CENTROID_OFFSETS, placement_table
from htetran_opt.motion.footprint import wedge_vertices
from htetran_opt.motion.sweep import group_min_distance, part_hulls, placement_pose

_TABLE = placement_table()
#: Clearances are capped at this distance [cells] (plan.json says "at most half a cell").
CAP_CELLS = 0.5
_QUARTER = math.pi / 2


class _Table:
    """One tabled part at the lattice point (0, 0): the wedges (k, 3) within ``CAP_CELLS`` of
    its hulls' box and their distances to the hulls, computed when first needed (NaN until
    then: a wedge that is never blocked where the part is made is never measured)."""

    def __init__(self, hulls: np.ndarray):
        self.hulls = hulls
        lo = np.floor(hulls.reshape(-1, 2).min(axis=0) - CAP_CELLS).astype(np.int64)
        hi = np.floor(hulls.reshape(-1, 2).max(axis=0) + CAP_CELLS).astype(np.int64)
        cx, cy, d = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1),
                                np.arange(4), indexing="ij")
        self.rel = np.stack([cx.ravel(), cy.ravel(), d.ravel()], axis=1)
        self.dist = np.full(len(self.rel), np.nan)

    def distances(self, need: np.ndarray) -> np.ndarray:
        """(k,) the distances, measured first where ``need`` and not yet known."""
        todo = np.flatnonzero(need & np.isnan(self.dist))
        if len(todo):
            tri = wedge_vertices(self.rel[todo], 1.0, (0.0, 0.0))
            h = np.repeat(np.arange(len(self.hulls)), len(todo))
            t = np.tile(np.arange(len(todo)), len(self.hulls))
            self.dist[todo] = group_min_distance(self.hulls, tri, h, t, t, len(todo), CAP_CELLS)
        return self.dist


@cache
def _tables(lat) -> dict:
    """Per tabled part of a lattice, its :class:`_Table`: ``("swing", primitive)`` and
    ``("spin", config, j, sign)``, the quarter turn by ``sign`` that starts ``j`` quarters
    (0 or 1) after configuration ``config``'s heading, about its pose point."""
    out = {}
    for i, p in enumerate(lat.primitives):
        if p.kind == "swing":
            q0 = placement_pose(p.src, (0, 0), lat.servo)
            q1 = q0.copy()
            q1[3:] = lat.servo[p.dst // 4]
            out[("swing", i)] = _Table(part_hulls(q0, q1))
    for c in range(len(_TABLE)):
        for sign in (1, -1):
            for j in (0, 1):
                q0 = placement_pose(c, (0, 0), lat.servo)
                q0[2] += sign * j * _QUARTER
                q1 = q0.copy()
                q1[2] += sign * _QUARTER
                out[("spin", c, j, sign)] = _Table(part_hulls(q0, q1))
    return out


def _placement(q: np.ndarray, morph: int):
    """(config, offset) when pose q (cell units) is a lattice placement of shape ``morph``,
    else None."""
    quarters = q[2] / _QUARTER
    d = round(quarters)
    if abs(quarters - d) > 1e-9:
        return None
    d %= 4
    cell = q[:2] - CENTROID_OFFSETS[d]
    if np.abs(cell - np.round(cell)).max() > 1e-9:
        return None
    rot = next(r for r in range(4) if _TABLE[4 * morph + r][1][2] == d)
    c = 4 * morph + rot
    return c, np.round(cell).astype(np.int64) - _TABLE[c][1][:2]


class Clearances:
    """Move clearances; needs the graph's ``lat``, ``grid``, ``cell``, ``pad``, ``_freep``
    and ``_swing_index``."""

    def _table_key(self, part):
        """(table key, offset) of a swing or spin part made at a lattice placement, else
        None."""
        if part.kind == "swing":
            at = _placement(part.q_from, part.morph_from)
            if at is None:
                return None
            return ("swing", self._swing_index(at[0], part.morph_to)), at[1]
        if part.kind != "spin":
            return None
        turn = part.q_to[2] - part.q_from[2]
        if abs(abs(turn) - _QUARTER) > 1e-9:
            return None
        sign = 1 if turn > 0 else -1
        # the quarter turn from a placement, the second of a half turn, or either one backwards
        for q, j, s in ((part.q_from, 0, sign), (part.q_to, 0, -sign)):
            for jj in (j, 1):
                anchor = q.copy()
                anchor[2] -= s * jj * _QUARTER
                at = _placement(anchor, part.morph_from)
                if at is not None:
                    return ("spin", at[0], jj, s), at[1]
        return None

    def clearances_m(self, moves) -> np.ndarray:
        """(len(moves),) smallest distance [m] from each move's swept body to a blocked wedge
        (half a cell when none is nearer; negative: penetration depth)."""
        out = np.full(len(moves), CAP_CELLS)
        tables = _tables(self.lat)
        tabled: dict = {}
        hulls, owner = [], []
        for k, mv in enumerate(moves):
            for p in mv.parts:
                key = self._table_key(p)
                if key is None:
                    h = part_hulls(p.q_from, p.q_to)
                    hulls.append(h)
                    owner.append(np.full(len(h), k))
                else:
                    tabled.setdefault(key[0], []).append((k, key[1]))
        for key, uses in tabled.items():
            tab = tables[key]
            rel = tab.rel
            who = np.array([u[0] for u in uses])
            off = np.array([u[1] for u in uses])  # (u, 2)
            x = off[:, None, 0] + rel[None, :, 0] + self.pad
            y = off[:, None, 1] + rel[None, :, 1] + self.pad
            fy, fx, _ = self._freep.shape
            inside = (x >= 0) & (x < fx) & (y >= 0) & (y < fy)
            d = np.broadcast_to(rel[None, :, 2], x.shape)
            # outside the map counts as blocked, as in BlockedGrid
            blocked = ~inside
            blocked[inside] = ~self._freep[y[inside], x[inside], d[inside]]
            dist = tab.distances(blocked.any(axis=0))
            near = np.where(blocked, dist[None, :], CAP_CELLS).min(axis=1)
            np.minimum.at(out, who, near)
        if hulls:
            c = self.grid.clearances(np.concatenate(hulls), np.concatenate(owner), len(moves),
                                     CAP_CELLS)
            out = np.minimum(out, c)
        return np.where(out > -1e-9, np.maximum(out, 0.0), out) * self.cell

    def clearance_m(self, mv) -> float:
        """Smallest distance [m] from the move's swept body to a blocked wedge (half a cell
        when none is nearer), measured on the fly from the hulls of every part."""
        hulls = [part_hulls(p.q_from, p.q_to) for p in mv.parts]
        if not hulls:
            return CAP_CELLS * self.cell
        c = self.grid.clearance(np.concatenate(hulls), CAP_CELLS)
        return max(0.0, c) * self.cell if c > -1e-9 else c * self.cell
