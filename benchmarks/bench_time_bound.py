"""A lower bound on the sequential trajectory time of ANY closed tour of a tiling, against the
time and cost-weight plans: is "time plan <= 0.80 x cost-weight plan" reachable at all?

Per map (the tiling of ``bench_objectives.py``: ``ht.tile(ws, "auto", seed=0)``, unreachable
tiles removed as the pipeline removes them), every tile may take any of its configurations
(``planning.poses.alternatives``) and the tour any order. Bounds, solved per region:

- ``LB0`` (the plain bound): the exact TSP (``solvers`` "exact") of an optimistic matrix,
  ``low[i, j]`` = the cheapest configuration pair of tiles i, j of (x 0.99, the closed form vs
  the built trajectory, checked here): a pure translation at full speed
  (``MovePricing.passing``), any other move its closed-form direct time
  (``MovePricing.direct``) less ``G`` (0.027 s), a searched move without the stop overhead of
  its pure drives.
- ``LB1`` (with stops): every move rest to rest (0.99 x ``direct``, translations included),
  a searched move less ``S`` per place a straight run may join it to another move, and a
  saving of ``S`` (0.903 s, the most two drives lose by being driven as one run) wherever the
  tour can pass a tile without stopping: a translation into it and, from the same pose, a
  drive on along the same line to another tile's pose point. CP-SAT on the TSP plus one
  variable per such triple of tiles; its proven bound is used when the time limit ends it,
  with or without a tour found (status ``unknown``).
- ``LB2`` (``--gtsp-limit S``): LB1 with one configuration per tile (a tile arrives and
  leaves in the same one), CP-SAT on the configurations (the same model, :func:`pass_model`);
  only its proven bound counts, and that stays weak (random_room:50: 63.8-77.5 s after
  150-400 s), so it is off by default.

Where the exact solver of LB0 ends without a tour, that region's LB0 is 0 (a bound of any
tour) and its note says why; the benchmark goes on. Searched moves between two tiles up to
``--radius`` cells apart are planned as the pipeline plans them and
priced as planned; farther ones by the direct closed form less what they could share. All
hold for any plan of these tiles that the planner's moves make (direct where clear, else its
bounded lattice search), under the robot model of robot.toml, sequential mode with non-stop
straight runs (:func:`stop_prices` gives the argument). Then the cost-weight and time plans
are driven, and LB <= plan and each plan's own tour priced as the bounds price a tour <=
its driven time are asserted. ``--tilers`` adds the bounds of other tilings of the same maps
(against the auto tiling's cost-weight plan). What it proves: where max LB > 0.80 x the
cost-weight plan, no time plan of that tiling can meet the 0.80 target.

    nice -n 10 python benchmarks/bench_time_bound.py [--maps scenario1,...,random_room:100]
        [--tilers cpsat,backtrack,coverage] [--time-limit S] [--radius CELLS]
        [--gtsp-limit S] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import htetran_opt as ht
import solvers
from htetran_opt.bench import measure
from htetran_opt.bench.measure import recorded_command
from htetran_opt.errors import HtetranError
from htetran_opt.instances import random_room
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.moves import MoveGraph
from htetran_opt.motion.pricing import MovePricing, motion_prices
from htetran_opt.planning.move_costs import TileNodes, split_unreachable
from htetran_opt.planning.pipeline import plan
from htetran_opt.planning.poses import alternatives

MAPS = "scenario1,scenario2,testbed,random_room:50,random_room:75,random_room:100"
TILERS = "cpsat,backtrack,coverage"
#: The closed form vs the built trajectory (tests hold them within 1 %).
TOLERANCE = 0.99
TARGET = 0.80
#: Directions closer than this (sine of the angle) count as one line when looking for passes
#: (looser than the trajectory's own 1e-9: more passes allowed, the bound only weaker).
LINE_SIN = 1e-6
#: Integer scale of the CP-SAT model (costs rounded down, savings up: the bound stays valid).
SCALE = 1e4
#: Price [s] of a move no plan can make (above any tour here).
IMPOSSIBLE_S = 1e4


def workspace(spec: str, robot):
    """A built-in map by name, or ``random_room:N`` (seed 0), as bench_objectives.py."""
    if spec.startswith("random_room:"):
        return random_room(0, int(spec.split(":")[1]), robot.cell_size_m)
    return ht.workspace(spec)


def stop_overheads(pricing: MovePricing) -> tuple[float, float, float]:
    """What a stop adds to a straight drive, ``c(L) = rest_to_rest(L) - L / v`` [s], on a fine
    grid of ``L``: its largest value ``C``, the largest loss when pieces of two moves are
    driven as one unit ``S = max c(a) + c(b) - c(a + b)``, and the largest fall beyond a length
    ``G = max_{L' >= L} c(L) - c(L')`` (``c`` rises above its cruise value ``T1`` for drives
    just too short to cruise, so it is not monotone). Each gets 1e-3 s of margin for the grid.
    """
    v = pricing.limits.planar.velocity
    long = np.linspace(0.0, 20.0, 40001)
    c_long = pricing.drive(long)[0] - long / v
    cap = float(c_long.max())
    fall = float(np.max(c_long - np.minimum.accumulate(c_long[::-1])[::-1]))
    short = np.linspace(0.0, 1.0, 2001)  # beyond ~0.26 m every drive cruises: c = T1
    c = pricing.drive(short)[0] - short / v
    a, b = np.meshgrid(np.arange(len(short)), np.arange(len(short)))
    ok = (a + b) < len(short)
    loss = float(np.max(c[a[ok]] + c[b[ok]] - c[(a + b)[ok]]))
    assert abs(c[-1] - c_long[-1]) < 1e-9, "drives of 1 m do not cruise"
    return cap + 1e-3, loss + 1e-3, fall + 1e-3


def check_shape_paths(pricing: MovePricing, robot) -> None:
    """The closed form's shape change (swings along the planner's shape path, one hinge a
    segment) is the fastest sequence of one-hinge swings between the two shapes, so no
    searched move changes shape faster."""
    from scipy.sparse.csgraph import floyd_warshall

    from htetran_opt.model.morphology import servo_angles_rad
    from trajectories.closed_form import rest_to_rest

    s = servo_angles_rad(robot)
    d = np.abs(s[:, None, :] - s[None, :, :])
    one = (d > 1e-9).sum(-1) == 1
    w = np.where(one, rest_to_rest(d.max(-1), *pricing.limits.hinge[0].as_tuple())[0], 0.0)
    assert all(h.as_tuple() == pricing.limits.hinge[0].as_tuple() for h in pricing.limits.hinge)
    assert np.allclose(floyd_warshall(w), pricing.shape_time, atol=1e-9), "shape path not fastest"


def reachable(ws, robot, tiling):
    """The tiling without the tiles no safe motion joins (as ``plan`` removes them), its
    configurations, their graph nodes (``TileNodes``, computed once) and the move graph."""
    model = ht.EnergyModel.build(robot, "paper")
    graph = MoveGraph(ws, robot, model)
    reduced, _ = split_unreachable(tiling, graph)
    alt, owner, _ = alternatives(reduced)
    nodes = TileNodes.of(graph, alt)
    keep = np.flatnonzero(nodes.node >= 0)  # a configuration the body fits in
    return reduced, alt.take(keep), owner[keep], nodes.take(keep), graph


def config_pairs(alt, pricing: MovePricing):
    """(m, m) closed-form direct times, the pure-translation mask and the distances of every
    pair of configurations."""
    m = len(alt)
    src, dst = np.repeat(np.arange(m), m), np.tile(np.arange(m), m)
    t, _ = pricing.direct(alt, src, dst)
    dist = np.hypot(*(alt.xy[dst] - alt.xy[src]).T)
    turn = np.abs((alt.heading[dst] - alt.heading[src] + np.pi) % (2 * np.pi) - np.pi)
    trans = (alt.morph[src] == alt.morph[dst]) & (turn < 1e-9)
    return t.reshape(m, m), trans.reshape(m, m), dist.reshape(m, m)


def searched(graph, nodes: TileNodes) -> np.ndarray:
    """(m, m) True where no direct motion joins two configurations (the planner searches)."""
    m = len(nodes.config)
    out = np.empty((m, m), dtype=bool)
    for i in range(m):
        dst = np.arange(m)
        cost = graph.direct_costs(np.full(m, nodes.config[i]), np.repeat(
            nodes.offset[i][None], m, axis=0), nodes.config[dst], nodes.offset[dst])
        out[i] = ~np.isfinite(cost)
    return out


def searched_units(mv, graph, pricing) -> tuple[float, float, int]:
    """A searched move's closed-form time [s] (its segments, each rest to rest), the stop
    overhead of its pure-drive segments (those a straight run may share) and the number of
    places a run could join it to another unit: its first and last segment when pure drives,
    and each pair of consecutive pure-drive segments."""
    from trajectories.closed_form import segment_cost
    from trajectories.dofs import HINGES, PSI, wrap_angle
    from trajectories.power import N_FEATURES

    ends = np.array([graph.world(q) for q in mv.segments])
    q0 = np.vstack([graph.world(mv.parts[0].q_from)[None], ends[:-1]])
    t, _ = segment_cost(q0, ends, pricing.limits, np.zeros((5, N_FEATURES)))
    d = ends - q0
    length = np.hypot(d[:, 0], d[:, 1])
    pure = ((np.abs(wrap_angle(d[:, PSI])) <= 1e-9)
            & np.all(np.abs(d[:, list(HINGES)]) <= 1e-9, axis=1) & (length > 1e-9))
    v = pricing.limits.planar.velocity
    own = float(np.sum(np.where(pure, pricing.drive(length)[0] - length / v, 0.0)))
    joins = int(pure[0]) + int(pure[-1]) + int(np.sum(pure[:-1] & pure[1:]))
    return float(t.sum()), own, joins


def plan_searched(graph, alt, owner, nodes: TileNodes, search, dist, radius_m: float,
                  pricing):
    """(m, m) closed-form time, pure-drive overhead and joins (:func:`searched_units`) of the
    searched moves between configurations of two different tiles at most ``radius_m`` apart,
    planned as the pipeline plans them (``MovePricer.plan``: the bounded lattice search); inf
    where that search finds nothing (no plan can make the move), NaN where not planned
    (farther apart, or two configurations of one tile: no tour makes that move, and
    :func:`tile_min` and the LB2 model never price it)."""
    from htetran_opt.planning.move_costs import MovePricer

    pricer = MovePricer(graph, alt, nodes)
    shape = search.shape
    t, own, joins = np.full(shape, np.nan), np.zeros(shape), np.zeros(shape, dtype=np.int64)
    other_tile = owner[:, None] != owner[None, :]
    for i, j in np.argwhere(search & (dist <= radius_m) & other_tile):
        try:
            mv = pricer.plan(int(i), int(j), direct=False)
        except HtetranError:
            t[i, j] = np.inf
            continue
        t[i, j], own[i, j], joins[i, j] = searched_units(mv, graph, pricing)
    return t, own, joins


def tile_min(price: np.ndarray, owner: np.ndarray, n: int) -> np.ndarray:
    """(n, n) minimum of ``price`` (m, m) over the configurations of each pair of tiles."""
    best = np.full((n, price.shape[1]), np.inf)
    np.minimum.at(best, owner, price)
    low = np.full((n, n), np.inf)
    np.minimum.at(low.T, owner, best.T)
    np.fill_diagonal(low, 0.0)
    return low


def plain_prices(direct, trans, search, dist, pricing, fall: float, planned) -> np.ndarray:
    """LB0's configuration prices (x 0.99): a pure translation at full speed, any other move
    its closed-form direct time less ``G`` (a drive-first direct move may end a straight run,
    whose stop overhead is at least its own less ``G``); a searched move as planned without
    the stop overheads of its pure drives (they may share runs), or, farther apart than the
    moves planned, its direct time without its drive's overhead."""
    v = pricing.limits.planar.velocity
    t_plan, own_plan, _ = planned
    own = pricing.drive(dist)[0] - dist / v
    other = np.where(search, direct - own, direct - fall)
    price = np.where(trans, pricing.passing(dist)[0], other)
    price = np.where(search & ~np.isnan(t_plan), np.maximum(price, t_plan - own_plan), price)
    return TOLERANCE * price


