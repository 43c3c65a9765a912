"""Time-optimal, jerk-limited rest-to-rest profiles with ruckig.

A segment between two 6-D poses is cut into *phases*. Each phase moves a few internal axes
(the path length ``s`` of the straight translation, the heading, the hinges) and maps them
linearly onto the six DoFs: ``x = x0 + ux * s``, ``y = y0 + uy * s``, ``psi = psi0 + dpsi``,
``h_i = h_i0 + dh_i``. Planning the translation as one 1-D profile along the line is what keeps
the planar speed bound exact on diagonals (ruckig's limits are per axis).

Every realised axis is stored as piecewise-constant-jerk pieces: a ``(5, m)`` array with rows
``start [s, local to the phase], p0, v0, a0, jerk``; the last column is the hold at the goal
(zero rate). ruckig's own ``Profile`` exposes exactly these numbers, so sampling can evaluate
the cubic pieces vectorised instead of calling ``at_time`` once per instant.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization
from ruckig import Trajectory as _RuckigTrajectory

from trajectories.dofs import HINGES, PSI, Limits, X, Y, wrap_angle
from trajectories.errors import TrajectoryError

log = logging.getLogger(__name__)

TRANSFORMATION = "transformation"
ORIENTATION = "orientation"
TRANSLATION = "translation"
BLENDED = "blended"
PHASE_KINDS: tuple[str, ...] = (TRANSFORMATION, ORIENTATION, TRANSLATION, BLENDED)
SEQUENTIAL_ORDER: tuple[str, ...] = (TRANSFORMATION, ORIENTATION, TRANSLATION)

# Displacements below this are "no motion": ruckig is not asked to plan them.
EPS_MOTION = 1e-12

# Internal axis groups, also used by the power model: 0 planar path, 1 heading, 2..4 hinges.
G_PLANAR, G_HEADING, G_H1, G_H2, G_H3 = range(5)


@dataclass(frozen=True, eq=False)
class AxisSpec:
    """One internal axis of a phase: displacement, limits, and how it maps onto DoFs."""

    group: int  # G_PLANAR, G_HEADING or G_H1..G_H3
    delta: float  # >= 0 for the planar path length, signed otherwise
    limits: tuple[float, float, float]  # (v, a, j)
    dofs: tuple[tuple[int, float], ...]  # (dof index, scale) pairs


@dataclass(frozen=True, eq=False)
class PhaseSpec:
    """What one phase must do: move ``axes`` from ``q_from`` to ``q_to`` (6-D, continuous)."""

    kind: str
    q_from: np.ndarray
    q_to: np.ndarray
    axes: tuple[AxisSpec, ...]


def _translation_axis(q0: np.ndarray, q1: np.ndarray, limits: Limits) -> AxisSpec | None:
    dx, dy = q1[X] - q0[X], q1[Y] - q0[Y]
    length = math.hypot(dx, dy)
    if length <= EPS_MOTION:
        return None
    dofs = tuple((d, c / length) for d, c in ((X, dx), (Y, dy)) if c != 0.0)
    return AxisSpec(G_PLANAR, length, limits.planar.as_tuple(), dofs)


def _heading_axis(q0: np.ndarray, q1: np.ndarray, limits: Limits) -> AxisSpec | None:
    d = q1[PSI] - q0[PSI]
    if abs(d) <= EPS_MOTION:
        return None
    return AxisSpec(G_HEADING, d, limits.heading.as_tuple(), ((PSI, 1.0),))


def _hinge_axes(q0: np.ndarray, q1: np.ndarray, limits: Limits) -> list[AxisSpec]:
    out = []
    for i, dof in enumerate(HINGES):
        d = q1[dof] - q0[dof]
        if abs(d) > EPS_MOTION:
            out.append(AxisSpec(G_H1 + i, d, limits.hinge[i].as_tuple(), ((dof, 1.0),)))
    return out


def continuous_goal(q_start: np.ndarray, q_goal: np.ndarray) -> np.ndarray:
    """The goal with its heading moved to ``q_start``'s psi plus the shortest wrapped turn."""
    g = np.array(q_goal, dtype=float)
    g[PSI] = q_start[PSI] + wrap_angle(q_goal[PSI] - q_start[PSI])
    return g


