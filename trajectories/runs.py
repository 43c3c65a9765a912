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

from trajectories.batch import plan_phases
from trajectories.dofs import HINGES, PSI, X, Y, wrap_angle
from trajectories.profile import EPS_MOTION

#: Directions closer than this (sine of the angle between them) count as one line.
COLLINEAR_SIN = 1e-9


def straight_runs(poses: np.ndarray, allowed: Sequence[bool] | None) -> list[tuple[int, int]]:
    """(first, last) segment indices of every run of two or more segments driven without
    stopping. ``allowed[k]`` (one per inner waypoint k + 1; None: none) lets the robot pass
    waypoint k + 1 without stopping."""
    n_seg = len(poses) - 1
    if allowed is None or n_seg < 2:
        return []
    d = np.diff(np.asarray(poses, dtype=float), axis=0)
    length = np.hypot(d[:, X], d[:, Y])
    pure = (
        (np.abs(wrap_angle(d[:, PSI])) <= EPS_MOTION)
        & np.all(np.abs(d[:, list(HINGES)]) <= EPS_MOTION, axis=1)
        & (length > EPS_MOTION)
    )
    u, v = d[:-1, :2], d[1:, :2]
    cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    joins = (
        np.asarray(allowed, dtype=bool) & pure[:-1] & pure[1:]
        & (cross <= COLLINEAR_SIN * length[:-1] * length[1:])
        & (u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] > 0.0)
    )
    edge = np.diff(np.concatenate(([0], joins.astype(np.int8), [0])))
    firsts, lasts = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)
    return [(int(k), int(j)) for k, j in zip(firsts, lasts, strict=True)]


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


def _states(pc: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """:func:`_state` of many profiles at once: ``pc`` (n, 5, c) (starts padded with inf),
    ``t`` (n,)."""
    i = np.maximum((pc[:, 0, :] <= t[:, None]).sum(axis=1) - 1, 0)
    col = pc[np.arange(t.size), :, i]
    dt = t - col[:, 0]
    p0, v0, a0, j = col[:, 1], col[:, 2], col[:, 3], col[:, 4]
    return (
        p0 + dt * (v0 + dt * (0.5 * a0 + j * dt / 6.0)),
        v0 + dt * (a0 + 0.5 * j * dt),
        a0 + j * dt,
        j,
    )


def run_pieces(
    poses: np.ndarray, runs: list[tuple[int, int]], planar: tuple[float, float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`pass_time` and :func:`cut` give segment by segment, for every segment of
    every run at once: the run's time-optimal profile (:mod:`trajectories.batch`), cut at the
    instants it passes the inner waypoints (the same bisection, vectorised).

    Returns the segments (K,), their durations (K,), their axis pieces (K, 5, 10) (local to
    the segment and its start on the path) and each one's number of columns (K,).
    """
    k0 = np.array([r[0] for r in runs], dtype=np.int64)
    k1 = np.array([r[1] for r in runs], dtype=np.int64)
    d = poses[k1 + 1, :2] - poses[k0, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    got = plan_phases(length[:, None], np.array([planar]))
    pc = got["pieces"].copy()
    n = got["n_pieces"]
    rows = np.arange(len(runs))
    pc[rows, 1, n] = length  # the hold sits exactly at the run's end
    pc[:, 0, :][np.arange(8)[None, :] > n[:, None]] = np.inf
    end = pc[rows, 0, n]
    # the path position of every waypoint of every run: each run's own cumulative sum
    seg_len = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    count = k1 - k0 + 1  # segments per run
    pos = np.arange(int(count.max()) + 1)
    table = np.zeros((rows.size, pos.size))
    for i in range(1, pos.size):  # sequential sums, exactly as np.cumsum adds them
        live = count >= i
        table[live, i] = table[live, i - 1] + seg_len[k0[live] + i - 1]
    valid = pos[None, :] <= count[:, None]
    mark = table[valid]
    m_run = np.repeat(rows, count + 1)
    first = np.concatenate(([0], np.cumsum(count + 1)))
    run_of_seg = np.repeat(rows, count)
    seg = np.concatenate([np.arange(a, b + 1) for a, b in runs])
    inner = np.ones(mark.size, dtype=bool)
    inner[first[:-1]] = False
    inner[first[1:] - 1] = False
    lo = np.zeros(int(inner.sum()))
    hi = end[m_run[inner]]
    pcs, target = pc[m_run[inner]], mark[inner]
    for _ in range(80):  # as pass_time: bisection to well below a nanosecond
        mid = 0.5 * (lo + hi)
        below = _states(pcs, mid)[0] < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    times = np.empty(mark.size)
    times[inner] = 0.5 * (lo + hi)
    times[first[:-1]] = 0.0
    times[first[1:] - 1] = end
    # segment i of a run: from its waypoint's pass instant to the next one's
    lo_i = np.delete(np.arange(mark.size), first[1:] - 1)
    t0, t1, s0 = times[lo_i], times[lo_i + 1], mark[lo_i]
    seg_pc = pc[run_of_seg]
    p0 = _states(seg_pc, t0)
    p1 = _states(seg_pc, t1)
    starts = seg_pc[:, 0, :]
    within = (starts > t0[:, None]) & (starts < t1[:, None])
    order = np.argsort(~within, axis=1, kind="stable")
    n_in = within.sum(axis=1)
    k = t0.size
    out = np.zeros((k, 5, 10))
    out[:, :, 0] = np.column_stack([np.zeros(k), *p0])
    out[:, :, 1:9] = np.take_along_axis(seg_pc, order[:, None, :], axis=2)
    out[:, 0, 1:9] -= t0[:, None]
    last = np.column_stack([t1 - t0, *p1[:3], np.where(t1 < end[run_of_seg], p1[3], 0.0)])
    ks = np.arange(k)
    out[ks, :, n_in + 1] = last
    out[:, 1, :] -= s0[:, None]
    return seg, t1 - t0, out, n_in + 2
