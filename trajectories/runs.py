"""Straight runs: consecutive pure translations along one line, driven without stopping.

Where two consecutive segments only translate (no shape change, no turn) in the same direction
along one straight line, and the caller allows it at the waypoint between them, the robot need
not stop there: the run from its first to its last waypoint is one time-optimal rest-to-rest
profile along the line (the fastest motion through the collinear waypoints under the planar
limits), and the body sweeps exactly the straight drives the caller checked. The run's profile
is cut at the instants it passes the inner waypoints, so each segment keeps its own phase
(starting and ending at the run's speed there).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trajectories.dofs import HINGES, PSI, X, Y, wrap_angle
from trajectories.profile import EPS_MOTION

#: Directions closer than this (sine of the angle between them) count as one line.
COLLINEAR_SIN = 1e-9


def _pure_translation(q0: np.ndarray, q1: np.ndarray) -> bool:
    if abs(wrap_angle(q1[PSI] - q0[PSI])) > EPS_MOTION:
        return False
    if np.any(np.abs(q1[list(HINGES)] - q0[list(HINGES)]) > EPS_MOTION):
        return False
    return float(np.hypot(q1[X] - q0[X], q1[Y] - q0[Y])) > EPS_MOTION


def straight_runs(poses: np.ndarray, allowed: Sequence[bool] | None) -> list[tuple[int, int]]:
    """(first, last) segment indices of every run of two or more segments driven without
    stopping. ``allowed[k]`` (one per inner waypoint k + 1; None: none) lets the robot pass
    waypoint k + 1 without stopping."""
    n_seg = len(poses) - 1
    if allowed is None or n_seg < 2:
        return []
    pure = [_pure_translation(poses[k], poses[k + 1]) for k in range(n_seg)]
    joins = []
    for k in range(n_seg - 1):
        if not (allowed[k] and pure[k] and pure[k + 1]):
            joins.append(False)
            continue
        u = poses[k + 1, :2] - poses[k, :2]
        v = poses[k + 2, :2] - poses[k + 1, :2]
        nu, nv = float(np.hypot(*u)), float(np.hypot(*v))
        cross = abs(float(u[0] * v[1] - u[1] * v[0]))
        joins.append(cross <= COLLINEAR_SIN * nu * nv and float(u @ v) > 0.0)
    runs, k = [], 0
    while k < n_seg - 1:
        if joins[k]:
            j = k
            while j < n_seg - 1 and joins[j]:
                j += 1
            runs.append((k, j))
            k = j
        else:
            k += 1
    return runs


def _state(pc: np.ndarray, t: float) -> tuple[float, float, float, float]:
    i = max(int(np.searchsorted(pc[0], t, side="right")) - 1, 0)
    dt = t - pc[0, i]
    p0, v0, a0, j = pc[1, i], pc[2, i], pc[3, i], pc[4, i]
    return (
        p0 + dt * (v0 + dt * (0.5 * a0 + j * dt / 6.0)),
        v0 + dt * (a0 + 0.5 * j * dt),
        a0 + j * dt,
        j,
    )


def pass_time(pc: np.ndarray, s: float) -> float:
    """The instant the (monotone) path profile ``pc`` ((5, m) pieces) reaches position ``s``."""
    lo, hi = 0.0, float(pc[0, -1])
    for _ in range(80):  # bisection to well below a nanosecond
        mid = 0.5 * (lo + hi)
        if _state(pc, mid)[0] < s:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def cut(pc: np.ndarray, t0: float, t1: float, s0: float) -> np.ndarray:
    """The pieces of ``pc`` between ``t0`` and ``t1``, local to ``t0`` and to position ``s0``;
    the last column holds the state at ``t1`` (with the jerk there)."""
    inner = [i for i in range(pc.shape[1]) if t0 < pc[0, i] < t1]
    cols = [(0.0, *_state(pc, t0))]
    cols += [(pc[0, i] - t0, *_state(pc, pc[0, i])[:3], pc[4, i]) for i in inner]
    p, v, a, j = _state(pc, t1)
    cols.append((t1 - t0, p, v, a, j if t1 < pc[0, -1] else 0.0))
    out = np.array(cols, dtype=float).T
    out[1] -= s0
    return out