def phase_specs(
    q_start: np.ndarray, q_goal: np.ndarray, limits: Limits, mode: str
) -> list[PhaseSpec]:
    """Phases of a segment. ``q_goal`` must already be continuous (see :func:`continuous_goal`).

    ``sequential`` gives exactly three phases (transformation, orientation, translation; a
    phase with nothing to move has zero duration); ``blended`` gives one.
    """
    q0 = np.asarray(q_start, dtype=float)
    q1 = np.asarray(q_goal, dtype=float)
    if mode == BLENDED:
        axes = [_translation_axis(q0, q1, limits), _heading_axis(q0, q1, limits)]
        axes += _hinge_axes(q0, q1, limits)
        return [PhaseSpec(BLENDED, q0, q1, tuple(a for a in axes if a is not None))]
    # Sequential: shape change at the source, then the turn, then the straight move.
    qa = q0.copy()
    qa[list(HINGES)] = q1[list(HINGES)]
    qb = qa.copy()
    qb[PSI] = q1[PSI]
    specs = [
        PhaseSpec(TRANSFORMATION, q0, qa, tuple(_hinge_axes(q0, qa, limits))),
        PhaseSpec(ORIENTATION, qa, qb, tuple(a for a in [_heading_axis(qa, qb, limits)] if a)),
        PhaseSpec(TRANSLATION, qb, q1, tuple(a for a in [_translation_axis(qb, q1, limits)] if a)),
    ]
    return specs


class RuckigPlanner:
    """Reusable ruckig instances (one per axis count) for rest-to-rest phases."""

    def __init__(self) -> None:
        self._cache: dict[int, tuple[Ruckig, InputParameter, _RuckigTrajectory]] = {}

    def _get(self, k: int) -> tuple[Ruckig, InputParameter, _RuckigTrajectory]:
        if k not in self._cache:
            self._cache[k] = (Ruckig(k), InputParameter(k), _RuckigTrajectory(k))
        return self._cache[k]

    def plan(
        self, spec: PhaseSpec, *, min_duration: float | None = None, where: str = ""
    ) -> tuple[float, list[np.ndarray]]:
        """Plan a phase; returns (duration, per-axis ``(5, m)`` pieces in axis coordinates).

        ``min_duration`` stretches the profile to at least that long (ruckig's
        ``minimum_duration``), keeping it jerk-limited and synchronised.
        """
        k = len(spec.axes)
        if k == 0:
            return 0.0, []
        otg, inp, traj = self._get(k)
        lim = np.array([a.limits for a in spec.axes])
        inp.current_position = [0.0] * k
        inp.target_position = [a.delta for a in spec.axes]
        inp.max_velocity = lim[:, 0].tolist()
        inp.max_acceleration = lim[:, 1].tolist()
        inp.max_jerk = lim[:, 2].tolist()
        inp.minimum_duration = min_duration
        # phase synchronisation: the axes of a phase move along a straight line in their joint
        # space (every axis a scaled copy of the slowest one where the limits allow it), which
        # is what the closed form prices (trajectories.closed_form); time-optimal all the same
        inp.synchronization = Synchronization.Phase
        try:
            res = otg.calculate(inp, traj)
        except RuckigError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "error"
            raise TrajectoryError(f"{where}ruckig failed: {first}") from None
        if res not in (Result.Working, Result.Finished):
            raise TrajectoryError(f"{where}ruckig failed with {res}")
        duration = float(traj.duration)
        if not math.isfinite(duration) or duration < 0.0:
            raise TrajectoryError(f"{where}ruckig returned duration {duration}")
        pieces = [
            _profile_pieces(p, a.delta, where)
            for p, a in zip(traj.profiles[0], spec.axes, strict=True)
        ]
        return duration, pieces


def _profile_pieces(profile: object, delta: float, where: str) -> np.ndarray:
    t = np.asarray(profile.t, dtype=float)
    if profile.brake.duration > 0.0 or profile.accel.duration > 0.0:
        # Rest-to-rest inside the limits never brakes; if it does, the pieces are incomplete.
        raise TrajectoryError(f"{where}ruckig returned a braking pre-profile; unsupported")
    starts = np.concatenate(([0.0], np.cumsum(t)))
    p = np.asarray(profile.p, dtype=float)
    v = np.asarray(profile.v, dtype=float)
    a = np.asarray(profile.a, dtype=float)
    j = np.asarray(profile.j, dtype=float)
    keep = t > 0.0
    out = np.empty((5, int(keep.sum()) + 1))
    out[0, :-1] = starts[:-1][keep]
    out[1, :-1] = p[:-1][keep]
    out[2, :-1] = v[:-1][keep]
    out[3, :-1] = a[:-1][keep]
    out[4, :-1] = j[keep]
    out[:, -1] = (starts[-1], delta, 0.0, 0.0, 0.0)
    return out


def to_dof_pieces(spec: PhaseSpec, axis_pieces: list[np.ndarray]) -> dict[int, np.ndarray]:
    """Map per-axis pieces onto the DoFs they drive; the final hold sits exactly on ``q_to``."""
    out: dict[int, np.ndarray] = {}
    for ax, pc in zip(spec.axes, axis_pieces, strict=True):
        for dof, scale in ax.dofs:
            d = np.empty_like(pc)
            d[0] = pc[0]
            d[1] = spec.q_from[dof] + scale * pc[1]
            d[2:] = scale * pc[2:]
            d[1, -1] = spec.q_to[dof]
            out[dof] = d
    return out
