"""The planning pipeline: map -> tiling -> waypoints -> cost matrix -> tour, region by region.

Disconnected free regions cannot be joined by driving, so each region gets its own tour; the
plan's ``order`` is the concatenation of the region tours (largest region first) and its cost
is the sum of the region tours' costs.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace

import numpy as np

import solvers
from htetran_opt.errors import HtetranError
from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.energy import CostBreakdown, EnergyModel
from htetran_opt.model.robot import Robot
from htetran_opt.motion.moves import MoveGraph
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.move_costs import MovePricer, TileNodes, split_unreachable
from htetran_opt.planning.objective_poses import (
    PoseCache,
    SharedPricer,
    _tour_pairs,
    driven_value,
    objective_poses,
    reachable_options,
    replace_tiles,
)
from htetran_opt.planning.objectives import objective_problem, search_objectives
from htetran_opt.planning.pace import choose_pace
from htetran_opt.planning.params import (  # noqa: F401 - DEFAULT_SOLVER, TRAVEL_MODES re-exported
    DEFAULT_SOLVER,
    TRAVEL_MODES,
    PlanParams,
)
from htetran_opt.planning.poses import alternatives, best_configs
from htetran_opt.planning.run_tours import refine_result
from htetran_opt.planning.sparse_costs import ListedPairs, sparse_problem
from htetran_opt.planning.travel import (
    polyline_length,
    route_moves,
    travel_lengths,
    waypoint_nodes,
)
from htetran_opt.tiling import Tiling, tile
from htetran_opt.tiling.waypoints import Tiles, tiles_from_tiling

log = logging.getLogger(__name__)

#: Regions with more tiles than this are solved on sparse candidate lists (k nearest).
DENSE_MAX_TILES = 2000


@dataclass(frozen=True)
class Move:
    """One move of a tour between global tile indices, planned for the whole body.

    ``path`` is None when the pose point drives one straight line, else its polyline [m] from
    the source waypoint to the destination waypoint; ``poses`` (k, 6) the end poses [m, rad] of
    every trajectory segment but the last (the destination pose), None when it is one segment;
    ``motion`` the parts (swing, spin, drive) in order; ``clearance_m`` the smallest distance of
    the swept body from a blocked wedge (capped at half a cell); ``terms`` its translation,
    transformation and orientation cost as driven [kg m]; ``method`` how it was found."""

    src: int
    dst: int
    straight_m: float
    length_m: float
    path: np.ndarray | None = None
    poses: np.ndarray | None = None
    motion: tuple = ()
    clearance_m: float | None = None
    terms: tuple | None = None
    method: str = ""


@dataclass(frozen=True)
class RegionTour:
    region: int
    order: tuple[int, ...]  # global tile indices
    result: solvers.Result | None  # None for a single-tile region
    moves: tuple[Move, ...] = ()


@dataclass(frozen=True)
class Plan:
    workspace: Workspace
    robot: Robot
    tiling: Tiling
    tiles: Tiles
    tours: tuple[RegionTour, ...]
    cost: CostBreakdown  # of the tours as driven (routed moves), summed over the regions
    timings_s: dict = field(default_factory=dict)
    params: PlanParams = field(default_factory=PlanParams)  # what the plan was made with
    #: tiles no collision-free motion reaches (removed from the tiling, counted uncovered)
    unreachable: tuple = ()
    #: per region toured under time, energy or weighted:W: the searches run (the objective
    #: and its neighbouring weights) and the one whose tour was kept
    searches: tuple = ()

    # the choices plan.json records, read from the parameters
    profile = property(lambda self: self.params.profile)
    solver = property(lambda self: self.params.solver)
    closed = property(lambda self: self.params.closed)
    seed = property(lambda self: self.params.seed)
    travel = property(lambda self: self.params.travel)

    @property
    def order(self) -> tuple[int, ...]:
        return tuple(i for t in self.tours for i in t.order)

    @property
    def moves(self) -> tuple[Move, ...]:
        return tuple(m for t in self.tours for m in t.moves)


def region_problem(ws: Workspace, tiles: Tiles, index: np.ndarray, model: EnergyModel,
                   closed: bool, name: str, travel: str = "geodesic", graph=None,
                   pricer: MovePricer | None = None):
    """The region's solver problem and its travel lengths (None unless the old anchor model).

    With a ``pricer`` (geodesic travel) the costs are the planned whole-body moves
    (``move_costs``); regions above ``DENSE_MAX_TILES`` get a sparse problem."""
    sub = tiles.take(index)
    if pricer is not None:
        if len(index) > DENSE_MAX_TILES:
            nb, cost = pricer.candidates()
            listed = ListedPairs(nb, cost)

            def pair_cost(src, dst):
                # listed arcs at their planned cost, any other at its lower bound
                return listed.get(src, dst, pricer.lower_bound(src, dst))

            return solvers.SparseProblem(nb, cost, pair_cost, closed=closed,
                                         features=sub.features(), name=name), None
        return solvers.Problem(pricer.dense(), closed=closed, features=sub.features(),
                               name=name), None
    if len(index) > DENSE_MAX_TILES:
        return sparse_problem(ws, sub, model, closed, name, travel=travel, graph=graph)
    lengths = (travel_lengths(ws, sub.xy, sub.blocks, graph=graph) if travel == "geodesic"
               else None)
    cost = model.matrix(sub, factor=None if lengths is None else lengths.factor)
    return solvers.Problem(cost, closed=closed, features=sub.features(), name=name), lengths


def _region_tour(ws, model, tiles, index, region, result, lengths, closed, pricer=None):
    """The region's tour with its planned moves, priced as driven."""
    order = [int(index[i]) for i in result.order]
    if pricer is not None:
        moves = _planned_moves(pricer, index, result.order, closed)
        terms = np.sum([m.terms for m in moves], axis=0) if moves else np.zeros(3)
        return (RegionTour(region, tuple(order), result, moves),
                CostBreakdown.of_terms(*terms))
    moves = _route(ws, tiles.take(index), index, result.order, lengths, closed)
    factor = [m.length_m / m.straight_m if m.straight_m > 0 else 1.0 for m in moves]
    cost = model.breakdown(tiles, order, closed, factor or None)
    return RegionTour(region, tuple(order), result, moves), cost