def stop_prices(direct, search, loss: float, fall: float, planned) -> np.ndarray:
    """LB1's configuration prices: 0.99 x direct (every move rest to rest); a searched move
    0.99 x its planned time less ``S`` per place a run may join it to another unit, or, if
    not planned (far apart), 0.99 x direct less ``G + 2 S``; each pass the tour makes between
    two direct moves saves ``S`` (:func:`stop_bound`).

    Why the bound holds: the sequential trajectory is a chain of rest-to-rest units (a
    segment, or a straight run of pure translations driven without stopping); a unit driving
    ``L`` takes ``L / v + c(L)`` besides its swings and turns. A direct move is one drive of
    the straight distance ``D`` with its swings (the fastest one-hinge path,
    :func:`check_shape_paths`) and quarter turns: the closed form; a searched one drives a
    path ``P >= D``, swings and turns at least as much. A unit holding pieces of ``k`` moves
    has ``c(L) >= sum c(piece) - (k - 1) S`` (induction on ``S``), so over the tour the
    overheads are at least the moves' own less ``S`` per pass from one move to the next; a
    searched move's own pieces have ``sum c >= c(P) >= c(D) - G`` (``c`` subadditive, checked).
    A pass next to a searched move is paid by that move's ``2 S``; a pass between two direct
    moves needs the first to be a pure translation into the tile (a direct move changing shape
    or heading ends with a swing or turn in its last segment) and the second to leave that
    pose straight on along the line (a translation, or a drive-first direct move, to the next
    pose point): the triples of :func:`passes`. The built trajectory is at least 0.99 x its
    closed form (measured below)."""
    t_plan, _, joins = planned
    far = TOLERANCE * direct - np.where(search, fall + 2.0 * loss, 0.0)
    near = TOLERANCE * t_plan - loss * joins
    return np.where(search & ~np.isnan(t_plan), np.maximum(near, far), far)


