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
its planned cost weight exceeds the direct move's (the ``pricer`` of
:mod:`htetran_opt.planning.move_costs`; the ratio is taken relative to the median over the
region's pairs, where most moves are direct), so detours cost time and energy too. The plan is then
driven and reported from the real trajectory.
"""

from __future__ import annotations

import numpy as np

import solvers
from htetran_opt.model.energy import EnergyModel, wrap_angle
from htetran_opt.motion.pricing import MovePricing

COST_WEIGHT = "cost-weight"
#: Objective names; ``weighted:W`` takes a weight W in [0, 1].
NAMES = (COST_WEIGHT, "time", "energy", "weighted:W")
#: A planned move costs at most this many times the direct move's objective value.
MAX_DETOUR_SCALE = 20.0


def weight_of(objective: str) -> float:
    """The time weight W in [0, 1] of a checked objective name: 1 for time, 0 for energy."""
    if objective == "time":
        return 1.0
    if objective == "energy":
        return 0.0
    if objective.startswith("weighted:"):
        return float(objective.split(":", 1)[1])
    raise ValueError(f"objective {objective!r} has no time weight")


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


def _scale(planned: np.ndarray, direct: np.ndarray) -> np.ndarray:
    """Planned over direct cost weight, relative to the typical (median) ratio: most moves
    are direct, and the planner's problem may count its translation in other units (cells)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(direct > 1e-12, planned / direct, np.nan)
    finite = s[np.isfinite(s)]
    typical = float(np.median(finite)) if finite.size else 1.0
    s = np.nan_to_num(s / typical, nan=1.0, posinf=MAX_DETOUR_SCALE)
    return np.clip(s, 1.0, MAX_DETOUR_SCALE)


def objective_problem(problem, objective: str, robot, model: EnergyModel, sub):
    """``problem`` (the region's cost-weight problem, dense or sparse, over the tiles ``sub``)
    with its costs replaced by ``objective``'s; the cost-weight problem itself for
    ``cost-weight``."""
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
        direct_cw = model.terms(sub, a[ok], b[ok]).sum(axis=0)
        cost[ok] = combine(objective, pricing, t, e) * _scale(
            problem.neighbour_cost.ravel()[ok], direct_cw)

        def pair_cost(src, dst):
            return combine(objective, pricing, *_prices(pricing, sub, np.asarray(src),
                                                        np.asarray(dst)))

        return solvers.SparseProblem(nb, cost.reshape(nb.shape), pair_cost, closed=problem.closed,
                                     start=problem.start, features=problem.features,
                                     name=problem.name)
    n = len(sub)
    src, dst = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
    t, e = (x.reshape(n, n) for x in _prices(pricing, sub, src, dst))
    cost = combine(objective, pricing, t, e) * _scale(problem.cost, model.matrix(sub))
    np.fill_diagonal(cost, 0.0)
    return solvers.Problem(cost, closed=problem.closed, start=problem.start,
                           features=problem.features, name=problem.name)