# re-polishing after a region's costs change: the compiled local search without kicks
_POLISH_OPTIONS = {"ils": {"kicks": 0}}


def _polisher(chain) -> str:
    """The improver that re-polishes an order after its costs change (repricing, pose choice):
    the chain's last stage when it improves, else ``oropt``; the ``auto`` portfolio is not run
    again whole but polished by ``ils`` without kicks (its compiled local search)."""
    last = chain[-1]
    if last.name == "auto":
        return "ils"
    return last.name if last.can_improve else "oropt"


def _choose_poses(model, alt, options, choice, index, result, lengths, closed, improver, seed,
                  time_limit):
    """Alternate optimal configurations for the order and re-improving the order (see poses).

    ``choice`` (global tile -> index into ``alt``) is updated in place for this region."""
    factor_matrix = None if lengths is None else lengths.factor
    current = result
    for _ in range(5):
        order = list(current.order)
        pairs = _tour_pairs(order, closed)
        factor = None if factor_matrix is None else [factor_matrix[i, j] for i, j in pairs]
        chosen, total = best_configs(model, alt, [options[t] for t in index], order, closed,
                                     factor)
        if total >= current.cost * (1 - 1e-12):
            break
        choice[index[np.array(order)]] = chosen
        sub = alt.take(choice[index])
        problem = solvers.Problem(model.matrix(sub, factor=factor_matrix), closed=closed,
                                  features=sub.features(), name=result.solver)
        better = solvers.solve(problem, improver, seed=seed, time_limit=time_limit, init=order,
                               **_POLISH_OPTIONS.get(improver, {}))
        current = better
    return current, alt.take(choice[index])


def _reprice(problem, pricer: MovePricer, result, improver: str, closed: bool, seed: int,
             time_limit, rounds: int = 4):
    """Re-improve the order while its moves, planned exactly, cost other than the matrix said
    (far pairs are priced by a lower bound, searched pairs by a bounded estimate): the tour's
    entries are replaced by their planned costs and the improver runs again from the order.
    Returns the result whose tour is cheapest as planned."""
    cost = np.array(problem.cost, dtype=float)
    current, keep, keep_cost = result, result, np.inf
    for _ in range(rounds):
        pairs = _tour_pairs(current.order, closed)
        changed = False
        for (i, j), mv in zip(pairs, pricer.plan_many(pairs), strict=True):
            c = mv.cost
            if abs(cost[i, j] - c) > 1e-9:
                cost[i, j], changed = c, True
        exact = float(sum(cost[i, j] for i, j in pairs))
        if exact < keep_cost:
            keep, keep_cost = current, exact
        if not changed:
            break
        current = solvers.solve(replace(problem, cost=cost), improver, seed=seed,
                                time_limit=time_limit, init=list(current.order),
                                **_POLISH_OPTIONS.get(improver, {}))
    return keep