def passes(alt, owner, trans, configs) -> np.ndarray:
    """(p, 3) configuration triples (a, b, c) among ``configs`` the robot could drive through
    b without stopping: a translates into b, and from b's pose the line goes on, same
    direction, to c's pose point (three different tiles)."""
    out = []
    xy = alt.xy
    cand = np.asarray(configs)
    for cj in cand:
        ins = cand[trans[cand, cj] & (owner[cand] != owner[cj])]
        if not len(ins):
            continue
        u = xy[cj] - xy[ins]  # (p, 2) arrival directions
        w = xy[cand] - xy[cj]  # (q, 2) onward
        cross = np.abs(u[:, None, 0] * w[None, :, 1] - u[:, None, 1] * w[None, :, 0])
        dot = u[:, None, 0] * w[None, :, 0] + u[:, None, 1] * w[None, :, 1]
        scale = np.linalg.norm(u, axis=1)[:, None] * np.linalg.norm(w, axis=1)[None, :]
        ok = (cross <= LINE_SIN * scale) & (dot > 0.0)
        ok &= (owner[cand][None, :] != owner[cj]) & (owner[cand][None, :] != owner[ins][:, None])
        ia, kb = np.nonzero(ok)
        out.append(np.column_stack([ins[ia], np.full(len(ia), cj), cand[kb]]))
    return np.concatenate(out) if out else np.zeros((0, 3), dtype=np.int64)


