"""Obstacle-aware travel between tiles.

Travel model (documented in the README): while moving between tiles the robot's anchor, the
B2 centroid (the waypoint), follows a path that never leaves free wedges — a point that lies
on the boundary between wedges needs all the wedges it touches free. A move whose straight
segment passes this test stays straight; any other move follows the shortest path in the
*wedge graph* (nodes: centroids of free wedges; edges: wedges sharing an edge, weighted by
centroid distance — every such edge lies inside the two free wedges it joins), shortened by
string pulling (a vertex is dropped when the straight segment that skips it is clear).

This guarantees that no move passes through or across an obstacle. The full body is only
guaranteed clear at the tiles themselves (every tile is on free wedges by construction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.lattice import CENTROID_OFFSETS

_EDGE_EPS = 1e-7  # cell units: closer than this to a wedge boundary counts as on it


def _wedges_at(u, v):
    """Wedge indices (0 S, 1 E, 2 N, 3 W) a point at local cell coords (u, v) touches.

    Returns a (m, 4) bool array: True where the point is inside or on that wedge.
    """
    a = v - u  # > 0 above the diagonal v = u (N or W side)
    b = u + v - 1  # > 0 above the anti-diagonal (N or E side)
    e = _EDGE_EPS
    s_ = (a <= e) & (b <= e)
    e_ = (a <= e) & (b >= -e)
    n_ = (a >= -e) & (b >= -e)
    w_ = (a >= -e) & (b <= e)
    return np.stack([s_, e_, n_, w_], axis=-1)


def points_clear(ws: Workspace, xy: np.ndarray) -> np.ndarray:
    """(m,) True where each world point lies only in free wedges (and on the map)."""
    ny, nx, _ = ws.free.shape
    p = (np.asarray(xy, dtype=float) - np.asarray(ws.origin)) / ws.cell_size_m
    ok = np.ones(len(p), dtype=bool)
    # a point on a cell edge or corner touches wedges of up to four cells
    for sx in (-_EDGE_EPS, _EDGE_EPS):
        for sy in (-_EDGE_EPS, _EDGE_EPS):
            fx = np.floor(p[:, 0] + sx)
            fy = np.floor(p[:, 1] + sy)
            u, v = p[:, 0] - fx, p[:, 1] - fy
            inside = (u >= -_EDGE_EPS) & (u <= 1 + _EDGE_EPS) & (v >= -_EDGE_EPS) & (
                v <= 1 + _EDGE_EPS)
            touch = _wedges_at(u, v) & inside[:, None]
            cx, cy = fx.astype(np.int64), fy.astype(np.int64)
            on_map = (cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)
            off = touch.any(axis=1) & ~on_map
            ok &= ~off
            m = touch & on_map[:, None]
            rows, ds = np.nonzero(m)
            bad = ~ws.free[cy[rows], cx[rows], ds]
            ok[rows[bad]] = False
    return ok


def segments_clear(ws: Workspace, a: np.ndarray, b: np.ndarray, *, step_cells: float = 0.05,
                   chunk: int = 200_000) -> np.ndarray:
    """(m,) True where the straight segment a[i] -> b[i] stays in free wedges.

    Sampled every ``step_cells`` cells (default 1/20 of a cell, about 15 mm): walls are whole
    wedges, whose narrowest part a segment can cross is far wider than that.
    """
    a, b = np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float)
    length = np.linalg.norm(b - a, axis=1) / ws.cell_size_m
    k = np.maximum(2, np.ceil(length / step_cells).astype(np.int64) + 1)
    out = np.ones(len(a), dtype=bool)
    start = 0
    while start < len(a):  # chunk by total sample count
        csum = np.cumsum(k[start:])
        stop = start + max(1, int(np.searchsorted(csum, chunk)))
        idx = np.repeat(np.arange(start, stop), k[start:stop])
        offs = np.concatenate([[0], np.cumsum(k[start:stop])[:-1]])
        t = (np.arange(len(idx)) - np.repeat(offs, k[start:stop])) / np.repeat(
            k[start:stop] - 1, k[start:stop])
        pts = a[idx] + (b[idx] - a[idx]) * t[:, None]
        clear = points_clear(ws, pts)
        bad = np.unique(idx[~clear])
        out[bad] = False
        start = stop
    return out


def _reach_pairs(free: np.ndarray, node: np.ndarray, reach: int):
    """Node pairs (a < b) of free wedges in cells at most ``reach`` apart (same cell too)."""
    ny, nx, _ = free.shape
    cy, cx, d = np.nonzero(free)
    src = node[(cy * nx + cx) * 4 + d]
    out_a, out_b = [], []
    for dx in range(-reach, reach + 1):
        for dy in range(-reach, reach + 1):
            tx, ty = cx + dx, cy + dy
            inside = (tx >= 0) & (tx < nx) & (ty >= 0) & (ty < ny)
            for e in range(4):
                m = inside.copy()
                m[inside] &= free[ty[inside], tx[inside], e]
                dst = node[(ty[m] * nx + tx[m]) * 4 + e]
                keep = src[m] < dst
                out_a.append(src[m][keep])
                out_b.append(dst[keep])
    return np.concatenate(out_a), np.concatenate(out_b)


@dataclass(frozen=True)
class WedgeGraph:
    """Free wedges as graph nodes (their centroids) with edges between edge neighbours."""

    node_of_wedge: np.ndarray  # (ny*nx*4,) node index or -1
    xy: np.ndarray  # (v, 2) world centroids
    graph: object  # scipy csr (v, v)

    @classmethod
    def build(cls, ws: Workspace, reach_cells: int = 1) -> WedgeGraph:
        """Edges join wedges that share an edge, and (``reach_cells`` > 0) any two free wedges
        at most that many cells apart whose centroid-to-centroid segment is clear: more
        directions, so graph paths zigzag far less than on edge neighbours alone."""
        free = ws.free
        ny, nx, _ = free.shape
        ids = np.arange(free.size).reshape(free.shape)
        node = np.full(free.size, -1, dtype=np.int64)
        node[free.ravel()] = np.arange(int(free.sum()))
        cy, cx, d = np.nonzero(free)
        local = np.stack([cx, cy], axis=1) + CENTROID_OFFSETS[d]
        xy = local * ws.cell_size_m + np.asarray(ws.origin)
        pairs = []
        for k in range(4):
            m = free[:, :, k] & free[:, :, (k + 1) % 4]
            pairs.append((ids[:, :, k][m], ids[:, :, (k + 1) % 4][m]))
        m = free[1:, :, 0] & free[:-1, :, 2]
        pairs.append((ids[1:, :, 0][m], ids[:-1, :, 2][m]))
        m = free[:, :-1, 1] & free[:, 1:, 3]
        pairs.append((ids[:, :-1, 1][m], ids[:, 1:, 3][m]))
        a = node[np.concatenate([p[0] for p in pairs])]
        b = node[np.concatenate([p[1] for p in pairs])]
        if reach_cells > 0:
            ra, rb = _reach_pairs(free, node, reach_cells)
            ok = segments_clear(ws, xy[ra], xy[rb])
            a, b = np.concatenate([a, ra[ok]]), np.concatenate([b, rb[ok]])
        w = np.linalg.norm(xy[a] - xy[b], axis=1)
        v = len(xy)
        g = coo_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                       shape=(v, v)).tocsr()
        return cls(node, xy, g)

    def distances(self, sources: np.ndarray, targets: np.ndarray, *,
                  limit: float = np.inf) -> np.ndarray:
        """(len(sources), len(targets)) shortest wedge-graph lengths [m] (inf if none)."""
        uniq, inv = np.unique(sources, return_inverse=True)
        d = dijkstra(self.graph, directed=False, indices=uniq, limit=limit)
        return d[inv][:, targets]

    def path(self, source: int, target: int, limit: float = np.inf) -> np.ndarray:
        """World polyline of the shortest wedge-graph path between two nodes (empty if there
        is none within ``limit`` metres: searching a bounded disc first is much faster)."""
        _, pred = dijkstra(self.graph, directed=False, indices=source, return_predecessors=True,
                           limit=limit)
        if source != target and pred[target] < 0:
            return np.zeros((0, 2))
        nodes = [target]
        while nodes[-1] != source:
            nodes.append(pred[nodes[-1]])
        return self.xy[nodes[::-1]]


def string_pull(ws: Workspace, poly: np.ndarray) -> np.ndarray:
    """Drop polyline vertices while the shortcut segment stays clear (greedy, from the start)."""
    if len(poly) <= 2:
        return poly
    out = [poly[0]]
    i = 0
    while i < len(poly) - 1:
        # farthest j with a clear shortcut i -> j (binary search is unsafe: clearance is not
        # monotone in j), scanning back from the end in one vectorised call
        js = np.arange(len(poly) - 1, i, -1)
        clear = segments_clear(ws, np.repeat(poly[i:i + 1], len(js), axis=0), poly[js])
        j = int(js[np.argmax(clear)]) if clear.any() else i + 1
        out.append(poly[j])
        i = j
    return np.array(out)


def polyline_length(poly: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()) if len(poly) > 1 else 0.0


@dataclass(frozen=True)
class TravelLengths:
    """Travel length [m] of every move between the waypoints of one region's tiles.

    ``length[i, j]``: the straight distance when that segment is checked clear (the ``k``
    nearest neighbours of every tile are checked); otherwise, within ``radius_m`` of wedge-graph
    distance, the wedge-graph shortest path (a real clear path, at most a few per cent longer
    than the shortest); pairs farther apart keep the straight distance, unverified
    (``exact`` False). :func:`route_moves` checks and routes the moves a tour actually uses, so
    a plan never drives through an obstacle whatever the estimate was.
    """

    length: np.ndarray
    straight: np.ndarray
    exact: np.ndarray
    graph: WedgeGraph
    nodes: np.ndarray  # wedge-graph node of each tile's waypoint

    @property
    def factor(self) -> np.ndarray:
        """length / straight (1 where the move has no length): scales the translation term."""
        with np.errstate(invalid="ignore", divide="ignore"):
            f = self.length / self.straight
        f[~np.isfinite(f)] = 1.0
        return f


def nearest(xy: np.ndarray, k: int) -> np.ndarray:
    """(n, min(k, n - 1)) indices of each point's k nearest other points, nearest first
    (a point's own index is left out, also where another point coincides with it)."""
    n = len(xy)
    kk = min(k, n - 1)
    if kk <= 0:
        return np.zeros((n, 0), dtype=np.int64)
    _, near = cKDTree(xy).query(xy, k=kk + 1)
    near = np.asarray(near).reshape(n, kk + 1)
    mask = near != np.arange(n)[:, None]
    mask &= np.cumsum(mask, axis=1) <= kk  # rows where the point itself was not listed
    return near[mask].reshape(n, kk)


def waypoint_nodes(ws: Workspace, graph: WedgeGraph, blocks: np.ndarray) -> np.ndarray:
    b2 = blocks[:, 1]
    return graph.node_of_wedge[ws.wedge_id(b2[:, 0], b2[:, 1], b2[:, 2])]


def _candidates(ws: Workspace, xy: np.ndarray, blocks: np.ndarray, k: int,
                graph: WedgeGraph | None):
    """The wedge graph (built unless given), each tile's waypoint node in it, and each tile's
    ``k`` nearest tiles."""
    graph = WedgeGraph.build(ws) if graph is None else graph
    return graph, waypoint_nodes(ws, graph, blocks), nearest(xy, k)


def travel_lengths(ws: Workspace, xy: np.ndarray, blocks: np.ndarray, *, k: int = 24,
                   radius_m: float = 3.0, batch: int = 256,
                   graph: WedgeGraph | None = None) -> TravelLengths:
    n = len(xy)
    graph, nodes, nb = _candidates(ws, xy, blocks, k, graph)
    straight = cdist(xy, xy)
    length = straight.copy()
    exact = np.zeros((n, n), dtype=bool)
    np.fill_diagonal(exact, True)
    if nb.shape[1] == 0:
        return TravelLengths(length, straight, exact, graph, nodes)
    a, b = np.repeat(np.arange(n), nb.shape[1]), nb.ravel()
    clear = segments_clear(ws, xy[a], xy[b])
    exact[a[clear], b[clear]] = True
    exact[b[clear], a[clear]] = True
    for lo in range(0, n, batch):
        d = graph.distances(nodes[lo:lo + batch], nodes, limit=radius_m)
        routed = ~exact[lo:lo + batch] & np.isfinite(d)
        length[lo:lo + batch][routed] = d[routed]
        exact[lo:lo + batch] |= routed
    return TravelLengths(length, straight, exact, graph, nodes)


def route_moves(ws: Workspace, xy: np.ndarray, travel: TravelLengths, moves: np.ndarray) -> list:
    """The path of each move (i, j): ``None`` when straight, else a clear polyline [m]."""
    moves = np.asarray(moves, dtype=np.int64).reshape(-1, 2)
    clear = segments_clear(ws, xy[moves[:, 0]], xy[moves[:, 1]]) if len(moves) else []
    out = []
    for (i, j), ok in zip(moves.tolist(), clear, strict=True):
        if ok:
            out.append(None)
            continue
        s, t = int(travel.nodes[i]), int(travel.nodes[j])
        straight = float(np.linalg.norm(xy[j] - xy[i]))
        poly = travel.graph.path(s, t, limit=2.0 * straight + 2.0)
        if len(poly) == 0:
            poly = travel.graph.path(s, t)
        if len(poly) == 0:
            out.append(np.zeros((0, 2)))  # unreachable: the caller reports it
            continue
        poly = np.vstack([xy[i], poly, xy[j]])
        out.append(string_pull(ws, poly))
    return out


@dataclass(frozen=True)
class SparseTravel:
    """Travel lengths of the ``k`` nearest neighbours of every tile only (large regions).

    ``neighbours`` (n, k) tile indices, ``factor`` (n, k) travel length / straight length of
    each candidate move (1 when clear; the wedge-graph detour otherwise, within ``radius_m``
    of graph distance, else 1 = unverified). Moves outside the lists are priced straight and
    checked and routed by :func:`route_moves` once a tour uses them.
    """

    neighbours: np.ndarray
    factor: np.ndarray
    graph: WedgeGraph
    nodes: np.ndarray


def sparse_travel(ws: Workspace, xy: np.ndarray, blocks: np.ndarray, *, k: int = 16,
                  radius_m: float = 3.0, batch: int = 256,
                  graph: WedgeGraph | None = None) -> SparseTravel:
    n = len(xy)
    graph, nodes, nb = _candidates(ws, xy, blocks, k, graph)
    a = np.repeat(np.arange(n), nb.shape[1])
    b = nb.ravel()
    straight = np.linalg.norm(xy[a] - xy[b], axis=1)
    factor = np.ones(len(a))
    blocked = ~segments_clear(ws, xy[a], xy[b])
    srcs = np.unique(a[blocked])
    for lo in range(0, len(srcs), batch):
        s = srcs[lo:lo + batch]
        d = graph.distances(nodes[s], nodes, limit=radius_m)
        pos = {int(i): r for r, i in enumerate(s)}
        sel = np.flatnonzero(blocked & np.isin(a, s))
        lengths = d[[pos[int(i)] for i in a[sel]], b[sel]]
        ok = np.isfinite(lengths) & (straight[sel] > 0)
        factor[sel[ok]] = np.maximum(1.0, lengths[ok] / straight[sel[ok]])
    return SparseTravel(nb, factor.reshape(nb.shape), graph, nodes)