def _planned_moves(pricer: MovePricer, index, local_order, closed) -> tuple[Move, ...]:
    g = pricer.g
    out = []
    pairs = _tour_pairs(local_order, closed)
    plans = pricer.plan_many(pairs)
    clearance = g.clearances_m(plans)
    for (i, j), mv, clear in zip(pairs, plans, clearance, strict=True):
        segs = [g.world(q) for q in mv.segments]
        poses = np.array(segs[:-1]) if len(segs) > 1 else None
        xy = pricer.tiles.xy
        pts = [xy[i]] + [q[:2] for q in segs[:-1] if np.hypot(*(q[:2] - xy[i])) > 1e-9] + [xy[j]]
        poly = np.array(pts)
        dedup = [poly[0]] + [p for a, p in zip(poly[:-1], poly[1:], strict=True)
                             if np.hypot(*(p - a)) > 1e-9]
        path = np.array(dedup) if len(dedup) > 2 else None
        straight = float(np.linalg.norm(xy[j] - xy[i]))
        parts = tuple({"kind": p.kind, "to": g.world(p.q_to).tolist(),
                       "shape": int(p.morph_to)} for p in mv.parts)
        out.append(Move(int(index[i]), int(index[j]), straight, mv.driven_cells * g.cell, path,
                        poses, parts, float(clear), tuple(float(t) for t in mv.terms),
                        mv.method))
    return tuple(out)


def _route(ws, sub: Tiles, index, local_order, lengths, closed) -> tuple[Move, ...]:
    pairs = np.array(_tour_pairs(local_order, closed), dtype=np.int64).reshape(-1, 2)
    straight = np.linalg.norm(sub.xy[pairs[:, 1]] - sub.xy[pairs[:, 0]], axis=1)
    paths = (route_moves(ws, sub.xy, lengths, pairs) if lengths is not None
             else [None] * len(pairs))
    moves = []
    for (i, j), s, path in zip(pairs.tolist(), straight, paths, strict=True):
        if path is not None and len(path) == 0:
            raise HtetranError(f"tiles {index[i]} and {index[j]} of one region are not "
                               "connected through free space")
        length = float(s) if path is None else polyline_length(path)
        moves.append(Move(int(index[i]), int(index[j]), float(s), length, path))
    return tuple(moves)