def pass_model(price: dict, triples, saving: float, skips: int = 0, groups=()):
    """The CP-SAT model of LB1 and LB2: a circuit over the arcs of ``price`` ((a, b) -> [s]),
    nodes ``0..skips-1`` each with a skip literal (a self-loop: the circuit may leave it out)
    and exactly one node of each of ``groups`` kept; a pass literal per triple (a, b, c) whose
    two arcs exist, used only when the circuit drives a -> b -> c (at most one pass per arc
    in and per arc out); minimise ``sum price - saving x (passes used)``. Prices are rounded
    down and the saving up (``SCALE``), so the integer optimum, and any bound on it, stays a
    bound of the real one. Returns the model and the arc literals."""
    from ortools.sat.python import cp_model

    md = cp_model.CpModel()
    skip = [md.NewBoolVar(f"s{a}") for a in range(skips)]
    x = {(a, b): md.NewBoolVar(f"x{a}_{b}") for a, b in price}
    md.AddCircuit([(a, a, s) for a, s in enumerate(skip)] + [(a, b, v) for (a, b), v in x.items()])
    for g in groups:
        md.AddExactlyOne([skip[a].Not() for a in g])
    y = {}
    for a, b, c in triples:
        if (a, b) in x and (b, c) in x:
            y[a, b, c] = md.NewBoolVar(f"y{a}_{b}_{c}")
    into, out = {}, {}
    for (a, b, c), v in y.items():
        into.setdefault((a, b), []).append(v)
        out.setdefault((b, c), []).append(v)
    for key, vs in (*into.items(), *out.items()):
        md.Add(sum(vs) <= x[key])
    sav = int(np.ceil(saving * SCALE))
    md.Minimize(sum(int(np.floor(price[k] * SCALE)) * v for k, v in x.items())
                - sav * sum(y.values()))
    return md, x


