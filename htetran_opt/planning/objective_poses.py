"""Pose choice under a time, energy or weighted objective: configurations chosen by what the
plan minimises, kept only when the plan drives better.

The cost-weight pose choice (:mod:`htetran_opt.planning.poses`, ``pipeline._choose_poses``)
prices configurations by the paper's cost weight. Under ``time``, ``energy`` or
``weighted:W`` the alternation is the same, on the objective's prices, from two starts: the
solver's tour, and the plan's solver's tour of an optimistic matrix in which every move is
priced in its best pair of configurations (:func:`min_config_problem`). Each round:

1. for the current order, every tile's configuration is chosen optimally for the objective
   (:func:`~htetran_opt.planning.poses.best_configs` on :func:`planned_values`: closed-form
   shape change, quarter turns and drive, pure translations half way to passing, moves
   without a direct motion scaled as the matrix scales them);
2. the objective's matrix is re-priced for the new configurations (moves between unchanged
   tiles keep their price; the near moves touching a changed tile are planned by the
   whole-body planner), the order re-improved from the current one and re-ordered for
   straight runs (:mod:`htetran_opt.planning.run_tours`), and the tour's searched moves are
   priced as planned and the order improved again while they were priced otherwise;
3. the moves are planned whole-body and the tour is driven (sequential trajectory, non-stop
   runs, exact motion energy).

The configurations whose tour has the lowest objective value as driven are kept, the
tiler's own when nothing drives better. Only configurations in the same connected part of
the configuration graph as the tile's own are offered, and every move of the kept tour is
planned collision-free like any other.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

import solvers
from htetran_opt.errors import HtetranError
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.move_costs import MovePricer, TileNodes
from htetran_opt.planning.objectives import (
    _scale,
    combine,
    move_values,
    objective_problem,
    planned_prices,
)
from htetran_opt.planning.poses import best_configs
from htetran_opt.planning.run_tours import refine_result
from htetran_opt.tiling.waypoints import Tiles

log = logging.getLogger(__name__)

#: Alternation rounds at most (each re-prices, re-improves and drives the tour once).
ROUNDS = 3
#: Re-pricing rounds of a tour's searched moves per alternation round.
REPRICE_ROUNDS = 4


def driven_value(robot, tiles: Tiles, tour, closed: bool, objective: str,
                 pricing: MovePricing) -> float:
    """The objective's value of one region tour (``pipeline.RegionTour`` with planned moves
    over the global ``tiles``) as driven: its sequential trajectory with non-stop straight
    runs, time [s] and exact motion energy [J] combined as the objective combines them."""
    from htetran_opt.motion.assemble import build_motion, plan_vias
    from htetran_opt.motion.kinematics import tile_poses

    vias = plan_vias(SimpleNamespace(tiles=tiles, tours=[tour]))
    motion = build_motion(tile_poses(tiles, robot), tiles.morph, [(tour.region, tour.order)],
                          robot, closed=closed, vias=vias, energy_rate_hz=None)
    tot = motion.totals()
    return float(combine(objective, pricing, tot.report.time_s, tot.motion_energy_J))


def reachable_options(graph, alt: Tiles, options: list[np.ndarray], base: np.ndarray
                      ) -> list[np.ndarray]:
    """``options`` without the configurations the move graph cannot join to the tile's own
    (no lattice node, or another connected part of the configuration graph)."""
    node = TileNodes.of(graph, alt).node
    labels = graph.components()
    out = []
    for t, opts in enumerate(options):
        own = labels[node[base[t]]]
        ok = (node[opts] >= 0) & (labels[np.maximum(node[opts], 0)] == own)
        out.append(opts[ok] if ok.any() else np.array([base[t]], dtype=np.int64))
    return out


def replace_tiles(tiles: Tiles, index, sub: Tiles) -> Tiles:
    """``tiles`` with the tiles ``index`` replaced by ``sub`` (same footprints)."""
    fields = {}
    for name in ("morph", "rot", "blocks", "centroids", "xy", "heading"):
        arr = getattr(tiles, name).copy()
        arr[index] = getattr(sub, name)
        fields[name] = arr
    return Tiles(**fields)


def _tour_pairs(order, closed: bool) -> list[tuple[int, int]]:
    o = list(order)
    pairs = list(zip(o[:-1], o[1:], strict=True))
    if closed and len(o) > 2:
        pairs.append((o[-1], o[0]))
    return pairs


def _reprice(problem, pricer, order, objective, robot, pricing, sub, closed, improver, seed,
             time_limit, polish, rounds: int = REPRICE_ROUNDS):
    """Improve ``order`` on ``problem`` and re-order it for straight runs; while the tour holds
    searched moves the matrix priced by an estimate, price those as planned (part by part) and
    improve again. Returns the re-priced problem and the last tour; None when the improver
    ends without a tour."""
    cost = np.array(problem.cost, dtype=float)
    exact = np.zeros(cost.shape, dtype=bool)
    for _ in range(rounds):
        posed = solvers.Problem(cost.copy(), closed=problem.closed, start=problem.start,
                                features=problem.features, name=problem.name)
        res = solvers.solve(posed, improver, seed=seed, time_limit=time_limit, init=order,
                            **(polish or {}))
        if res.status is solvers.Status.FAILED or len(res.order) != len(order):
            return None
        res = refine_result(res, posed, sub, robot, objective, closed)
        order = list(res.order)
        todo = [(i, j) for i, j in _tour_pairs(order, closed) if not exact[i, j]]
        changed = False
        planned = pricer.plan_many(todo)
        for i, j in todo:
            exact[i, j] = True
        searched = [k for k, mv in enumerate(planned) if mv.method == "search"]
        t, e = planned_prices([planned[k] for k in searched], pricing, pricer.g)
        for k, ts, es in zip(searched, t.tolist(), e.tolist(), strict=True):
            i, j = todo[k]
            value = float(combine(objective, pricing, ts, es))
            if abs(value - cost[i, j]) > 1e-9 * max(1.0, value):
                cost[i, j], changed = value, True
        if not changed:
            break
    return posed, res


class SharedPricer(MovePricer):
    """A :class:`MovePricer` whose planned moves are shared, by lattice node pair, with the
    other pricers of one plan (its regions, searches and pose choices: the same two
    configurations plan the same move)."""

    def __init__(self, graph, tiles, nodes: TileNodes, shared: dict):
        super().__init__(graph, tiles, nodes)
        self.shared = shared

    def plan(self, i: int, j: int, direct: bool = True):
        key = (int(self.nodes.node[i]), int(self.nodes.node[j]))
        mv = self.shared.get(key)
        if mv is None:
            mv = super().plan(i, j, direct)
            self.shared[key] = mv
        return mv

    def plan_searched(self, pairs):
        pairs = [(int(i), int(j)) for i, j in pairs]
        node = self.nodes.node
        keys = [(int(node[i]), int(node[j])) for i, j in pairs]
        out = [self.shared.get(key) for key in keys]
        todo: dict[tuple[int, int], list[int]] = {}  # one search per node pair
        for k, key in enumerate(keys):
            if out[k] is None:
                todo.setdefault(key, []).append(k)
        if todo:
            got = super().plan_searched([pairs[ks[0]] for ks in todo.values()])
            for (key, ks), mv in zip(todo.items(), got, strict=True):
                if mv is not None:
                    self.shared[key] = mv
                for k in ks:
                    out[k] = mv
        return out


@dataclass
class PoseCache:
    """What the pose choices of one plan share (its searches at several weights choose
    configurations of the same tiles): ``moves``, planned moves by lattice node pair;
    ``scales``, the detour scale of configuration pairs (:func:`planned_values`) by
    ``src * len(alt) + dst``. Neither depends on the objective."""

    moves: dict = field(default_factory=dict)
    scales: dict = field(default_factory=dict)


def planned_values(objective: str, pricing: MovePricing, graph, alt: Tiles,
                   scales: dict | None = None):
    """``price(alt, src, dst)`` for :func:`best_configs`: the closed-form objective value of
    each direct move (:func:`move_values`); a move between configurations that no direct
    motion joins is scaled as the objective's matrix scales it (the planner's bounded search
    cost over its lower bound, :func:`htetran_opt.planning.objectives._scale`), so a
    configuration is not chosen for a cheap move it cannot make directly. ``scales``
    (:attr:`PoseCache.scales`) keeps those scales across calls."""
    closed_form = move_values(objective, pricing)
    nodes = TileNodes.of(graph, alt)
    pricer = MovePricer(graph, alt, nodes)
    scales = {} if scales is None else scales
    m = len(alt)

    def detour(src, dst):
        keys = src * m + dst
        got = np.array([scales.get(k, np.nan) for k in keys.tolist()], dtype=float)
        todo = np.flatnonzero(np.isnan(got))
        if len(todo):
            a, b = src[todo], dst[todo]
            direct = graph.direct_costs(nodes.config[a], nodes.offset[a], nodes.config[b],
                                        nodes.offset[b])
            val = np.ones(len(todo))
            far = np.flatnonzero(~np.isfinite(direct) & (a != b))
            if len(far):
                val[far] = _scale(pricer.near_costs(a[far], b[far]),
                                  pricer.lower_bound(a[far], b[far]))
            got[todo] = val
            scales.update(zip(keys[todo].tolist(), val.tolist(), strict=True))
        return got

    def price(tiles, src, dst):
        src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
        out = np.asarray(closed_form(alt, src, dst), dtype=float)
        return out * detour(src, dst)

    return price


def min_config_problem(problem, alt: Tiles, opts: list[np.ndarray], base: np.ndarray, price):
    """The region's objective ``problem`` with every move priced in its best pair of
    configurations (an optimistic matrix: a tile may seem to arrive in one configuration and
    leave in another). Each entry is the closed-form value of the best pair, scaled as the
    planned move of the tiles' own configurations exceeds its closed form (detours)."""
    n = len(opts)
    owner = np.concatenate([np.full(len(o), t) for t, o in enumerate(opts)])
    flat = np.concatenate(opts)
    src, dst = np.repeat(flat, len(flat)), np.tile(flat, len(flat))
    vals = np.asarray(price(alt, src, dst), dtype=float).reshape(len(flat), len(flat))
    best = np.full((n, len(flat)), np.inf)
    np.minimum.at(best, owner, vals)
    low = np.full((n, n), np.inf)
    np.minimum.at(low.T, owner, best.T)
    own = np.asarray(price(alt, np.repeat(base, n), np.tile(base, n)), dtype=float)
    cost = np.asarray(problem.cost, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(own.reshape(n, n) > 1e-12, cost / own.reshape(n, n), 1.0)
    out = np.minimum(cost, low * np.maximum(scale, 1.0))
    np.fill_diagonal(out, 0.0)
    return solvers.Problem(out, closed=problem.closed, start=problem.start,
                           features=problem.features, name=problem.name)


def objective_poses(objective: str, robot, model, graph, tiles: Tiles, alt: Tiles, options,
                    base: np.ndarray, index: np.ndarray, problem, result, tour, closed: bool,
                    improver: str, seed: int, time_limit, region_tour, polish=None,
                    solver: str | None = None, cache: PoseCache | None = None):
    """The region tour and tiles, configurations chosen for ``objective`` (see the module).

    ``tiles``/``tour``: the plan's tiles and the region's tour in the tiler's configurations;
    ``problem``/``result``: the region's dense objective problem and its solved tour;
    ``options``: per tile its configurations (indices into ``alt``, from
    :func:`reachable_options`), ``base`` (n,) each tile's own; ``region_tour(tiles, result,
    pricer)`` plans a tour's moves (``pipeline._region_tour``). ``solver``: also start the
    alternation from this solver's tour of :func:`min_config_problem`. ``cache``: what the
    calls of one plan share (:class:`PoseCache`). Returns ``(tour,
    tiles, value before, value after)``; the tour and tiles given when nothing drives
    better."""
    pricing = MovePricing.of(robot)
    cache = PoseCache() if cache is None else cache
    shared = cache.moves
    price = planned_values(objective, pricing, graph, alt, cache.scales)
    opts = [options[t] for t in index]
    own = np.asarray(base[index], dtype=np.int64)
    start_val = driven_value(robot, tiles, tour[0], closed, objective, pricing)
    best = [(tour, tiles), start_val]
    starts = [list(result.order)]
    if solver is not None and any(len(o) > 1 for o in opts):
        # priced as planned_values prices them (a lattice search per configuration pair
        # without a direct move: slow on large regions, but closed-form values were measured
        # to give slower time plans, scenario1 0.799 -> 0.829 of the cost-weight plan)
        low = min_config_problem(problem, alt, opts, own, price)
        res = solvers.solve(low, solver, seed=seed, time_limit=time_limit)
        if res.status is not solvers.Status.FAILED and len(res.order) == len(index):
            starts.append(list(res.order))
    for k, order in enumerate(starts):
        current, cost = own, np.asarray(problem.cost, dtype=float)
        for _ in range(ROUNDS):
            chosen, _ = best_configs(None, alt, opts, order, closed, price=price)
            pick = current.copy()
            pick[np.asarray(order)] = chosen
            same = pick == current
            if same.all():
                break
            sub = alt.take(pick)
            nodes = TileNodes.of(graph, sub)
            if (nodes.node < 0).any():
                break
            pricer = SharedPricer(graph, sub, nodes, shared)
            cw = solvers.Problem(pricer.dense(), closed=closed, features=sub.features(),
                                 name=problem.name)
            posed = objective_problem(cw, objective, robot, model, sub, pricer,
                                      known=(cost, same))
            out = _reprice(posed, pricer, order, objective, robot, pricing, sub, closed,
                           improver, seed, time_limit, polish)
            if out is None:  # the improver ended without a tour: this start stops here
                break
            posed, res = out
            posed_tiles = replace_tiles(tiles, index, sub)
            try:
                cand = region_tour(posed_tiles, res, pricer)
            except HtetranError:  # a chosen configuration no safe motion reaches
                break
            val = driven_value(robot, posed_tiles, cand[0], closed, objective, pricing)
            log.debug("pose choice start %d: %d tiles changed, driven %.6g (best %.6g)",
                      k, int((~same).sum()), val,
                      best[1])
            if val < best[1] * (1 - 1e-9):
                best = [(cand, posed_tiles), val]
            current, cost, order = pick, np.asarray(posed.cost, dtype=float), list(res.order)
    return best[0][0], best[0][1], start_val, best[1]
