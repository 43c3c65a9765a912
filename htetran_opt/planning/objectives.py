"""What the tour minimises: the paper's cost weight, time, motion energy, or a weighted sum.

Objectives by name (checked by :func:`htetran_opt.planning.params.check_objective`):

- ``cost-weight``: the paper's energy model (kg m), the moves as planned for the whole body;
- ``time``: trajectory time [s] of each move;
- ``energy``: motion energy [J] of each move (what the drives and servos draw beyond idle);
- ``weighted:W``, W in [0, 1]: ``W * time / T_cell + (1 - W) * energy / E_cell``, with
  ``T_cell`` and ``E_cell`` the time and motion energy of a straight one-cell move, so both
  terms count in "cell moves" (``weighted:1`` orders like ``time``, ``weighted:0`` like
  ``energy``).

Time and energy of a move come in closed form (:mod:`htetran_opt.motion.pricing`) for the
direct sequential move (shape change, turn, straight drive) between the two tiles. A move the
whole-body planner routes around obstacles or re-plans is priced higher in the same ratio as
its planned cost exceeds the planner's lower bound for the move (the ``pricer`` of
:mod:`htetran_opt.planning.move_costs`, both in the planner's units), so detours cost time and
energy too. A matrix cannot price the straight runs driven without stopping (they depend on
consecutive moves), so the solver's tour is then re-ordered on its driven value, runs
included (:mod:`htetran_opt.planning.run_tours`). The plan is then driven and reported from
the real trajectory.
"""

from __future__ import annotations

import weakref

import numpy as np

import solvers
from htetran_opt.model.energy import EnergyModel, wrap_angle
from htetran_opt.motion.pricing import MovePricing, parts_prices
from htetran_opt.planning.sparse_costs import ListedPairs
from htetran_opt.planning.travel import nearest

COST_WEIGHT = "cost-weight"
#: Objective names; ``weighted:W`` takes a weight W in [0, 1].
NAMES = (COST_WEIGHT, "time", "energy", "weighted:W")
#: A planned move costs at most this many times the direct move's objective value.
MAX_DETOUR_SCALE = 20.0
#: Near pairs per tile whose planned move is priced part by part (the planner's own ``k``).
NEAR = 24
#: At most this many searched moves are priced part by part per region (the rest are scaled).
SEARCH_PAIRS = 5000
#: Regions up to this many tiles have every pair without a direct move priced as planned.
ALL_PAIRS_MAX = 150


def weight_of(objective: str) -> float:
    """The time weight W in [0, 1] of a checked objective name: 1 for time, 0 for energy."""
    if objective == "time":
        return 1.0
    if objective == "energy":
        return 0.0
    if objective.startswith("weighted:"):
        return float(objective.split(":", 1)[1])
    raise ValueError(f"objective {objective!r} has no time weight")


#: The time weights the tour search of time, energy and weighted:W runs at: the objective's
#: own and its neighbours here (a search at a nearby weight often finds the better tour).
SEARCH_WEIGHTS = (0.0, 0.25, 0.5, 0.75, 1.0)


def objective_name(weight: float) -> str:
    """The objective of time weight ``weight``: time (1), energy (0), else weighted:W."""
    if weight >= 1.0:
        return "time"
    if weight <= 0.0:
        return "energy"
    return f"weighted:{weight:g}"


def search_objectives(objective: str) -> tuple[str, ...]:
    """The objectives the tour search of ``objective`` runs for: itself first, then the
    weights of :data:`SEARCH_WEIGHTS` within 0.25 of its own (the plan keeps the tour that
    drives best for ``objective``); ``cost-weight`` alone."""
    if objective == COST_WEIGHT:
        return (objective,)
    w = weight_of(objective)
    out = [objective]
    for v in SEARCH_WEIGHTS:
        name = objective_name(v)
        if 0.0 < abs(v - w) <= 0.25 + 1e-9 and name not in out:
            out.append(name)
    return tuple(out)


