"""Time and energy of rest-to-rest phases in closed form, vectorised.

The time-optimal rest-to-rest profile of one axis under velocity, acceleration and jerk bounds
``(v, a, j)`` is symmetric: jerk up for ``t_j``, hold the acceleration for ``t_a``, jerk down
for ``t_j`` (reaching the peak rate ``w_p``), cruise for ``t_v``, then the mirror image. With
``D`` the distance:

- cruise at ``v``: ``t_j = a / j`` and ``t_a = v / a - t_j`` if ``v j >= a^2``, else
  ``t_j = sqrt(v / j)``, ``t_a = 0``; then ``T1 = 2 t_j + t_a`` and, if ``D >= v T1``,
  ``t_v = D / v - T1``;
- below ``v`` with the acceleration bound reached (``D >= 2 a^3 / j^2``): ``t_j = a / j``,
  ``t_a = (-3 t_j + sqrt(t_j^2 + 4 D / a)) / 2``, ``t_v = 0``;
- otherwise ``t_j = (D / (2 j))^(1/3)``, ``t_a = t_v = 0``.

``T = 4 t_j + 2 t_a + t_v``, the peak acceleration ``a_p = j t_j``, the peak rate
``w_p = a_p (t_j + t_a)``, and the integrals the power model needs (:mod:`trajectories.power`):
``int|w| = D``, ``int max(0, al w) = w_p^2 / 2``, ``int al^2 = 2 a_p^2 (2 t_j / 3 + t_a)``,
``int al sgn(w) = 0``, moving time ``T``.

A phase moving several axes is phase-synchronised (:mod:`trajectories.profile`): it lasts as
long as its slowest axis, and every other axis is that profile scaled by its share of the
displacement, so its peak rate scales by the share and ``int al^2`` by its square. (Where a
scaled copy would break another axis's bounds ruckig falls back to time synchronisation and
these features are an estimate; with the hinges sharing one set of limits, and in the
sequential mode, that does not happen.) ``speed < 1`` (stretched profiles) is not covered.
"""

from __future__ import annotations

import numpy as np

from trajectories.batch import cruise_times, short_times
from trajectories.dofs import HINGES, N_DOF, PSI, Limits, X, Y, wrap_angle
from trajectories.errors import TrajectoryError
from trajectories.power import N_FEATURES
from trajectories.profile import EPS_MOTION