def proven_bound(md, time_limit: float) -> tuple[float, str]:
    """CP-SAT on a :func:`pass_model` (2 workers, seed 0, subtour cuts as ``solvers.exact``):
    its proven lower bound and status. Stopped by the time limit, found tour or not
    (``UNKNOWN``), the bound it has proven still holds; it is taken at 0 when below (no tour
    takes a negative time)."""
    from ortools.sat.python import cp_model

    sv = cp_model.CpSolver()
    sv.parameters.num_workers = 2
    sv.parameters.max_time_in_seconds = time_limit
    sv.parameters.random_seed = 0
    sv.parameters.ignore_subsolvers.append("default_lp")  # as solvers.exact: subtour cuts
    sv.parameters.extra_subsolvers.append("max_lp")
    code = sv.Solve(md)
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE, cp_model.UNKNOWN):
        raise RuntimeError(f"CP-SAT: {sv.StatusName(code)} (the model is wrong)")
    return max(sv.BestObjectiveBound() / SCALE, 0.0), sv.StatusName(code).lower()


def gtsp_bound(price: np.ndarray, owner: np.ndarray, triples: np.ndarray, saving: float,
               time_limit: float) -> tuple[float, str]:
    """LB2: like :func:`stop_bound` on the configurations themselves, each tile visited in
    exactly ONE of its configurations (it arrives and leaves in the same one): a circuit
    through one configuration per tile (the others skipped), CP-SAT's proven bound."""
    tiles = np.unique(owner)
    if len(tiles) < 2:
        return 0.0, "single tile"
    m = len(owner)
    arcs = {(a, b): price[a, b] for a in range(m) for b in range(m)
            if owner[a] != owner[b] and price[a, b] < IMPOSSIBLE_S}
    md, _ = pass_model(arcs, triples.tolist(), saving, skips=m,
                       groups=[np.flatnonzero(owner == t) for t in tiles])
    return proven_bound(md, time_limit)


def tsp_bound(low: np.ndarray, time_limit: float) -> tuple[float, str]:
    """The exact closed TSP of ``low``: its proven lower bound and status. Where the exact
    solver ends without a tour (or without a bound) the bound is 0 (true of any tour) and the
    status says why, so one region's failure leaves the rest of the benchmark running."""
    n = len(low)
    if n < 2:
        return 0.0, "single tile"
    try:
        res = solvers.solve(solvers.Problem(low, closed=True), "exact", seed=0,
                            time_limit=time_limit)
    except solvers.SolverError as exc:
        return 0.0, f"exact failed, bound 0 ({exc})"
    if res.lower_bound is None:
        return 0.0, f"{res.status.value} without a bound, bound 0"
    return float(res.lower_bound), res.status.value


def stop_bound(arc: np.ndarray, triples, saving: float, time_limit: float, hint
               ) -> tuple[float, str]:
    """Min over closed tours of ``sum arc - saving x (passes used)``, a pass (i, j, k) used
    only when the tour drives i -> j -> k (CP-SAT from the tour ``hint``): the proven lower
    bound (:func:`proven_bound`)."""
    n = len(arc)
    if n < 2:
        return 0.0, "single tile"
    md, x = pass_model({(i, j): arc[i, j] for i in range(n) for j in range(n) if i != j},
                       triples, saving)
    used = set(zip(hint, np.roll(hint, -1).tolist(), strict=True))
    for k, v in x.items():
        md.AddHint(v, k in used)
    return proven_bound(md, time_limit)


