"""Direct moves between two placements: no search, each part a mask look-up or one drive check.

Two motions are tried (:class:`DirectMoves`, mixed into :class:`~htetran_opt.motion.moves.
MoveGraph`):

- ``direct-source``: change shape at s (swings along the shape path, B2 still), turn in place
  to g's heading, drive straight to g;
- ``direct-target``: drive straight in s's configuration to g's pose point, turn there,
  change shape at g.

Swings and spins are look-ups of their tabled sweeps (``prim_ok``, ``spin_ok``); the straight
drive is checked on the fly (``drives_clear``). :meth:`DirectMoves.direct_costs` prices many
pairs at once; :meth:`DirectMoves.direct` builds the same motions one at a time.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from htetran_opt.model.lattice import CENTROID_OFFSETS, MORPHOLOGIES, placement_table
from htetran_opt.motion.parts import MovePlan, Part
from htetran_opt.motion.primitives import _same_b2_config

_TABLE = placement_table()
#: quarter turns tried per heading change (in quarters, mod 4): a half turn either way
_KS = {0: (0,), 1: (1,), 2: (2, -2), 3: (-1,)}


@cache
def _same_b2_table() -> tuple[np.ndarray, np.ndarray]:
    """(20, 5) configuration of shape m with B2 on configuration c's B2, and (20, 5, 2) the
    offset change to it (``primitives._same_b2_config`` of every pair, for look-ups)."""
    n_conf, n_m = len(_TABLE), len(MORPHOLOGIES)
    conf = np.zeros((n_conf, n_m), dtype=np.int64)
    off = np.zeros((n_conf, n_m, 2), dtype=np.int64)
    for c in range(n_conf):
        for m in range(n_m):
            conf[c, m], off[c, m] = _same_b2_config(c, m)
    return conf, off


def same_b2(config: int, morph: int) -> tuple[int, np.ndarray]:
    """The configuration of ``morph`` whose B2 lies on ``config``'s B2, and the offset change."""
    conf, off = _same_b2_table()
    return int(conf[config, morph]), off[config, morph].copy()