def rest_to_rest(
    distance: np.ndarray | float, v: float, a: float, j: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Duration [s], peak rate and ``int al^2`` of time-optimal rest-to-rest profiles over
    ``|distance|`` (any shape; zero distance gives zeros) under the bounds ``(v, a, j)``."""
    d = np.abs(np.asarray(distance, dtype=float))
    tj_c, ta_c, t1 = cruise_times(v, a, j)
    # cruising profiles (the common case for moves between tiles) in one pass
    duration = d / v + t1
    w_peak = np.full(d.shape, float(v))
    accel2 = np.full(d.shape, 2.0 * (j * tj_c) ** 2 * (2.0 * tj_c / 3.0 + ta_c))
    short = np.flatnonzero(d < v * t1)
    if short.size:
        tj, ta = short_times(d.ravel()[short], a, j)
        a_peak = j * tj
        duration.ravel()[short] = 4.0 * tj + 2.0 * ta
        w_peak.ravel()[short] = a_peak * (tj + ta)
        accel2.ravel()[short] = 2.0 * a_peak**2 * (2.0 * tj / 3.0 + ta)
    return duration, w_peak, accel2


def phase_features(deltas: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Duration (m,) and power-model features (m, k, N_FEATURES) of m phases moving k axes.

    ``deltas`` (m, k): the displacement of each axis (0 where it stays); ``limits`` (k, 3):
    ``(v, a, j)`` per axis. Feature order as :data:`trajectories.power.FEATURES`.
    """
    dl = np.abs(np.asarray(deltas, dtype=float))
    if dl.ndim == 1:
        dl = dl[:, None]
    m, k = dl.shape
    lim = np.asarray(limits, dtype=float).reshape(k, 3)
    times = np.empty((m, k))
    peaks = np.empty((m, k))
    acc2 = np.empty((m, k))
    for i in range(k):
        times[:, i], peaks[:, i], acc2[:, i] = rest_to_rest(dl[:, i], *lim[i])
    lead = np.argmax(times, axis=1)
    rows = np.arange(m)
    duration = times[rows, lead]
    d_lead = dl[rows, lead]
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(d_lead[:, None] > 0.0, dl / d_lead[:, None], 0.0)
    feats = np.zeros((m, k, N_FEATURES))
    feats[:, :, 0] = dl
    feats[:, :, 1] = 0.5 * (share * peaks[rows, lead][:, None]) ** 2
    feats[:, :, 2] = share**2 * acc2[rows, lead][:, None]
    feats[:, :, 4] = np.where(dl > EPS_MOTION, duration[:, None], 0.0)
    return duration, feats


def phase_energy(
    deltas: np.ndarray, limits: np.ndarray, coefficients: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Duration (m,) and motion energy (m,) [J, without idle] of m phases.

    ``coefficients``: (k, N_FEATURES) per axis (the rows of :meth:`Loads.coefficients` of the
    axes' groups) or (m, k, N_FEATURES) per phase.
    """
    duration, feats = phase_features(deltas, limits)
    coef = np.broadcast_to(np.asarray(coefficients, dtype=float), feats.shape)
    return duration, (feats * coef).sum(axis=(1, 2))


def segment_cost(
    q_start: np.ndarray,
    q_goal: np.ndarray,
    limits: Limits,
    coefficients: np.ndarray,
    mode: str = "sequential",
) -> tuple[np.ndarray, np.ndarray]:
    """Duration (m,) [s] and motion energy (m,) [J, without idle] of m rest-to-rest segments
    ``q_start[i] -> q_goal[i]`` ((m, 6) poses; the heading turns the short way), planned as
    :func:`trajectories.build_trajectory` plans them at ``speed=1``.

    ``coefficients``: (5, N_FEATURES) for all segments or (m, 5, N_FEATURES) per segment
    (:meth:`Loads.coefficients` of each segment's loads). ``mode``: ``sequential`` (hinges,
    then the turn, then the straight drive) or ``blended`` (all axes in one phase).
    """
    q0 = np.asarray(q_start, dtype=float).reshape(-1, N_DOF)
    q1 = np.asarray(q_goal, dtype=float).reshape(-1, N_DOF)
    m = q0.shape[0]
    coef = np.broadcast_to(np.asarray(coefficients, dtype=float), (m, 5, N_FEATURES))
    length = np.hypot(q1[:, X] - q0[:, X], q1[:, Y] - q0[:, Y])
    turn = wrap_angle(q1[:, PSI] - q0[:, PSI]) if m else np.zeros(0)
    hinges = q1[:, list(HINGES)] - q0[:, list(HINGES)]
    axes = np.column_stack([length, turn, hinges])
    axes[np.abs(axes) <= EPS_MOTION] = 0.0
    lim = np.array(
        [limits.planar.as_tuple(), limits.heading.as_tuple(), *(h.as_tuple() for h in limits.hinge)]
    )
    if mode == "blended":
        duration, feats = phase_features(axes, lim)
        return duration, (feats * coef).sum(axis=(1, 2))
    if mode != "sequential":
        raise TrajectoryError(f"mode must be sequential or blended, got {mode!r}")
    duration = np.zeros(m)
    energy = np.zeros(m)
    for cols in ((2, 3, 4), (1,), (0,)):  # transformation, orientation, translation
        t, feats = phase_features(axes[:, cols], lim[list(cols)])
        duration += t
        energy += (feats * coef[:, list(cols), :]).sum(axis=(1, 2))
    return duration, energy