def finite(low: np.ndarray) -> np.ndarray:
    """``low`` with a pair no plan can move between (every configuration pair's search fails)
    priced IMPOSSIBLE_S instead of inf (the solvers take finite costs; still a bound)."""
    return np.where(np.isfinite(low), low, IMPOSSIBLE_S)


def bounds(ws, robot, tiling, pricing: MovePricing, overheads: tuple[float, float, float],
           time_limit: float, radius: float, gtsp_limit: float) -> dict:
    """LB0 and LB1 of one tiling, summed over its regions (each region its own tour);
    ``overheads``: :func:`stop_overheads` of ``pricing`` (the robot's, computed once a run)."""
    reduced, alt, owner, nodes, graph = reachable(ws, robot, tiling)
    n = len(reduced.morph)
    direct, trans, dist = config_pairs(alt, pricing)
    cap, loss, fall = overheads
    search = searched(graph, nodes)
    planned = plan_searched(graph, alt, owner, nodes, search, dist, radius * robot.cell_size_m,
                            pricing)
    cfg_plain = finite(plain_prices(direct, trans, search, dist, pricing, fall, planned))
    plain = tile_min(cfg_plain, owner, n)
    cfg_stop = finite(stop_prices(direct, search, loss, fall, planned))
    stop = tile_min(cfg_stop, owner, n)
    lb0 = lb1 = lb2 = 0.0
    notes, n_pass = [], 0
    for r in np.unique(reduced.region):
        idx = np.flatnonzero(reduced.region == r)
        v0, s0 = tsp_bound(plain[np.ix_(idx, idx)], time_limit)
        local = {int(t): k for k, t in enumerate(idx)}
        cfgs = np.flatnonzero(np.isin(owner, idx))
        cfg_trip = passes(alt, owner, trans, cfgs)
        trip = {(local[i], local[j], local[k]) for i, j, k in owner[cfg_trip].tolist()}
        sub = stop[np.ix_(idx, idx)]
        hint = list(solvers.solve(solvers.Problem(np.maximum(sub, 0.0), closed=True),
                                  "nearest").order) if len(idx) > 1 else [0]
        v1, s1 = stop_bound(sub, trip, loss, time_limit, hint)
        pos = np.full(len(owner), -1)
        pos[cfgs] = np.arange(len(cfgs))
        v2, s2 = (gtsp_bound(cfg_stop[np.ix_(cfgs, cfgs)], owner[cfgs], pos[cfg_trip], loss,
                             gtsp_limit) if gtsp_limit > 0 else (0.0, "not run"))
        lb0, lb1, lb2, n_pass = lb0 + v0, lb1 + v1, lb2 + v2, n_pass + len(trip)
        notes.append(f"region {r}: {len(idx)} tiles, LB0 {s0}, LB1 {s1}, LB2 {s2}")
    return {"tiles": n, "lb0": lb0, "lb1": lb1, "lb2": lb2, "C": cap, "S": loss, "G": fall,
            "passes": n_pass, "searched": float(search.mean()), "notes": notes,
            "planned": int(np.isfinite(planned[0]).sum()),
            "impossible": int(np.isinf(planned[0]).sum()), "alt": alt,
            "cfg_plain": cfg_plain, "cfg_stop": cfg_stop}


def driven(ws, robot, tiling, obj: str):
    """The plan for ``obj`` (default solver, seed 0) on ``tiling``, driven sequentially."""
    p = plan(ws, robot, ht.PlanParams(objective=obj, seed=0), tiling=tiling)
    mo = plan_motion(p, mode="sequential")
    return p, mo, mo.totals().report.time_s


def tolerance(motion, pricing) -> tuple[float, float, int]:
    """Built / closed-form duration of every unit (segment or straight run) of a motion:
    (smallest, largest, units)."""
    ratios = []
    for tour, units in zip(motion.tours, motion_prices(motion, pricing), strict=True):
        segs = tour.trajectory.segments
        for ks, t_cf, _ in units:
            if t_cf > 1e-9:
                ratios.append(sum(segs[k].duration for k in ks) / t_cf)
    r = np.asarray(ratios)
    return float(r.min()), float(r.max()), len(r)


