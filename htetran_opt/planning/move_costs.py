"""Whole-body moves for the planner: which tiles can be reached, what moves cost, the tour's
moves as driven.

Every move is planned by :mod:`htetran_opt.motion.moves` (direct motions checked by sweep,
else the configuration-lattice search). The solver sees:

- near pairs (the ``k`` nearest tiles of every tile): the cost of their planned motion
  (direct, or the graph distance of the lattice search within a cost limit);
- every other pair: a lower bound (mass x pose-point distance + the shape path's swings +
  the smallest orientation lever x the heading change).

Every move of the final tour is then planned exactly and priced as driven.
A tile that cannot be reached from the others of its region (or left towards them) without a
collision in any configuration is *unreachable*: :func:`split_unreachable` removes it from
the tiling, so it counts as uncovered, and the plan lists it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from htetran_opt.errors import HtetranError
from htetran_opt.motion.moves import MoveGraph, MovePlan, tile_configs
from htetran_opt.planning.travel import nearest
from htetran_opt.tiling.model import Tiling

#: Searched pairs cost at most this many times their lower bound (plus SEARCH_SLACK) when
#: pricing; beyond it the pair is priced at that limit (the final tour plans it exactly).
SEARCH_FACTOR = 3.0
SEARCH_SLACK = 3.0  # kg m


@dataclass(frozen=True, eq=False)
class TileNodes:
    """Configuration, offset and graph node of each tile of a Tiles object."""

    config: np.ndarray
    offset: np.ndarray
    node: np.ndarray

    @classmethod
    def of(cls, graph: MoveGraph, tiles) -> TileNodes:
        c, o = tile_configs(tiles.blocks, tiles.morph, tiles.rot)
        return cls(c, o, graph.nodes_of(c, o))

    def take(self, index) -> TileNodes:
        return TileNodes(self.config[index], self.offset[index], self.node[index])


def split_unreachable(tiling: Tiling, graph: MoveGraph) -> tuple[Tiling, list[dict]]:
    """The tiling without the tiles that no safe motion joins to their region's main group
    (the strongly connected group of the configuration graph holding most of its tiles), and
    a record of each removed tile (its wedges become uncovered)."""
    from htetran_opt.tiling.waypoints import tiles_from_tiling

    tiles = tiles_from_tiling(tiling)
    nodes = TileNodes.of(graph, tiles).node
    labels = graph.components()
    keep = np.ones(len(tiles), dtype=bool)
    out = []
    for r in np.unique(tiling.region):
        idx = np.flatnonzero(tiling.region == r)
        if len(idx) < 2:
            continue
        lab = labels[nodes[idx]]
        vals, counts = np.unique(lab, return_counts=True)
        main = vals[np.lexsort((vals, -counts))[0]]
        for i in idx[lab != main]:
            keep[i] = False
            out.append({"tile": int(i), "region": int(r),
                        "morphology": int(tiles.morph[i]), "rotation": int(tiles.rot[i]),
                        "blocks": tiles.blocks[i].tolist(),
                        "waypoint": [float(tiles.xy[i, 0]), float(tiles.xy[i, 1]),
                                     float(tiles.heading[i])]})
    if keep.all():
        return tiling, []
    if len(tiles) >= 2 and not _any_move(tiling.region[keep]):
        raise HtetranError(f"map {tiling.workspace.name}: no tile can be reached from another "
                           "without a collision (the robot cannot move here)")
    ws = tiling.workspace
    gone = tiling.wedges[~keep].ravel()
    uncovered = np.union1d(tiling.uncovered, gone)
    stats = dict(tiling.stats)
    stats["unreachable_tiles"] = int((~keep).sum())
    reduced = Tiling(ws, tiling.morph[keep], tiling.rot[keep], tiling.offset[keep],
                     tiling.wedges[keep], uncovered, tiling.region[keep], tiling.method, stats)
    return reduced, out


def _any_move(region: np.ndarray) -> bool:
    return bool(len(region)) and np.bincount(region).max() >= 2


class MovePricer:
    """Planned moves between the tiles of one region (local indices 0..n-1)."""

    def __init__(self, graph: MoveGraph, tiles, nodes: TileNodes):
        self.g, self.tiles, self.nodes = graph, tiles, nodes
        self._cache: dict[tuple[int, int], MovePlan] = {}

    def lower_bound(self, src, dst) -> np.ndarray:
        t = self.tiles
        src, dst = np.asarray(src), np.asarray(dst)
        xy = (t.xy - self.g.origin) / self.g.cell
        return self.g.lower_bound(t.morph[src], xy[src], t.heading[src], t.morph[dst], xy[dst],
                                  t.heading[dst])

    def near_costs(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(m,) planned cost of moves a[i] -> b[i]: direct where clear, else the lattice
        search's distance within SEARCH_FACTOR x the lower bound (+ slack), else that limit.
        The searches are bounded Dijkstra runs on the windows of the map those limits can
        reach (:meth:`MoveGraph.distances`), so their work does not grow with the map."""
        n = self.nodes
        cost = self.g.direct_costs(n.config[a], n.offset[a], n.config[b], n.offset[b])
        todo = np.flatnonzero(~np.isfinite(cost))
        if len(todo) == 0:
            return cost
        limit = SEARCH_FACTOR * self.lower_bound(a[todo], b[todo]) + SEARCH_SLACK
        got = self.g.distances(n.node[a[todo]], n.node[b[todo]], limit)
        cost[todo] = np.where(np.isfinite(got), got, limit)
        return cost

    def plan_many(self, pairs) -> list[MovePlan]:
        """:meth:`plan` of many moves: the direct ones found vectorised, the rest searched."""
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2).tolist()
        searched = set(self._plan_direct([(i, j) for i, j in pairs
                                          if (i, j) not in self._cache]))
        return [self.plan(i, j, direct=(i, j) not in searched) for i, j in pairs]

    def _plan_direct(self, keys) -> list[tuple[int, int]]:
        """Plan and keep the direct move of every pair in ``keys`` (pairs of tile indices) that
        one joins, found vectorised; returns the pairs that no direct move joins."""
        if not keys:
            return []
        n = self.nodes
        a, b = (np.array(v, dtype=np.int64) for v in zip(*keys, strict=True))
        _, var, quarters = self.g.direct_costs(n.config[a], n.offset[a], n.config[b],
                                               n.offset[b], choice=True)
        none = []
        for (i, j), v, q in zip(keys, var.tolist(), quarters.tolist(), strict=True):
            if v >= 0:
                self._cache[(i, j)] = self.g.direct_known(
                    int(v), int(q), int(n.config[i]), n.offset[i], int(n.config[j]),
                    n.offset[j])
            else:
                none.append((i, j))
        return none

    def dense(self, k: int = 24) -> np.ndarray:
        """(n, n) matrix: planned costs of the k nearest, lower bounds elsewhere."""
        n = len(self.tiles)
        a = np.repeat(np.arange(n), n)
        b = np.tile(np.arange(n), n)
        m = self.lower_bound(a, b).reshape(n, n)
        nb = nearest(self.tiles.xy, k)
        if nb.shape[1] > 0:
            a, b = np.repeat(np.arange(n), nb.shape[1]), nb.ravel()
            m[a, b] = np.maximum(self.near_costs(a, b), m[a, b])
        np.fill_diagonal(m, 0.0)
        return m

    def candidates(self, k: int = 16) -> tuple[np.ndarray, np.ndarray]:
        """(n, k) nearest tiles and their planned costs (sparse problems)."""
        n = len(self.tiles)
        nb = nearest(self.tiles.xy, k)
        a = np.repeat(np.arange(n), nb.shape[1])
        cost = np.maximum(self.near_costs(a, nb.ravel()), self.lower_bound(a, nb.ravel()))
        return nb, cost.reshape(nb.shape)

    def plan_searched(self, pairs) -> list[MovePlan | None]:
        """:meth:`plan` of many moves, meant for moves that no direct move joins: those are
        searched together (:meth:`MoveGraph.search_many`), None where no motion is found. A
        pair that a direct move joins gets (and keeps) that move, as :meth:`plan` gives it,
        so what is kept does not depend on which of the two was asked first."""
        pairs = [(int(i), int(j)) for i, j in pairs]
        out: list[MovePlan | None] = [self._cache.get(key) for key in pairs]
        todo: dict[tuple[int, int], list[int]] = {}
        for k, key in enumerate(pairs):
            if out[k] is None:
                todo.setdefault(key, []).append(k)
        n = self.nodes
        # the pairs a direct move joins (direct_costs is memoised: callers priced them already)
        no_direct = set(self._plan_direct(list(todo)))
        for key in [key for key in todo if key not in no_direct]:
            for k in todo.pop(key):
                out[k] = self._cache[key]
        if todo:
            a, b = (np.array(v, dtype=np.int64) for v in zip(*todo, strict=True))
            limit = SEARCH_FACTOR * self.lower_bound(a, b) + SEARCH_SLACK
            for key, mv in zip(todo, self.g.search_many(n.node[a], n.node[b], limit),
                               strict=True):
                if mv is not None:
                    self._cache[key] = mv
                for k in todo[key]:
                    out[k] = mv
        return out

    def plan(self, i: int, j: int, direct: bool = True) -> MovePlan:
        """The move i -> j exactly: direct if clear, else the lattice search (unbounded).
        ``direct`` False: no direct move is clear (known already), search at once."""
        key = (int(i), int(j))
        if key in self._cache:
            return self._cache[key]
        n = self.nodes
        mv = (self.g.direct(int(n.config[i]), n.offset[i], int(n.config[j]), n.offset[j])
              if direct else None)
        if mv is None:
            lb = float(self.lower_bound([i], [j])[0])
            mv = self.g.search(int(n.node[i]), int(n.node[j]),
                               limit=SEARCH_FACTOR * lb + SEARCH_SLACK)
        if mv is None:
            raise HtetranError(f"no collision-free motion from tile {i} to tile {j} "
                               "(they were found connected)")
        self._cache[key] = mv
        return mv