def combine(objective: str, pricing: MovePricing, time_s, energy_J) -> np.ndarray:
    """The objective value of moves with these times [s] and motion energies [J]."""
    w = weight_of(objective)
    if objective == "time":
        return np.asarray(time_s, dtype=float)
    if objective == "energy":
        return np.asarray(energy_J, dtype=float)
    return w * np.asarray(time_s) / pricing.cell_time + (1.0 - w) * np.asarray(
        energy_J) / pricing.cell_energy


def _prices(pricing: MovePricing, sub, src, dst) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form time and energy of moves; a pure translation (same shape and heading) is
    priced half way between stopping at the tile and passing it at full speed, since a tour of
    such moves along a line is driven without stopping (``trajectories.runs``) -- this is how
    the tour search learns that straight runs are cheap."""
    t, e = pricing.direct(sub, src, dst)
    turn = np.abs(wrap_angle(sub.heading[dst] - sub.heading[src]))
    keep = (sub.morph[src] == sub.morph[dst]) & (turn < 1e-9) & (src != dst)
    if keep.any():
        length = np.linalg.norm(sub.xy[dst[keep]] - sub.xy[src[keep]], axis=-1)
        tp, ep = pricing.passing(length)
        t[keep] = 0.5 * (t[keep] + tp)
        e[keep] = 0.5 * (e[keep] + ep)
    return t, e


def move_values(objective: str, pricing: MovePricing):
    """``price(tiles, src, dst)``: the objective values of the direct moves ``src[i] ->
    dst[i]`` between ``tiles``, pure translations priced half way as in the matrix (what pose
    choice compares configurations by, :func:`htetran_opt.planning.poses.best_configs`)."""

    def price(tiles, src, dst):
        return combine(objective, pricing, *_prices(pricing, tiles, np.asarray(src),
                                                    np.asarray(dst)))

    return price


def _scale(planned: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """The planner's cost of a move over its lower bound for the move (both in the planner's
    units): 1 for a move as cheap as it can be, more for detours and re-planned moves."""
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(bound > 1e-12, planned / bound, 1.0)
    s = np.nan_to_num(s, nan=1.0, posinf=MAX_DETOUR_SCALE)
    return np.clip(s, 1.0, MAX_DETOUR_SCALE)


#: Closed-form (time, energy) of planned moves, by move: a move is priced once however many
#: searches, pose choices and re-pricings of a plan meet it (:func:`planned_prices`).
_PRICED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def planned_prices(moves, pricing: MovePricing, graph) -> tuple[np.ndarray, np.ndarray]:
    """(m,) time [s] and motion energy [J] of planned moves (``MovePlan``, parts in ``graph``'s
    cell units) priced part by part (:func:`~htetran_opt.motion.pricing.parts_price`); the
    moves not priced before are priced in one closed-form call, the others looked up."""
    t, e = np.empty(len(moves)), np.empty(len(moves))
    todo = []
    for k, mv in enumerate(moves):
        got = _PRICED.get(mv)
        if got is not None and got[0] is pricing and got[1] is graph:
            t[k], e[k] = got[2], got[3]
        else:
            todo.append(k)
    if todo:
        tt, ee = parts_prices([moves[k].parts for k in todo], pricing, graph.world)
        for k, a, b in zip(todo, tt.tolist(), ee.tolist(), strict=True):
            t[k], e[k] = a, b
            _PRICED[moves[k]] = (pricing, graph, a, b)
    return t, e


def _searched(pricer, pricing: MovePricing, a: np.ndarray, b: np.ndarray):
    """Pairs among ``a -> b`` that have no direct move: (indices, time, energy) of the move the
    planner makes instead (its lattice search), priced part by part, at most
    :data:`SEARCH_PAIRS` of them (the first, in the order given)."""
    n = pricer.nodes
    direct = pricer.g.direct_costs(n.config[a], n.offset[a], n.config[b], n.offset[b])
    todo = np.flatnonzero(~np.isfinite(direct))[:SEARCH_PAIRS]
    # no direct move is clear (direct_costs): searched at once, all together; an unreachable
    # pair (None) is left to the planned-cost scale
    planned = pricer.plan_searched(zip(a[todo].tolist(), b[todo].tolist(), strict=True))
    found = [k for k, mv in enumerate(planned) if mv is not None]
    t, e = planned_prices([planned[k] for k in found], pricing, pricer.g)
    return todo[np.asarray(found, dtype=np.int64)], t, e


def objective_problem(problem, objective: str, robot, model: EnergyModel, sub, pricer=None,
                      known=None):
    """``problem`` (the region's cost-weight problem, dense or sparse, over the tiles ``sub``)
    with its costs replaced by ``objective``'s; the cost-weight problem itself for
    ``cost-weight``. ``pricer``: the planner's :class:`~htetran_opt.planning.move_costs.
    MovePricer` of the region: near pairs without a direct move are priced as it plans them
    (part by part), other moves scaled by its planned cost over its lower bound; without it
    every move is priced as the direct move.

    ``known`` (dense only): ``(cost, same)``, the objective matrix of the same tiles in other
    configurations and a mask (n,) of the tiles whose configuration is unchanged; moves between
    unchanged tiles keep their known price and only the near moves touching a changed tile are
    planned part by part (pose choice re-prices its configurations this way)."""
    if objective == COST_WEIGHT:
        return problem
    pricing = MovePricing.of(robot)
    if isinstance(problem, solvers.SparseProblem):
        nb = problem.neighbours
        a = np.repeat(np.arange(nb.shape[0]), nb.shape[1])
        b = nb.ravel()
        ok = b >= 0
        cost = np.full(b.shape, np.inf)
        t, e = _prices(pricing, sub, a[ok], b[ok])
        cost[ok] = combine(objective, pricing, t, e)
        if pricer is not None:
            cost[ok] *= _scale(problem.neighbour_cost.ravel()[ok],
                               pricer.lower_bound(a[ok], b[ok]))
            sel, ts, es = _searched(pricer, pricing, a[ok], b[ok])
            cost[np.flatnonzero(ok)[sel]] = combine(objective, pricing, ts, es)

        listed = ListedPairs(nb, cost)

        def pair_cost(src, dst):
            # a listed arc at its listed price (scaled, or priced as planned), any other at
            # its direct closed-form price
            src, dst = np.asarray(src), np.asarray(dst)
            direct = combine(objective, pricing, *_prices(pricing, sub, src, dst))
            return listed.get(src, dst, direct)

        return solvers.SparseProblem(nb, cost.reshape(nb.shape), pair_cost, closed=problem.closed,
                                     start=problem.start, features=problem.features,
                                     name=problem.name)
    n = len(sub)
    src, dst = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
    t, e = (x.reshape(n, n) for x in _prices(pricing, sub, src, dst))
    cost = combine(objective, pricing, t, e)
    if pricer is not None:
        cost *= _scale(problem.cost, pricer.lower_bound(src, dst).reshape(n, n))
        # pairs without a direct move, priced as the planner moves: every pair of a small
        # region (a far move the direct price thinks cheap is the first a time tour takes),
        # the near pairs of a larger one
        kk = min(NEAR, n - 1)
        if n <= ALL_PAIRS_MAX and known is None:
            a, b = src[src != dst], dst[src != dst]
        elif kk > 0:
            near = nearest(sub.xy, kk)
            a = np.repeat(np.arange(n), near.shape[1])
            b = near.ravel()
            if known is not None:  # moves between unchanged tiles keep their known price
                same = np.asarray(known[1], dtype=bool)
                keep = ~(same[a] & same[b])
                a, b = a[keep], b[keep]
        if kk > 0:
            sel, ts, es = _searched(pricer, pricing, a, b)
            cost[a[sel], b[sel]] = combine(objective, pricing, ts, es)
    if known is not None:
        same = np.asarray(known[1], dtype=bool)
        both = same[:, None] & same[None, :]
        cost[both] = np.asarray(known[0], dtype=float)[both]
    np.fill_diagonal(cost, 0.0)
    return solvers.Problem(cost, closed=problem.closed, start=problem.start,
                           features=problem.features, name=problem.name)