def own_prices(p, motion, b) -> tuple[float, float]:
    """The plan's own tour priced as LB0 and LB1 price a tour (its tiles' configurations,
    its passes between direct moves): what its driven time must not be below (the bound's
    prices checked move by move on a real plan, not only the optimum)."""
    alt = b["alt"]
    key = {tuple(int(v) for v in alt.blocks[a].ravel()): a for a in range(len(alt))}
    cfg = np.array([key[tuple(int(v) for v in bl.ravel())] for bl in p.tiles.blocks])
    v0 = v1 = 0.0
    for tour, tm in zip(p.tours, motion.tours, strict=True):
        order = list(tour.order)
        if len(order) < 2:
            continue
        for i, j in zip(order, order[1:] + order[:1], strict=True):
            v0 += b["cfg_plain"][cfg[i], cfg[j]]
            v1 += b["cfg_stop"][cfg[i], cfg[j]]
        method = {(m.src, m.dst): m.method for m in tour.moves}
        rec = tm.records
        for first, last in tm.trajectory.runs:
            for k in range(first, last):
                a, nxt = rec[k], rec[k + 1]
                if a.part == a.parts - 1 and "search" not in (method[a.src, a.dst],
                                                               method[nxt.src, nxt.dst]):
                    v1 -= b["S"]
    return v0, v1


def map_rows(spec: str, robot, args, tilers: list[str], pricing: MovePricing, overheads):
    """Bounds, plans and checks of one map (and the bounds of its other tilings)."""
    ws = workspace(spec, robot)
    tiling = ht.tile(ws, "auto", seed=0)
    t0 = time.perf_counter()
    b = bounds(ws, robot, tiling, pricing, overheads, args.time_limit, args.radius,
               args.gtsp_limit)
    b["seconds"] = time.perf_counter() - t0
    row = {"b": b}
    for obj in ("cost-weight", "time"):
        p, mo, t = driven(ws, robot, tiling, obj)
        assert len(p.tiles) == b["tiles"], f"{spec}: the plan has {len(p.tiles)} tiles"
        own = own_prices(p, mo, b)
        for name, val in (("LB0", b["lb0"]), ("LB1", b["lb1"]), ("LB2", b["lb2"]),
                          ("own LB0 price", own[0]), ("own LB1 price", own[1])):
            assert val <= t, f"{spec}: {name} {val:.2f} above the {obj} plan's {t:.2f} s"
        row[obj] = (t, tolerance(mo, pricing), own)
    print(f"  {spec}: LB0 {b['lb0']:.1f} LB1 {b['lb1']:.1f} LB2 {b['lb2']:.1f} time "
          f"{row['time'][0]:.1f} cw {row['cost-weight'][0]:.1f} ({b['seconds']:.0f} s for the "
          f"bounds)", file=sys.stderr, flush=True)
    row["others"] = []
    for m in tilers:
        try:
            other = ht.tile(ws, m, seed=0)
            ob = bounds(ws, robot, other, pricing, overheads, args.time_limit, args.radius,
                        0.0)
        except Exception as exc:  # a tiler that does not run on this map: say why
            row["others"].append((m, None, f"{type(exc).__name__}: {exc}"[:90]))
            continue
        row["others"].append((m, ob, ""))
        print(f"  {spec} {m}: {ob['tiles']} tiles, LB0 {ob['lb0']:.1f} LB1 {ob['lb1']:.1f}",
              file=sys.stderr, flush=True)
    return row


