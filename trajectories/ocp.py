"""Optimal control of a segment: minimum time, or minimum energy at a fixed duration or under
a duration budget, of a rest-to-rest segment between two poses; its time-energy trade-off
curve; and the minimum-energy realisation ``build_trajectory(method="ocp")`` uses.

The problem itself (casadi multiple shooting, IPOPT) is
:func:`trajectories.ocp_shooting.solve_specs`; :class:`OcpResult`, :func:`solve_specs` and
``DEFAULT_NODES`` are re-exported here.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from trajectories.dofs import Limits, as_poses
from trajectories.errors import TrajectoryError
from trajectories.ocp_shooting import DEFAULT_NODES, OcpResult, solve_specs
from trajectories.power import Loads, PowerModel
from trajectories.profile import (
    PhaseSpec,
    RuckigPlanner,
    continuous_goal,
    phase_specs,
    to_dof_pieces,
)

log = logging.getLogger(__name__)

__all__ = [
    "DEFAULT_NODES",
    "OcpResult",
    "TradeoffCurve",
    "realise_segment_ocp",
    "solve_segment",
    "solve_specs",
    "tradeoff_curve",
]


@dataclass(frozen=True, eq=False)
class TradeoffCurve:
    """Time-energy points of one segment: minimum energy at each fixed duration [s, J]."""

    durations_s: np.ndarray
    energies_J: np.ndarray
    motion_J: np.ndarray
    ruckig_min_duration_s: float
    ocp_min_duration_s: float


def _segment_specs(
    q_start: object, q_goal: object, limits: Limits | None, mode: str
) -> list[PhaseSpec]:
    q = as_poses([q_start, q_goal], "q_start/q_goal")
    lim = Limits.default() if limits is None else limits
    if mode not in ("sequential", "blended"):
        raise TrajectoryError(f"mode must be sequential or blended, got {mode!r}")
    return phase_specs(q[0], continuous_goal(q[0], q[1]), lim, mode)


def solve_segment(
    q_start: object,
    q_goal: object,
    limits: Limits | None = None,
    *,
    mode: str = "sequential",
    objective: str = "time",
    duration: float | None = None,
    budget: float | None = None,
    loads: Loads | None = None,
    power_model: PowerModel | None = None,
    nodes: int = DEFAULT_NODES,
) -> OcpResult:
    """Minimum time, or minimum energy at a fixed ``duration`` / under a ``budget`` [s], of the
    rest-to-rest segment ``q_start -> q_goal`` (6-D poses; heading the short way)."""
    specs = _segment_specs(q_start, q_goal, limits, mode)
    model = PowerModel() if power_model is None else power_model
    coef = loads.coefficients(model) if loads is not None else None
    if objective == "energy" and loads is None:
        raise TrajectoryError("loads is missing: the energy objective needs the loads")
    return solve_specs(
        specs,
        objective=objective,
        duration=duration,
        budget=budget,
        coef=coef,
        idle_W=model.idle_power_W,
        nodes=nodes,
    )


def tradeoff_curve(
    q_start: object,
    q_goal: object,
    loads: Loads,
    limits: Limits | None = None,
    *,
    power_model: PowerModel | None = None,
    mode: str = "sequential",
    factors: tuple[float, ...] = (1.0, 1.1, 1.25, 1.5, 2.0, 3.0),
    nodes: int = DEFAULT_NODES,
) -> TradeoffCurve:
    """Minimum energy at ``T = factor * T_min`` for each factor (T_min: casadi's minimum time
    on the same grid, so factor 1 is feasible): the segment's time-energy trade-off."""
    specs = _segment_specs(q_start, q_goal, limits, mode)
    model = PowerModel() if power_model is None else power_model
    coef = loads.coefficients(model)
    planner = RuckigPlanner()
    tmin = solve_specs(specs, objective="time", coef=coef, nodes=nodes, planner=planner)
    fs = np.asarray(factors, dtype=float)
    if fs.size == 0 or np.any(~np.isfinite(fs)) or np.any(fs < 1.0):
        raise TrajectoryError("factors must be finite numbers >= 1")
    durs, es, ms = [], [], []
    for f in fs:
        if tmin.duration == 0.0:
            durs.append(0.0)
            es.append(0.0)
            ms.append(0.0)
            continue
        T = float(f * tmin.duration)
        r = solve_specs(
            specs,
            objective="energy",
            duration=T,
            coef=coef,
            idle_W=model.idle_power_W,
            nodes=nodes,
            planner=planner,
        )
        durs.append(r.duration)
        es.append(r.energy_J)
        ms.append(r.energy_J - model.idle_power_W * r.duration)
    return TradeoffCurve(
        np.array(durs), np.array(es), np.array(ms), tmin.ruckig_duration, tmin.duration
    )


def realise_segment_ocp(
    specs: list[PhaseSpec],
    planner: RuckigPlanner,
    loads: Loads,
    model: PowerModel,
    speed: float,
    nodes: int,
    k: int,
) -> list[tuple[float, float, dict[int, np.ndarray], str]]:
    """Minimum-energy realisation of one segment under the budget ``T_min / speed`` (at least
    1 % above T_min, so the grid's slightly longer minimum time stays feasible)."""
    where = f"segment {k}: "
    tmin = [planner.plan(s, where=where)[0] for s in specs]
    t_r = float(sum(tmin))
    out = []
    if t_r == 0.0:
        return [(0.0, 0.0, {}, "ocp") for _ in specs]
    budget = max(t_r / speed, 1.01 * t_r)
    res = solve_specs(
        specs,
        objective="energy",
        budget=budget,
        coef=loads.coefficients(model),
        idle_W=model.idle_power_W,
        nodes=nodes,
        planner=planner,
        where=where,
    )
    for spec, tm, dur, pcs in zip(specs, tmin, res.stage_durations, res.stage_pieces, strict=True):
        out.append((dur, tm, to_dof_pieces(spec, list(pcs)) if pcs else {}, "ocp"))
    log.debug(
        "segment %d: ocp %.3f s (budget %.3f s), %d iterations",
        k,
        res.duration,
        budget,
        res.iterations,
    )
    return out
