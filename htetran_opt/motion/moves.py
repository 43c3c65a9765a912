"""Collision-free moves between tiles: direct motions checked by sweep, else a lattice search.

A move from tile s to tile g is a list of *parts* (:mod:`htetran_opt.motion.sweep`: swing,
spin, drive), each one phase of a sequential trajectory segment. It is found in this order:

1. **Direct** (no search): change shape at s (swings along the shape path, B2 still), turn in
   place to g's heading, drive straight to g; or drive straight in s's configuration to g's
   pose point, turn there, change shape at g. Swings and spins are mask look-ups of their
   tabled sweeps; the straight drive is checked on the fly (the hull of every block triangle
   at its start and end, against the blocked wedges around it).
2. **Search**: the shortest path in the configuration graph (nodes: every placement whose four
   blocks are on free wedges; edges: the primitives of :mod:`htetran_opt.motion.primitives`
   whose swept wedges are all free), with edge costs from the energy model; then runs of
   drives are straightened (string pulling with the same straight-drive check).

Every move's cost is priced as driven: translation = total mass x distance driven (the body
translates rigidly), transformation = the tabled cost of each swing made, orientation =
the orientation lever of the shape x the angle turned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from htetran_opt.model.lattice import placement_table, wedge_centroid
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.motion.footprint import block_vertices
from htetran_opt.motion.primitives import lattice
from htetran_opt.motion.sweep import BlockedGrid

_TABLE = placement_table()
#: Drives are checked in pieces of at most this length [cells] (small boxes around them).
PIECE_CELLS = 1.0


@dataclass(frozen=True)
class Part:
    kind: str  # "swing" | "spin" | "drive"
    q_from: np.ndarray  # (6,) cell units (x, y in cells), angles in rad
    q_to: np.ndarray
    morph_from: int
    morph_to: int


@dataclass(frozen=True, eq=False)
class MovePlan:
    """A planned move: its parts, trajectory segment end poses, and its priced terms."""

    parts: tuple[Part, ...]
    method: str  # "direct-source" | "direct-target" | "search"
    terms: tuple[float, float, float]  # translation, transformation, orientation [kg m]
    driven_cells: float = 0.0
    segments: tuple = field(default=(), repr=False)  # end poses (cell units) of each segment

    @property
    def cost(self) -> float:
        return float(sum(self.terms))


def tile_configs(blocks: np.ndarray, morph: np.ndarray, rot: np.ndarray):
    """(n,) configurations and (n, 2) offsets of tiles given by their blocks (n, 4, 3)."""
    c = 4 * np.asarray(morph, dtype=np.int64) + np.asarray(rot, dtype=np.int64)
    off = blocks[:, 0, :2] - _TABLE[c, 0, :2]
    return c, off.astype(np.int64)


class MoveGraph:
    """The configuration graph of one workspace, and move planning on it (cell units)."""

    def __init__(self, ws, robot, model):
        self.ws = ws
        self.cell = float(ws.cell_size_m)
        self.origin = np.asarray(ws.origin, dtype=float)
        self.servo = servo_angles_rad(robot)
        self.lat = lattice(self.servo)
        self.model = model
        self.mass = float(np.sum(model.masses))
        self.grid = BlockedGrid(ws.free)
        ny, nx, _ = ws.free.shape
        self.nx, self.ny = nx, ny
        pad = self.lat.reach + 3
        self.pad = pad
        fp = np.zeros((ny + 2 * pad, nx + 2 * pad, 4), dtype=bool)
        fp[pad:pad + ny, pad:pad + nx] = ws.free
        self._freep = fp
        # offsets o in [-1, nx + 1) x [-1, ny + 1): index (oy + 1, ox + 1)
        self.shape = (ny + 2, nx + 2)
        n_conf = len(_TABLE)
        self.legal = np.stack([self._all_free(_TABLE[c]) for c in range(n_conf)])
        self.node = np.full((n_conf, *self.shape), -1, dtype=np.int64)
        self.node[self.legal] = np.arange(int(self.legal.sum()))
        cfg, oy, ox = np.nonzero(self.legal)
        self.node_cfg, self.node_off = cfg, np.stack([ox - 1, oy - 1], axis=1)
        self.prim_ok = [self._all_free(p.wedges) & self.legal[p.src] for p in self.lat.primitives]
        self.spin_ok = {k: self._all_free(s.wedges) & self.legal[s.src]
                        for k, s in self.lat.spins.items()}
        self._build_edges()

    # ------------------------------------------------------------------ masks and graph
    def _all_free(self, rel: np.ndarray) -> np.ndarray:
        """(ny + 2, nx + 2) True at offsets o where every wedge o + rel is free."""
        out = np.ones(self.shape, dtype=bool)
        h, w = self.shape
        p = self.pad
        for dx, dy, d in np.asarray(rel).reshape(-1, 3).tolist():
            y0, x0 = p - 1 + dy, p - 1 + dx
            out &= self._freep[y0:y0 + h, x0:x0 + w, d]
        return out

    def _prim_cost(self, p) -> float:
        if p.kind == "drive":
            return self.mass * math.hypot(*p.shift) * self.cell
        if p.kind == "swing":
            return float(self.model.transformation[p.src // 4, p.dst // 4])
        return (float(self.model.orientation[p.src // 4]) * math.pi / 2
                + self.mass * math.hypot(*p.landing) * self.cell)

    def _build_edges(self) -> None:
        us, vs, ws, ps = [], [], [], []
        h, w = self.shape
        for i, p in enumerate(self.lat.primitives):
            oy, ox = np.nonzero(self.prim_ok[i])
            ty, tx = oy + p.shift[1], ox + p.shift[0]
            inb = (ty >= 0) & (ty < h) & (tx >= 0) & (tx < w)
            oy, ox, ty, tx = oy[inb], ox[inb], ty[inb], tx[inb]
            v = self.node[p.dst, ty, tx]
            keep = v >= 0
            us.append(self.node[p.src, oy[keep], ox[keep]])
            vs.append(v[keep])
            ws.append(np.full(int(keep.sum()), self._prim_cost(p)))
            ps.append(np.full(int(keep.sum()), i))
        u, v = np.concatenate(us), np.concatenate(vs)
        wt, pr = np.concatenate(ws), np.concatenate(ps)
        n = len(self.node_cfg)
        key = u * n + v
        order = np.lexsort((wt, key))  # per (u, v) keep the cheapest primitive
        key, u, v, wt, pr = key[order], u[order], v[order], wt[order], pr[order]
        first = np.ones(len(key), dtype=bool)
        first[1:] = key[1:] != key[:-1]
        self.edge_key, self.edge_prim = key[first], pr[first]
        self.graph = csr_matrix((wt[first], (u[first], v[first])), shape=(n, n))
        self.n_nodes = n

    def components(self) -> np.ndarray:
        """Strongly connected component label of every node."""
        _, labels = connected_components(self.graph, directed=True, connection="strong")
        return labels

    def nodes_of(self, config: np.ndarray, offset: np.ndarray) -> np.ndarray:
        config, offset = np.asarray(config), np.asarray(offset).reshape(-1, 2)
        oy, ox = offset[:, 1] + 1, offset[:, 0] + 1
        ok = (oy >= 0) & (oy < self.shape[0]) & (ox >= 0) & (ox < self.shape[1])
        out = np.full(len(config), -1, dtype=np.int64)
        out[ok] = self.node[config[ok], oy[ok], ox[ok]]
        return out

    # ------------------------------------------------------------------ poses and checks
    def pose(self, config: int, offset) -> np.ndarray:
        b2 = _TABLE[config][1]
        x, y = wedge_centroid((int(b2[0] + offset[0]), int(b2[1] + offset[1]), int(b2[2])))
        return np.array([x, y, math.pi / 2 * int(b2[2]), *self.servo[config // 4]])

    def drives_clear(self, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
        """(p,) True where the straight drives q_from[i] -> q_to[i] (cell units, same
        configuration) sweep no blocked wedge; checked in pieces of <= PIECE_CELLS."""
        q_from, q_to = np.atleast_2d(q_from), np.atleast_2d(q_to)
        p = len(q_from)
        if p == 0:
            return np.zeros(0, dtype=bool)
        length = np.linalg.norm(q_to[:, :2] - q_from[:, :2], axis=1)
        k = np.maximum(1, np.ceil(length / PIECE_CELLS).astype(np.int64))
        idx = np.repeat(np.arange(p), k)
        start = np.concatenate([[0], np.cumsum(k)[:-1]])
        j = np.arange(len(idx)) - np.repeat(start, k)
        s0 = (j / k[idx])[:, None]
        s1 = ((j + 1) / k[idx])[:, None]
        tri = block_vertices(q_from, 1.0)  # (p, 4, 3, 2)
        delta = (q_to[:, :2] - q_from[:, :2])[idx][:, None, None, :]
        t0 = tri[idx] + s0[:, :, None, None] * delta
        t1 = tri[idx] + s1[:, :, None, None] * delta
        hulls = np.concatenate([t0, t1], axis=2).reshape(-1, 6, 2)  # (pieces * 4, 6, 2)
        hit = self.grid.hulls_hit(hulls).reshape(-1, 4).any(axis=1)
        out = np.ones(p, dtype=bool)
        out[np.unique(idx[hit])] = False
        return out

    # ------------------------------------------------------------------ direct moves
    def _swing_chain(self, config, offset, morph_to):
        """Swings from a placement to ``morph_to`` (B2 still): list of (primitive index,
        config, offset) before each swing, and the final (config, offset)."""
        path = self.lat.shape_path[(config // 4, morph_to)]
        chain, c, o = [], config, np.asarray(offset)
        for m in path[1:]:
            i = next(i for i, p in enumerate(self.lat.primitives)
                     if p.kind == "swing" and p.src == c and p.dst // 4 == m)
            chain.append((i, c, o.copy()))
            p = self.lat.primitives[i]
            c, o = p.dst, o + p.shift
        return chain, c, o

    def _ok_at(self, mask: np.ndarray, offset) -> bool:
        oy, ox = int(offset[1]) + 1, int(offset[0]) + 1
        if not (0 <= oy < self.shape[0] and 0 <= ox < self.shape[1]):
            return False
        return bool(mask[oy, ox])

    def _quarters(self, d_from: int, d_to: int) -> list[int]:
        k = (d_to - d_from) % 4
        return {0: [0], 1: [1], 2: [2, -2], 3: [-1]}[k]

    def _swing_parts(self, chain, end_c):
        parts = []
        for i, c, o in chain:
            p = self.lat.primitives[i]
            q0 = self.pose(c, o)
            q1 = q0.copy()
            q1[3:] = self.servo[p.dst // 4]
            parts.append(Part("swing", q0, q1, c // 4, p.dst // 4))
        return parts

    def direct_known(self, variant: int, k: int, cs: int, os_, cg: int, og) -> MovePlan:
        """The direct move that :meth:`direct_costs` found clear (variant 0 or 1, k quarter
        turns), built without checking again."""
        name = ("direct-source", "direct-target")[variant]
        return self._direct(name, cs, np.asarray(os_), cg, np.asarray(og), True, only_k=k)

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
        for k in self._quarters(d_s, d_g) if only_k is None else [only_k]:
            if variant == "direct-source":
                chain, c1, o1 = self._swing_chain(cs, os_, cg // 4)
                spin_c, spin_o = c1, o1
                spin_key = (c1, k)
            else:
                # the placement of s's shape with B2 on g's B2, spun back to s's heading
                c1, off = _same_b2(cg, cs // 4)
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
            parts = []
            if variant == "direct-source":
                parts += self._swing_parts(chain, c1)
                q = self.pose(c1, o1)
                q = self._spin_parts(parts, q, k, cg // 4)
                q_end = qg.copy()
                q_end[2] = q[2]
                if drive_ok is None and not self.drives_clear(q, q_end)[0]:
                    continue
                if drive_ok is False:
                    continue
                if np.hypot(*(q_end[:2] - q[:2])) > 1e-12:
                    parts.append(Part("drive", q, q_end, cg // 4, cg // 4))
            else:
                q_mid = qs.copy()
                q_mid[:2] = qg[:2]
                if drive_ok is None and not self.drives_clear(qs, q_mid)[0]:
                    continue
                if drive_ok is False:
                    continue
                if np.hypot(*(q_mid[:2] - qs[:2])) > 1e-12:
                    parts.append(Part("drive", qs, q_mid, cs // 4, cs // 4))
                q = self._spin_parts(parts, q_mid, k, cs // 4)
                swings = self._swing_parts(chain, cg)
                for sp in swings:  # continuous heading through the swings
                    a, b = sp.q_from.copy(), sp.q_to.copy()
                    a[2] = b[2] = q[2]
                    parts.append(Part("swing", a, b, sp.morph_from, sp.morph_to))
            mv = self._finish(parts, variant)
            if best is None or mv.cost < best.cost - 1e-12:
                best = mv
        return best

    def _spin_parts(self, parts, q, k, morph):
        for _ in range(abs(k)):
            q1 = q.copy()
            q1[2] += math.copysign(math.pi / 2, k)
            parts.append(Part("spin", q, q1, morph, morph))
            q = q1
        return q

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
        ds, dg = _TABLE[cs, 1, 2], _TABLE[cg, 1, 2]
        turn = (dg - ds) % 4
        quarters = np.where(turn == 3, 1, turn)  # quarter turns made (2 either way)
        qs = self._poses(cs, os_)
        qg = self._poses(cg, og)
        dist = np.linalg.norm(qg[:, :2] - qs[:, :2], axis=1)
        base = self.mass * dist * self.cell + self._tpath()[ms, mg]
        ks = {0: (0,), 1: (1,), 2: (2, -2), 3: (-1,)}
        for vi, variant in enumerate(("direct-source", "direct-target")):
            ok = np.zeros(p, dtype=bool)
            kk = np.zeros(p, dtype=np.int64)
            spin_morph = mg if variant == "direct-source" else ms
            cost = base + self.model.orientation[spin_morph] * quarters * (math.pi / 2)
            for t in range(4):
                for k in ks[t]:
                    sel = np.flatnonzero(turn == t)
                    if len(sel) == 0:
                        continue
                    good = self._direct_masks(variant, k, cs[sel], os_[sel], cg[sel], og[sel])
                    new = sel[good & ~ok[sel]]
                    kk[new] = k
                    ok[new] = True
            cand = np.flatnonzero(ok & (cost < best))
            if len(cand) == 0:
                continue
            if variant == "direct-source":
                q0 = qg[cand].copy()
                q0[:, :2] = qs[cand, :2]
                clear = self.drives_clear(q0, qg[cand])
            else:
                q1 = qs[cand].copy()
                q1[:, :2] = qg[cand, :2]
                clear = self.drives_clear(qs[cand], q1)
            best[cand[clear]] = cost[cand[clear]]
            pick_v[cand[clear]] = vi
            pick_k[cand[clear]] = kk[cand[clear]]
        return (best, pick_v, pick_k) if choice else best

    def _poses(self, c, o) -> np.ndarray:
        b2 = _TABLE[c, 1]
        from htetran_opt.model.lattice import CENTROID_OFFSETS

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
            start_c, start_o, target_m = cs, os_, cg // 4
        else:
            start_c = np.array([_same_b2(int(c), int(m))[0] for c, m in zip(cg, cs // 4,
                                                                             strict=True)],
                               dtype=np.int64)
            start_o = og + np.array([_same_b2(int(c), int(m))[1] for c, m in zip(
                cg, cs // 4, strict=True)]).reshape(-1, 2)
            target_m = cg // 4
        groups = start_c * 8 + target_m
        for key in np.unique(groups):
            sel = np.flatnonzero(groups == key)
            c0, m = int(key // 8), int(key % 8)
            chain, c1, _ = self._swing_chain(c0, np.zeros(2, dtype=np.int64), m)
            o = start_o[sel]
            good = np.ones(len(sel), dtype=bool)
            for i, _, rel in chain:
                good &= self._lookup(self.prim_ok[i], o + rel)
            end_o = o + (self._swing_chain(c0, np.zeros(2, dtype=np.int64), m)[2])
            spin_c, spin_o = (c1, end_o) if variant == "direct-source" else (c0, o)
            kk = k if variant == "direct-source" else -k
            if k != 0:
                good &= self._lookup(self.spin_ok[(spin_c, kk)], spin_o)
            else:
                good &= self._lookup(self.legal[spin_c], spin_o)
            out[sel] = good
        return out

    # ------------------------------------------------------------------ search
    def search(self, src_node: int, dst_node: int, limit: float = np.inf):
        """Shortest configuration-graph path; None when there is none (within ``limit``)."""
        dist, pred = dijkstra(self.graph, directed=True, indices=src_node,
                              return_predecessors=True, limit=limit)
        if not np.isfinite(dist[dst_node]) and np.isfinite(limit):
            dist, pred = dijkstra(self.graph, directed=True, indices=src_node,
                                  return_predecessors=True)
        if not np.isfinite(dist[dst_node]):
            return None
        nodes = [dst_node]
        while nodes[-1] != src_node:
            nodes.append(int(pred[nodes[-1]]))
        nodes = nodes[::-1]
        parts = []
        n = self.n_nodes
        for u, v in zip(nodes[:-1], nodes[1:], strict=True):
            i = int(self.edge_prim[np.searchsorted(self.edge_key, u * n + v)])
            p = self.lat.primitives[i]
            q0 = self.pose(int(self.node_cfg[u]), self.node_off[u])
            q1 = self.pose(int(self.node_cfg[v]), self.node_off[v])
            if parts:  # keep the heading continuous
                q0[2] = parts[-1].q_to[2]
            if p.kind == "drive":
                q1[2] = q0[2]
                parts.append(Part("drive", q0, q1, p.src // 4, p.src // 4))
            elif p.kind == "swing":
                q1[2] = q0[2]
                parts.append(Part("swing", q0, q1, p.src // 4, p.dst // 4))
            else:
                qs = q0.copy()
                qs[2] += p.quarter * math.pi / 2
                q1[2] = qs[2]
                parts.append(Part("spin", q0, qs, p.src // 4, p.src // 4))
                if np.hypot(*(q1[:2] - qs[:2])) > 1e-12:
                    parts.append(Part("drive", qs, q1, p.src // 4, p.src // 4))
        return self._finish(self._straighten(parts), "search")

    def _straighten(self, parts):
        """Replace runs of drives by the farthest straight drive that is clear."""
        out, i = [], 0
        while i < len(parts):
            if parts[i].kind != "drive":
                out.append(parts[i])
                i += 1
                continue
            j = i
            while j + 1 < len(parts) and parts[j + 1].kind == "drive":
                j += 1
            while i <= j:
                ends = np.array([parts[e].q_to for e in range(j, i, -1)])
                starts = np.repeat(parts[i].q_from[None], len(ends), axis=0)
                clear = self.drives_clear(starts, ends) if len(ends) else np.zeros(0, bool)
                e = j - int(np.argmax(clear)) if clear.any() else i
                out.append(Part("drive", parts[i].q_from, parts[e].q_to, parts[i].morph_from,
                                parts[i].morph_to))
                i = e + 1
        return out

    # ------------------------------------------------------------------ pricing
    def _finish(self, parts, method) -> MovePlan:
        tr = tf = ori = 0.0
        driven = 0.0
        for p in parts:
            if p.kind == "drive":
                d = float(np.hypot(*(p.q_to[:2] - p.q_from[:2])))
                driven += d
                tr += self.mass * d * self.cell
            elif p.kind == "swing":
                tf += float(self.model.transformation[p.morph_from, p.morph_to])
            else:
                ori += float(self.model.orientation[p.morph_from]) * abs(p.q_to[2] - p.q_from[2])
        return MovePlan(tuple(parts), method, (tr, tf, ori), driven, _segments(parts))

    def lower_bound(self, ms, xs, hs, mg, xg, hg) -> np.ndarray:
        """A lower bound [kg m] of any move's cost: mass x pose-point distance (poses in cell
        units) + the shape path's swings + the smallest orientation lever x the heading
        change."""
        tpath = self._tpath()
        dxy = np.linalg.norm(np.asarray(xg) - np.asarray(xs), axis=-1)
        dpsi = np.abs((np.asarray(hg) - np.asarray(hs) + np.pi) % (2 * np.pi) - np.pi)
        return (self.mass * dxy * self.cell + tpath[np.asarray(ms), np.asarray(mg)]
                + float(self.model.orientation.min()) * dpsi)

    def _tpath(self) -> np.ndarray:
        k = len(self.servo)
        t = np.zeros((k, k))
        for (a, b), path in self.lat.shape_path.items():
            t[a, b] = sum(self.model.transformation[u, v] for u, v in zip(path[:-1], path[1:],
                                                                          strict=True))
        return t

    def world(self, q: np.ndarray) -> np.ndarray:
        """Pose(s) in cell units -> world metres."""
        q = np.array(q, dtype=float)
        q[..., :2] = q[..., :2] * self.cell + self.origin
        return q

    def clearances_m(self, moves) -> np.ndarray:
        """:meth:`clearance_m` of many moves at once."""
        from htetran_opt.motion.sweep import part_hulls

        hulls, owner = [], []
        for k, mv in enumerate(moves):
            for p in mv.parts:
                h = part_hulls(p.q_from, p.q_to)
                hulls.append(h)
                owner.append(np.full(len(h), k))
        if not hulls:
            return np.full(len(moves), 0.5 * self.cell)
        c = self.grid.clearances(np.concatenate(hulls), np.concatenate(owner), len(moves))
        return np.where(c > -1e-9, np.maximum(c, 0.0), c) * self.cell

    def clearance_m(self, mv: MovePlan) -> float:
        """Smallest distance [m] from the move's swept body to a blocked wedge (half a cell
        when none is nearer)."""
        from htetran_opt.motion.sweep import part_hulls

        hulls = [part_hulls(p.q_from, p.q_to) for p in mv.parts]
        if not hulls:
            return 0.5 * self.cell
        c = self.grid.clearance(np.concatenate(hulls))
        return max(0.0, c) * self.cell if c > -1e-9 else c * self.cell


def _same_b2(config: int, morph: int):
    b2 = _TABLE[config][1]
    for r in range(4):
        c = 4 * morph + r
        if _TABLE[c][1][2] == b2[2]:
            return c, np.array([b2[0] - _TABLE[c][1][0], b2[1] - _TABLE[c][1][1]])
    raise AssertionError("no rotation puts B2 on that wedge")


def _segments(parts) -> tuple:
    """End poses of the trajectory segments: each holds at most one swing, then one spin,
    then one drive (the order of a sequential segment's phases)."""
    rank = {"swing": 0, "spin": 1, "drive": 2}
    out, last = [], -1
    for p in parts:
        r = rank[p.kind]
        if out and r > last:
            out[-1] = p.q_to
        else:
            out.append(p.q_to)
        last = r
    return tuple(out)