def report(spec: str, row) -> tuple[str, str, str, list[str]]:
    """The map's line of the main table, its notes, its check line and its other tilings."""
    b = row["b"]
    tp, cw = row["time"][0], row["cost-weight"][0]
    lb = max(b["lb0"], b["lb1"], b["lb2"])
    verdict = "**unreachable (proved)**" if lb / cw > TARGET else "not decided"
    main = (f"| {spec} | {b['tiles']} | {b['lb0']:.1f} | {b['lb1']:.1f} | {b['lb2']:.1f} | "
            f"{tp:.1f} | {cw:.1f} | {lb / cw:.3f} | {tp / cw:.3f} | {verdict} |")
    note = (f"- {spec}: {'; '.join(b['notes'])}; {b['passes']} pass triples; "
            f"{100 * b['searched']:.0f} % of configuration pairs without a direct move, "
            f"{b['planned']} of them planned ({b['impossible']} impossible); bounds in "
            f"{b['seconds']:.0f} s")
    checks = []
    for obj in ("cost-weight", "time"):
        t, (lo, hi, k), (o0, o1) = row[obj]
        checks.append(f"{k} units {lo:.4f} - {hi:.4f} | {o0 / t:.3f} | {o1 / t:.3f}")
    check = f"| {spec} | " + " | ".join(checks) + " |"
    others = []
    for m, ob, why in row["others"]:
        if ob is None:
            others.append(f"| {spec} | {m} | - | - | - | - | {why} |")
            continue
        best = max(ob["lb0"], ob["lb1"])
        others.append(f"| {spec} | {m} | {ob['tiles']} | {ob['lb0']:.1f} | {ob['lb1']:.1f} | "
                      f"{best / cw:.3f} | {'no' if best / cw > TARGET else 'not excluded'} |")
    return main, note, check, others


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=MAPS)
    ap.add_argument("--tilers", default=TILERS, help="other tilers to bound ('' for none)")
    ap.add_argument("--time-limit", type=float, default=120.0,
                    help="per region and bound [s]; the proven bound is used when it ends")
    ap.add_argument("--radius", type=float, default=4.0,
                    help="searched moves up to this many cells apart are planned")
    ap.add_argument("--gtsp-limit", type=float, default=0.0,
                    help="CP-SAT time limit of LB2 per region [s] (0: not run, the default)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    robot = ht.load_robot()
    tilers = [m for m in args.tilers.split(",") if m]
    pricing = MovePricing.of(robot)  # the robot's: one for every map and tiling
    check_shape_paths(pricing, robot)
    overheads = stop_overheads(pricing)
    lines = ["# A lower bound on the time of any plan of a tiling", "",
             f"Command: `{recorded_command('bench_time_bound.py', argv or sys.argv[1:])}`", "",
             "Sequential mode with non-stop straight runs (as the objectives benchmark drives "
             "the plans), tiling auto seed 0, default solver, robot.toml. LB0: exact TSP of "
             "the best-configuration-pair matrix, translations at full speed; LB1: every stop "
             "counted (TSP with passes, CP-SAT); LB2: LB1 with one configuration per tile "
             "(CP-SAT, its proven bound at the time limit). The script's docstring and "
             ":func:`stop_prices` say why each is a bound.", "",
             "| map | tiles | LB0 [s] | LB1 [s] | LB2 [s] | time plan [s] | cost-weight plan [s] "
             "| max LB / cw | time / cw | time <= 0.80 cw |", "|---|---|---|---|---|---|---|---|"
             "---|---|"]
    notes, checks, others = [], [], []
    for spec in args.maps.split(","):
        main_line, note, check, other = report(
            spec, map_rows(spec, robot, args, tilers, pricing, overheads))
        lines.append(main_line)
        notes.append(note)
        checks.append(check)
        others += other
    lines += ["", *notes, "", "## Checks on the plans", "",
              "Built / closed-form duration of every unit (segment or straight run, "
              "`motion_prices`), and the plan's own tour priced as LB0 and LB1 price a tour, "
              "over its driven time (must be <= 1).", "",
              "| map | cost-weight: built / closed form | own LB0 / driven | own LB1 / driven "
              "| time: built / closed form | own LB0 / driven | own LB1 / driven |",
              "|---|---|---|---|---|---|---|", *checks]
    if others:
        lines += ["", "## Other tilings of the same maps", "",
                  "Their bounds (LB0, LB1) against the auto tiling's cost-weight plan: could "
                  "another tiling's plan be 0.80 x that or faster?", "",
                  "| map | tiler | tiles | LB0 [s] | LB1 [s] | max LB / auto cw | could reach "
                  "0.80 |", "|---|---|---|---|---|---|---|", *others]
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