class DirectMoves:
    """Direct moves; needs the graph's ``lat``, ``servo``, ``shape``, ``legal``, ``prim_ok``,
    ``spin_ok``, ``mass``, ``cell``, ``model``, ``pose``, ``drives_clear``, ``_tpath`` and
    ``_finish``."""

    def _swing_chain(self, config, offset, morph_to):
        """Swings from a placement to ``morph_to`` (B2 still): list of (primitive index,
        config, offset) before each swing, and the final (config, offset)."""
        path = self.lat.shape_path[(config // 4, morph_to)]
        chain, c, o = [], config, np.asarray(offset)
        for m in path[1:]:
            i = self._swing_index(c, m)
            chain.append((i, c, o.copy()))
            p = self.lat.primitives[i]
            c, o = p.dst, o + p.shift
        return chain, c, o

    def _swing_index(self, config: int, morph: int) -> int:
        idx = self.__dict__.setdefault("_swing_idx", {})
        if (config, morph) not in idx:
            idx[(config, morph)] = next(
                i for i, p in enumerate(self.lat.primitives)
                if p.kind == "swing" and p.src == config and p.dst // 4 == morph)
        return idx[(config, morph)]

    def _ok_at(self, mask: np.ndarray, offset) -> bool:
        oy, ox = int(offset[1]) + 1, int(offset[0]) + 1
        if not (0 <= oy < self.shape[0] and 0 <= ox < self.shape[1]):
            return False
        return bool(mask[oy, ox])

    def _swing_parts(self, chain):
        parts = []
        for i, c, o in chain:
            p = self.lat.primitives[i]
            q0 = self.pose(c, o)
            q1 = q0.copy()
            q1[3:] = self.servo[p.dst // 4]
            parts.append(Part("swing", q0, q1, c // 4, p.dst // 4))
        return parts

    def _spin_parts(self, parts, q, k, morph):
        for _ in range(abs(k)):
            q1 = q.copy()
            q1[2] += math.copysign(math.pi / 2, k)
            parts.append(Part("spin", q, q1, morph, morph))
            q = q1
        return q

    def direct_known(self, variant: int, k: int, cs: int, os_, cg: int, og) -> MovePlan:
        """The direct move that :meth:`direct_costs` found clear (variant 0 or 1, k quarter
        turns), built without checking the drive again. Never None (callers cache the move):
        a move that cannot be built so is an error, not a missing move."""
        name = ("direct-source", "direct-target")[variant]
        mv = self._direct(name, cs, np.asarray(os_), cg, np.asarray(og), True, only_k=k)
        if mv is None:
            at_s, at_g = (tuple(int(v) for v in o) for o in (os_, og))
            raise RuntimeError(f"direct_known: {name} with {k} quarter turn(s) from "
                               f"configuration {cs} at {at_s} to {cg} at {at_g} is not clear "
                               f"by its look-ups (direct_costs disagrees)")
        return mv

    def direct(self, cs: int, os_, cg: int, og, drive_ok: bool | None = None):
        """The cheaper of the two direct moves that is clear, or None."""
        best = None
        for variant in ("direct-source", "direct-target"):
            mv = self._direct(variant, cs, np.asarray(os_), cg, np.asarray(og), drive_ok)
            if mv is not None and (best is None or mv.cost < best.cost - 1e-12):
                best = mv
        return best

    def _direct(self, variant, cs, os_, cg, og, drive_ok, only_k=None):
        d_s, d_g = int(_TABLE[cs][1][2]), int(_TABLE[cg][1][2])
        qs, qg = self.pose(cs, os_), self.pose(cg, og)
        best = None
        for k in _KS[(d_g - d_s) % 4] if only_k is None else [only_k]:
            if variant == "direct-source":
                chain, c1, o1 = self._swing_chain(cs, os_, cg // 4)
                spin_c, spin_o, spin_key = c1, o1, (c1, k)
            else:
                # the placement of s's shape with B2 on g's B2, spun back to s's heading
                c1, off = same_b2(cg, cs // 4)
                o1 = og + off
                spin_c, spin_o, spin_key = c1, o1, (c1, -k)
                chain, c_end, o_end = self._swing_chain(c1, o1, cg // 4)
                if c_end != cg or not np.array_equal(o_end, og):
                    continue
            if drive_ok is not True and not all(self._ok_at(self.prim_ok[i], o)
                                                for i, _, o in chain):
                continue
            if k != 0 and not self._ok_at(self.spin_ok[spin_key], spin_o):
                continue
            if k == 0 and not self._ok_at(self.legal[spin_c], spin_o):
                continue
            if drive_ok is False:
                continue
            parts = []
            if variant == "direct-source":
                parts += self._swing_parts(chain)
                q = self._spin_parts(parts, self.pose(c1, o1), k, cg // 4)
                q_end = qg.copy()
                q_end[2] = q[2]
                if drive_ok is None and not self.drives_clear(q, q_end)[0]:
                    continue
                if np.hypot(*(q_end[:2] - q[:2])) > 1e-12:
                    parts.append(Part("drive", q, q_end, cg // 4, cg // 4))
            else:
                q_mid = qs.copy()
                q_mid[:2] = qg[:2]
                if drive_ok is None and not self.drives_clear(qs, q_mid)[0]:
                    continue
                if np.hypot(*(q_mid[:2] - qs[:2])) > 1e-12:
                    parts.append(Part("drive", qs, q_mid, cs // 4, cs // 4))
                q = self._spin_parts(parts, q_mid, k, cs // 4)
                for sp in self._swing_parts(chain):  # continuous heading through the swings
                    a, b = sp.q_from.copy(), sp.q_to.copy()
                    a[2] = b[2] = q[2]
                    parts.append(Part("swing", a, b, sp.morph_from, sp.morph_to))
            mv = self._finish(parts, variant)
            if best is None or mv.cost < best.cost - 1e-12:
                best = mv
        return best

    def direct_costs(self, cs, os_, cg, og, *, choice: bool = False):
        """(p,) cost [kg m] of the cheaper clear direct move of each pair (inf when neither
        is clear), vectorised; :meth:`direct` builds the same motions one at a time. With
        ``choice``: also the variant (0 source, 1 target, -1 none) and quarter turns of each."""
        cs, cg = np.asarray(cs, dtype=np.int64), np.asarray(cg, dtype=np.int64)
        os_, og = np.asarray(os_).reshape(-1, 2), np.asarray(og).reshape(-1, 2)
        p = len(cs)
        best = np.full(p, np.inf)
        pick_v = np.full(p, -1, dtype=np.int64)
        pick_k = np.zeros(p, dtype=np.int64)
        if p == 0:
            return (best, pick_v, pick_k) if choice else best
        ms, mg = cs // 4, cg // 4
        turn = (_TABLE[cg, 1, 2] - _TABLE[cs, 1, 2]) % 4
        quarters = np.where(turn == 3, 1, turn)  # quarter turns made (2 either way)
        qs, qg = self._poses(cs, os_), self._poses(cg, og)
        dist = np.linalg.norm(qg[:, :2] - qs[:, :2], axis=1)
        base = self.mass * dist * self.cell + self._tpath()[ms, mg]
        for vi, variant in enumerate(("direct-source", "direct-target")):
            ok = np.zeros(p, dtype=bool)
            kk = np.zeros(p, dtype=np.int64)
            spin_morph = mg if variant == "direct-source" else ms
            cost = base + self.model.orientation[spin_morph] * quarters * (math.pi / 2)
            for t in range(4):
                sel = np.flatnonzero(turn == t)
                for k in _KS[t] if len(sel) else ():
                    good = self._direct_masks(variant, k, cs[sel], os_[sel], cg[sel], og[sel])
                    new = sel[good & ~ok[sel]]
                    kk[new] = k
                    ok[new] = True
            cand = np.flatnonzero(ok & (cost < best))
            if len(cand) == 0:
                continue
            # the drive: from s's pose point in g's configuration, or to g's in s's
            a, b = (qg[cand].copy(), qg[cand]) if vi == 0 else (qs[cand], qs[cand].copy())
            if vi == 0:
                a[:, :2] = qs[cand, :2]
            else:
                b[:, :2] = qg[cand, :2]
            clear = cand[self.drives_clear(a, b)]
            best[clear] = cost[clear]
            pick_v[clear] = vi
            pick_k[clear] = kk[clear]
        return (best, pick_v, pick_k) if choice else best

    def _poses(self, c, o) -> np.ndarray:
        b2 = _TABLE[c, 1]
        xy = b2[:, :2] + o + CENTROID_OFFSETS[b2[:, 2]]
        return np.column_stack([xy, math.pi / 2 * b2[:, 2], self.servo[c // 4]])

    def _lookup(self, mask: np.ndarray, o: np.ndarray) -> np.ndarray:
        oy, ox = o[:, 1] + 1, o[:, 0] + 1
        inb = (oy >= 0) & (oy < self.shape[0]) & (ox >= 0) & (ox < self.shape[1])
        out = np.zeros(len(o), dtype=bool)
        out[inb] = mask[oy[inb], ox[inb]]
        return out

    def _direct_masks(self, variant, k, cs, os_, cg, og) -> np.ndarray:
        """Swings and spin of a direct move clear (look-ups), per pair, for quarter turns k."""
        out = np.zeros(len(cs), dtype=bool)
        if variant == "direct-source":
            start_c, start_o = cs, os_
        else:
            conf, off = _same_b2_table()
            start_c, start_o = conf[cg, cs // 4], og + off[cg, cs // 4]
        groups = start_c * 8 + cg // 4
        for key in np.unique(groups):
            sel = np.flatnonzero(groups == key)
            c0, m = int(key // 8), int(key % 8)
            chain, c1, end_rel = self._swing_chain(c0, np.zeros(2, dtype=np.int64), m)
            o = start_o[sel]
            good = np.ones(len(sel), dtype=bool)
            for i, _, rel in chain:
                good &= self._lookup(self.prim_ok[i], o + rel)
            spin_c, spin_o = (c1, o + end_rel) if variant == "direct-source" else (c0, o)
            kk = k if variant == "direct-source" else -k
            if k != 0:
                good &= self._lookup(self.spin_ok[(spin_c, kk)], spin_o)
            else:
                good &= self._lookup(self.legal[spin_c], spin_o)
            out[sel] = good
        return out
