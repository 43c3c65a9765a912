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

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from htetran_opt.model.lattice import CENTROID_OFFSETS, placement_table
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.motion.clearance import Clearances
from htetran_opt.motion.direct import DirectMoves
from htetran_opt.motion.footprint import block_vertices
from htetran_opt.motion.parts import MovePlan, Part, price_parts
from htetran_opt.motion.primitives import lattice
from htetran_opt.motion.sweep import BlockedGrid, placement_pose

_TABLE = placement_table()
#: Drives are checked in pieces of at most this length [cells] (small boxes around them).
PIECE_CELLS = 1.0
#: The pieces of drives are checked in rounds (pieces 0, then 1-2, 3-6, the rest), each only
#: for the drives not found blocked yet.
PIECE_ROUNDS = (1, 3, 7, np.inf)
#: Memoised drive checks are made this many drives a call at most (bounded temporary arrays;
#: the memo itself grows with the graph's life).
DRIVE_BATCH = 2048
#: Bounded searches run on the window of the map their cost limit can reach; sources are
#: batched by blocks of this many cells a side.
WINDOW_BLOCK = 8
#: A window holding more than this share of the graph's nodes searches the whole graph.
WINDOW_MAX_SHARE = 0.5


def tile_configs(blocks: np.ndarray, morph: np.ndarray, rot: np.ndarray):
    """(n,) configurations and (n, 2) offsets of tiles given by their blocks (n, 4, 3)."""
    c = 4 * np.asarray(morph, dtype=np.int64) + np.asarray(rot, dtype=np.int64)
    off = blocks[:, 0, :2] - _TABLE[c, 0, :2]
    return c, off.astype(np.int64)