def plan(ws: Workspace, robot: Robot, params: PlanParams | None = None, *,
         tiling: Tiling | None = None, problem_hook=None, progress=None) -> Plan:
    """Plan complete coverage of ``ws`` with the choices in ``params`` (default
    :class:`PlanParams`). ``progress(step: str)`` is called before each stage.

    ``tiling``: tour this tiling of ``ws`` instead of tiling it (benchmarks share one tiling
    between solvers). ``problem_hook(problem)`` sees each region's solver problem (e.g. to
    bound it). The solver and its options are checked before any long work.
    """
    params = PlanParams() if params is None else params
    if not isinstance(params, PlanParams):
        raise TypeError(f"plan(): params must be a PlanParams, got {type(params).__name__}")
    params.check_solver_options()
    solver, profile, seed, closed = params.solver, params.profile, params.seed, params.closed
    time_limit, travel, pose_choice = params.time_limit, params.travel, params.pose_choice
    solver_options = params.solver_options
    step = progress or (lambda s: None)
    timings = {}
    t0 = time.perf_counter()
    if tiling is None:
        step("tiling")
        tiling = tile(ws, params.tiling, time_limit=params.tiling_time_limit, seed=seed)
    elif tiling.workspace is not ws:
        raise HtetranError("plan(): the given tiling belongs to another workspace")
    timings["tiling"] = time.perf_counter() - t0
    tiles = tiles_from_tiling(tiling)
    log.info("tiling (%s): %d tiles, %d free wedges uncovered, %.2f s", tiling.method,
             len(tiles), len(tiling.uncovered), timings["tiling"])
    model = EnergyModel.build(robot, profile)
    # whole-body moves: the configuration lattice of this map; tiles that no collision-free
    # motion joins to the rest of their region leave the tour (and count as uncovered)
    step("motion lattice")
    t1 = time.perf_counter()
    moves_graph = MoveGraph(ws, robot, model)
    tiling, unreachable = split_unreachable(tiling, moves_graph)
    if unreachable:
        tiles = tiles_from_tiling(tiling)
        log.info("%d tile(s) unreachable without a collision", len(unreachable))
    timings["motion_graph"] = time.perf_counter() - t1
    chain = solvers.parse_chain(solver)
    # time, energy and weighted:W on geodesic moves: pose choice by the objective's prices
    # (on by default), tour searches at the neighbouring weights (dense regions)
    by_objective = params.objective != "cost-weight" and travel == "geodesic"
    if pose_choice is None:  # by the objective: on for time, energy and weighted:W
        pose_choice = (by_objective
                       and np.bincount(tiling.region).max(initial=0) <= DENSE_MAX_TILES)
        params = replace(params, pose_choice=bool(pose_choice))
    if pose_choice and (np.bincount(tiling.region).max(initial=0) > DENSE_MAX_TILES):
        raise HtetranError(f"pose choice needs a dense cost matrix: regions of at most "
                           f"{DENSE_MAX_TILES} tiles")
    if pose_choice:
        improver = _polisher(chain)
        alt, owner, choice = alternatives(tiling)
        options = [np.flatnonzero(owner == t) for t in range(len(tiles))]
        if by_objective:  # configurations the move graph joins to the tile's own
            options = reachable_options(moves_graph, alt, options, choice)
    tours, region_costs = [], []
    graph = None
    pricing = MovePricing.of(robot)
    pose_cache = PoseCache()  # what the pose choices of the searches share
    search_log: list[dict] = []  # per region: the searches run and the one kept
    regions = np.unique(tiling.region)
    sizes = {int(r): int((tiling.region == r).sum()) for r in regions}
    for r in sorted(sizes, key=lambda r: (-sizes[r], r)):
        index = np.flatnonzero(tiling.region == r)
        if len(index) == 1:
            tours.append(RegionTour(r, (int(index[0]),), None))
            region_costs.append(model.breakdown(tiles, list(index), closed))
            continue
        step(f"costs region {r} ({len(index)} tiles)")
        t1 = time.perf_counter()
        pricer = SharedPricer(moves_graph, tiles.take(index),
                              TileNodes.of(moves_graph, tiles.take(index)), pose_cache.moves)
        problem, lengths = region_problem(ws, tiles, index, model, closed,
                                          f"{ws.name}/region{r}", travel, graph,
                                          pricer if travel == "geodesic" else None)
        # the solver minimises the chosen objective; the plan is priced in all of them.
        # Under time, energy or weighted:W (dense, geodesic) the search also runs for the
        # neighbouring weights and the tour that drives best for the objective is kept
        pooled = by_objective and len(index) <= DENSE_MAX_TILES
        searches = search_objectives(params.objective) if pooled else (params.objective,)
        cw_problem, best, values = problem, None, []
        timings["costs"] = timings.get("costs", 0.0) + time.perf_counter() - t1
        for k, objective in enumerate(searches):
            t1 = time.perf_counter()
            problem = objective_problem(cw_problem, objective, robot, model,
                                        tiles.take(index),
                                        pricer if travel == "geodesic" else None)
            timings["costs"] = timings.get("costs", 0.0) + time.perf_counter() - t1
            if problem_hook is not None and k == 0:
                problem_hook(problem)
            step(f"tour region {r} with {solver}" + (f" ({objective})" if pooled else ""))
            t1 = time.perf_counter()
            try:
                result = solvers.solve(problem, solver, seed=seed, time_limit=time_limit,
                                       **solver_options)
            except solvers.SolverFailedError as exc:
                if k == 0:  # the objective's own search: the plan has no tour
                    raise
                # a search at a neighbouring weight without a tour: the others stand
                log.warning("region %d: the search for %s ended without a tour (%s)", r,
                            objective, exc)
                values.append(None)
                continue
            if objective != "cost-weight" and isinstance(problem, solvers.Problem):
                # the matrix cannot price straight runs; the tour is re-ordered for them
                result = refine_result(result, problem, tiles.take(index), robot, objective,
                                       closed)
            timings["tour"] = timings.get("tour", 0.0) + time.perf_counter() - t1
            log.info("region %d: %d tiles toured by %s for %s: %s, cost %.6g, %.2f s", r,
                     len(index), result.solver, objective, result.status.value, result.cost,
                     result.wall_time_s)
            step(f"moves region {r}")
            t1 = time.perf_counter()
            if (travel == "geodesic" and isinstance(problem, solvers.Problem)
                    and objective == "cost-weight"):
                improver = _polisher(chain)
                result = _reprice(problem, pricer, result, improver, closed, seed, time_limit)
            tour = _region_tour(ws, model, tiles, index, r, result, lengths, closed, pricer)
            timings["routing"] = timings.get("routing", 0.0) + time.perf_counter() - t1
            posed_tiles, after = tiles, None
            if pose_choice and by_objective and isinstance(problem, solvers.Problem):
                t1 = time.perf_counter()
                tour, posed_tiles, before, after = objective_poses(
                    objective, robot, model, moves_graph, tiles, alt, options, choice, index,
                    problem, result, tour, closed, improver, seed, time_limit,
                    lambda tl, res, pr, ix=index, rg=r: _region_tour(ws, model, tl, ix, rg, res,
                                                                     None, closed, pr),
                    _POLISH_OPTIONS.get(improver), solver, cache=pose_cache)
                log.info("region %d: poses for %s, driven %.6g -> %.6g", r, objective,
                         before, after)
                timings["poses"] = timings.get("poses", 0.0) + time.perf_counter() - t1
            if pooled:
                # the pose choice drove its tour for this objective already
                value = (after if after is not None and objective == params.objective
                         else driven_value(robot, posed_tiles, tour[0], closed,
                                           params.objective, pricing))
                log.info("region %d: search for %s drives %.6g for %s", r, objective, value,
                         params.objective)
                values.append(value)
                if best is None or value < best[0] * (1 - 1e-9):
                    best = (value, tour, posed_tiles, objective)
        if pooled:
            _, tour, tiles, found_by = best
            search_log.append({"region": int(r), "searches": list(searches),
                               "values": values, "kept": found_by})
        if pose_choice and not by_objective:
            t1 = time.perf_counter()
            posed, sub_tiles = _choose_poses(model, alt, options, choice, index, result, lengths,
                                             closed, improver, seed, time_limit)
            posed_tiles = replace_tiles(tiles, index, sub_tiles)
            posed_lengths = None if lengths is None else replace(
                lengths, nodes=waypoint_nodes(ws, lengths.graph, sub_tiles.blocks))
            posed_sub = posed_tiles.take(index)
            nodes = TileNodes.of(moves_graph, posed_sub)
            alt_tour = None
            if (nodes.node >= 0).all():
                try:
                    alt_tour = _region_tour(ws, model, posed_tiles, index, r, posed,
                                            posed_lengths, closed,
                                            MovePricer(moves_graph, posed_sub, nodes))
                except HtetranError:  # a chosen configuration no safe motion reaches
                    alt_tour = None
            # the alternation prices moves by estimates; keep whichever is cheaper as
            # actually driven, so pose choice never costs more
            if alt_tour is not None and alt_tour[1].total < tour[1].total:
                tour, tiles = alt_tour, posed_tiles
            timings["poses"] = timings.get("poses", 0.0) + time.perf_counter() - t1
        tours.append(tour[0])
        region_costs.append(tour[1])
    cost = sum(region_costs, CostBreakdown())
    out = Plan(ws, robot, tiling, tiles, tuple(tours), cost, timings, params, tuple(unreachable),
               tuple(search_log))
    if params.pace is None:  # by the objective: how fast the tours are driven
        step("drive pace")
        t1 = time.perf_counter()
        pace = choose_pace(out, params.objective)
        timings["pace"] = time.perf_counter() - t1
        log.info("drive pace for %s: %.2f of the planar limits", params.objective, pace)
        out = replace(out, params=replace(params, pace=pace))
    timings["total"] = time.perf_counter() - t0
    log.info("plan: cost %.6g over %d region tour(s), %.2f s", cost.total, len(tours),
             timings["total"])
    return out