class MoveGraph(DirectMoves, Clearances):
    """The configuration graph of one workspace, and move planning on it (cell units).

    Do not mutate a graph after construction: its clearance look-ups (``grid``, ``legal``,
    ``prim_ok``, ``spin_ok``) are read by the memoised direct costs and drive checks
    (``_direct_memo``, ``_drive_memo``), which would keep answering for the old ones. Build a
    new graph for another workspace or other clearances."""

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
        # pose point - offset of every configuration: how far apart two can be [cells]
        rel = _TABLE[:, 1, :2] + CENTROID_OFFSETS[_TABLE[:, 1, 2]]
        self._pose_margin = float(np.ptp(rel, axis=0).max()) + 1e-9
        self._tpath_table = None
        self._direct_memo: dict[int, tuple[float, int, int]] = {}
        self._drive_memo: dict[bytes, bool] = {}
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
        """(6,) pose in cell units of placement ``config`` at cell ``offset``."""
        return placement_pose(config, offset, self.servo)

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
        tri = block_vertices(q_from, 1.0)  # (p, 4, 3, 2)
        delta = q_to[:, :2] - q_from[:, :2]
        hit = np.zeros(p, dtype=bool)
        lo = 0
        for hi in PIECE_ROUNDS:  # a drive found blocked has its later pieces left unchecked
            sel = np.flatnonzero((j >= lo) & (j < hi) & ~hit[idx])
            lo = hi
            if len(sel) == 0:
                continue
            ii, jj = idx[sel], j[sel]
            s0 = (jj / k[ii])[:, None, None, None]
            s1 = ((jj + 1) / k[ii])[:, None, None, None]
            d = delta[ii][:, None, None, :]
            hulls = np.concatenate([tri[ii] + s0 * d, tri[ii] + s1 * d], axis=2)
            hit |= self.grid.groups_hit(hulls.reshape(-1, 6, 2), np.repeat(ii, 4), p)
        return ~hit

    def direct_costs(self, cs, os_, cg, og, *, choice: bool = False):
        """:meth:`DirectMoves.direct_costs`, memoised by lattice node pair: a pair's direct
        move depends on its two placements only, and the planner asks for the same pairs again
        (the searches of several weights, every round of the pose choice). Placements without
        a node are priced each time."""
        cs, cg = np.asarray(cs, dtype=np.int64), np.asarray(cg, dtype=np.int64)
        os_, og = np.asarray(os_).reshape(-1, 2), np.asarray(og).reshape(-1, 2)
        u, v = self.nodes_of(cs, os_), self.nodes_of(cg, og)
        key = np.where((u >= 0) & (v >= 0), u * self.n_nodes + v, -1)
        memo = self._direct_memo
        got = [memo.get(k) for k in key.tolist()]
        todo = np.array([i for i, g in enumerate(got) if g is None], dtype=np.int64)
        if len(todo):
            keys, first = np.unique(key[todo], return_index=True)
            new = todo[first]  # one of each missing pair (keys -1: each placement its own)
            if keys[0] < 0:
                new = np.concatenate([todo[key[todo] < 0], new[1:]])
            c, var, k = DirectMoves.direct_costs(self, cs[new], os_[new], cg[new], og[new],
                                                 choice=True)
            rows = zip(c.tolist(), var.tolist(), k.tolist(), strict=True)
            for i, row in zip(new.tolist(), rows, strict=True):
                got[i] = row
                if key[i] >= 0:
                    memo[int(key[i])] = row
            for i in todo.tolist():
                if got[i] is None:
                    got[i] = memo[int(key[i])]
        p = len(cs)
        best = np.array([g[0] for g in got], dtype=float).reshape(p)
        if not choice:
            return best
        return (best, np.array([g[1] for g in got], dtype=np.int64).reshape(p),
                np.array([g[2] for g in got], dtype=np.int64).reshape(p))

    # ------------------------------------------------------------------ search
    def _reach_cells(self, limit: float) -> float:
        """How far [cells] a node's offset can lie from its source's on a path costing at most
        ``limit``: every primitive costs at least mass x cell x the distance its pose point
        moves (swings keep B2 still, turns pay their landing drive), and the pose point lies
        within ``_pose_margin`` of the offset."""
        unit = self.mass * self.cell
        if not np.isfinite(limit) or unit <= 0:
            return np.inf
        return float(limit) / unit + self._pose_margin

    def _window(self, lo, hi) -> np.ndarray | None:
        """Sorted nodes whose offsets lie in the box [lo, hi] (cells, inclusive), or None when
        that is most of the graph (search it whole)."""
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            return None
        h, w = self.shape
        x0, y0 = (max(int(math.floor(v)) + 1, 0) for v in lo)
        x1, y1 = min(int(math.ceil(hi[0])) + 2, w), min(int(math.ceil(hi[1])) + 2, h)
        ids = self.node[:, y0:max(y0, y1), x0:max(x0, x1)].ravel()
        ids = ids[ids >= 0]  # ascending: nodes are numbered in (config, oy, ox) order
        return None if len(ids) > WINDOW_MAX_SHARE * self.n_nodes else ids

    def _dijkstra(self, ids, sources, limit, predecessors=False):
        """Dijkstra from global ``sources`` on the window ``ids`` (None: the whole graph)."""
        if ids is None:
            return dijkstra(self.graph, directed=True, indices=sources, limit=limit,
                            return_predecessors=predecessors)
        sub = self.graph[ids][:, ids]
        return dijkstra(sub, directed=True, indices=np.searchsorted(ids, sources), limit=limit,
                        return_predecessors=predecessors)

    @staticmethod
    def _local(ids, nodes) -> tuple[np.ndarray, np.ndarray]:
        """Positions of global ``nodes`` in the window ``ids`` and whether they are in it."""
        nodes = np.asarray(nodes)
        if ids is None:
            return nodes, np.ones(nodes.shape, dtype=bool)
        pos = np.clip(np.searchsorted(ids, nodes), 0, max(len(ids) - 1, 0))
        return pos, (ids[pos] == nodes) if len(ids) else np.zeros(nodes.shape, dtype=bool)

    def distances(self, src, dst, limit, chunk: int = 16) -> np.ndarray:
        """(m,) configuration-graph distances [kg m] of src[i] -> dst[i] (nodes) where at most
        ``limit[i]``, inf beyond. Sources are grouped by blocks of ``WINDOW_BLOCK`` cells and,
        within a block, by their largest limit (``chunk`` at a time); each group is searched
        on the window of the map its limit can reach: the same distances as on the whole
        graph, without touching (or allocating for) the rest of the map."""
        src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
        limit = np.broadcast_to(np.asarray(limit, dtype=float), src.shape)
        out = np.full(len(src), np.inf)
        if len(src) == 0:
            return out
        sources, inv = np.unique(src, return_inverse=True)
        inv = inv.ravel()
        reach = np.full(len(sources), -np.inf)
        np.maximum.at(reach, inv, limit)
        off = self.node_off[sources]
        _, block = np.unique(off // WINDOW_BLOCK, axis=0, return_inverse=True)
        order = np.lexsort((reach, block.ravel()))
        pairs = np.argsort(inv, kind="stable")  # pairs grouped by source
        first = np.searchsorted(inv[pairs], np.arange(len(sources) + 1))
        block = block.ravel()[order]
        cuts = np.flatnonzero(np.diff(block)) + 1
        for run in np.split(order, cuts):
            for lo in range(0, len(run), chunk):
                ss = run[lo:lo + chunk]
                lim = float(reach[ss].max())
                r = self._reach_cells(lim)
                ids = self._window(off[ss].min(axis=0) - r, off[ss].max(axis=0) + r)
                d = np.atleast_2d(self._dijkstra(ids, sources[ss], lim))
                mine = np.concatenate([pairs[first[k]:first[k + 1]] for k in ss])
                srt = np.argsort(sources[ss])  # the rows of d, looked up by source
                row = srt[np.searchsorted(sources[ss][srt], src[mine])]
                col, inside = self._local(ids, dst[mine])
                got = np.where(inside, d[row, col], np.inf)
                out[mine] = np.where(got <= limit[mine] + 1e-9, got, np.inf)
        return out

    def search(self, src_node: int, dst_node: int, limit: float = np.inf):
        """Shortest configuration-graph path; None when there is none. ``limit`` [kg m]: the
        path is first looked for on the window of the map that cost can reach, then on the
        whole graph."""
        parts = self._path_parts(src_node, dst_node, limit)
        return None if parts is None else self._finish(self._straighten(parts), "search")

    def search_many(self, src_nodes, dst_nodes, limits) -> list[MovePlan | None]:
        """:meth:`search` of many node pairs (limits per pair): the same moves, their runs of
        drives straightened together (one batch of drive checks per step for all)."""
        raw = [self._path_parts(int(s), int(d), float(lim))
               for s, d, lim in zip(np.asarray(src_nodes).tolist(),
                                    np.asarray(dst_nodes).tolist(),
                                    np.broadcast_to(limits, np.shape(src_nodes)).tolist(),
                                    strict=True)]
        found = [k for k, parts in enumerate(raw) if parts is not None]
        out: list[MovePlan | None] = [None] * len(raw)
        for k, parts in zip(found, self._straighten_many([raw[k] for k in found]),
                            strict=True):
            out[k] = self._finish(parts, "search")
        return out

    def _path_parts(self, src_node: int, dst_node: int, limit: float):
        """The parts of the shortest path (before straightening), or None (see search)."""
        nodes = None
        if np.isfinite(limit):
            o = self.node_off[src_node]
            r = self._reach_cells(limit)
            nodes = self._path(self._window(o - r, o + r), src_node, dst_node, limit)
        if nodes is None:
            nodes = self._path(None, src_node, dst_node, np.inf)
        if nodes is None:
            return None
        parts = []
        path = np.asarray(nodes, dtype=np.int64)
        prims = self.edge_prim[np.searchsorted(self.edge_key,
                                               path[:-1] * self.n_nodes + path[1:])].tolist()
        poses = [self.pose(int(self.node_cfg[u]), self.node_off[u]) for u in nodes]
        for k, i in enumerate(prims):
            p = self.lat.primitives[i]
            q0, q1 = poses[k].copy(), poses[k + 1].copy()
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
        return parts

    def _path(self, ids, src_node: int, dst_node: int, limit: float) -> list[int] | None:
        """Global nodes of the shortest path on the window ``ids`` (None: whole graph)."""
        (s, t), inside = self._local(ids, [src_node, dst_node])
        if not inside.all():
            return None
        dist, pred = self._dijkstra(ids, src_node, limit, predecessors=True)
        if not np.isfinite(dist[t]):
            return None
        nodes = [int(t)]
        while nodes[-1] != s:
            nodes.append(int(pred[nodes[-1]]))
        local = np.array(nodes[::-1])
        return (local if ids is None else ids[local]).tolist()

    def _straighten(self, parts):
        """Replace runs of drives by the farthest straight drive that is clear, from the
        run's start, then from the part after that drive's end, ..."""
        return self._straighten_many([parts])[0]

    def _straighten_many(self, paths):
        """:meth:`_straighten` of several paths' parts: every unfinished run of drives of
        every path takes its next step in one batch of drive checks."""
        runs = []  # (path, first part, last part) of each run of drives
        for n, parts in enumerate(paths):
            k = 0
            while k < len(parts):
                if parts[k].kind != "drive":
                    k += 1
                    continue
                j = k
                while j + 1 < len(parts) and parts[j + 1].kind == "drive":
                    j += 1
                runs.append((n, k, j))
                k = j + 1
        steps: list[list[tuple[int, int]]] = [[] for _ in runs]
        at = {r: i for r, (_, i, _) in enumerate(runs)}  # each unfinished run's next start
        while at:
            starts, ends = [], []
            for r, i in at.items():
                n, _, j = runs[r]
                es = range(j, i, -1)
                starts += [paths[n][i].q_from] * len(es)
                ends += [paths[n][e].q_to for e in es]
            clear = (self._drives_clear_memo(np.array(starts), np.array(ends)).tolist()
                     if ends else [])
            pos, nxt = 0, {}
            for r, i in at.items():
                j = runs[r][2]
                e = i  # one primitive: always clear
                for c, ok in zip(range(j, i, -1), clear[pos:pos + j - i], strict=True):
                    if ok:  # the farthest clear end (clearance is not monotone in e)
                        e = c
                        break
                pos += j - i
                steps[r].append((i, e))
                if e < j:
                    nxt[r] = e + 1
            at = nxt
        out = [[] for _ in paths]
        by_start = {(n, i): r for r, (n, i, _) in enumerate(runs)}
        for n, parts in enumerate(paths):
            k = 0
            while k < len(parts):
                r = by_start.get((n, k))
                if r is None:
                    out[n].append(parts[k])
                    k += 1
                    continue
                for i, e in steps[r]:
                    out[n].append(Part("drive", parts[i].q_from, parts[e].q_to,
                                       parts[i].morph_from, parts[i].morph_to))
                k = runs[r][2] + 1
        return out

    def _drives_clear_memo(self, q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
        """:meth:`drives_clear`, memoised by the drives' exact end poses: searches from nearby
        tiles straighten the same runs of drives again. Only the drives not met before are
        checked, in one call."""
        q_from = np.ascontiguousarray(q_from, dtype=float)
        q_to = np.ascontiguousarray(q_to, dtype=float)
        memo = self._drive_memo
        keys = [a.tobytes() + b.tobytes() for a, b in zip(q_from, q_to, strict=True)]
        got = [memo.get(k) for k in keys]
        todo = [k for k, g in enumerate(got) if g is None]
        for lo in range(0, len(todo), DRIVE_BATCH):
            part = todo[lo:lo + DRIVE_BATCH]
            for k, ok in zip(part, self.drives_clear(q_from[part], q_to[part]).tolist(),
                             strict=True):
                memo[keys[k]] = got[k] = ok
        return np.array(got, dtype=bool)

    # ------------------------------------------------------------------ pricing
    def _finish(self, parts, method) -> MovePlan:
        return price_parts(parts, self.mass, self.cell, self.model, method)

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
        """(5, 5) cost [kg m] of the swings along each shape path."""
        if self._tpath_table is None:
            k = len(self.servo)
            t = np.zeros((k, k))
            for (a, b), path in self.lat.shape_path.items():
                t[a, b] = sum(self.model.transformation[u, v]
                              for u, v in zip(path[:-1], path[1:], strict=True))
            self._tpath_table = t
        return self._tpath_table

    def world(self, q: np.ndarray) -> np.ndarray:
        """Pose(s) in cell units -> world metres."""
        q = np.array(q, dtype=float)
        q[..., :2] = q[..., :2] * self.cell + self.origin
        return q
