"""Sampled motion and the vectorised evaluation of piecewise-constant-jerk DoF tracks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trajectories.dofs import N_DOF
from trajectories.errors import TrajectoryError


@dataclass(frozen=True, eq=False)
class Samples:
    """A trajectory sampled at times ``t`` (shape (n,)).

    ``q, qd, qdd`` are (n, 6) arrays in DoF order x, y, psi, h1, h2, h3 [m, rad and their
    rates]; ``jerk`` likewise, or None when read back from a file that does not carry it.
    ``psi`` is continuous (not wrapped) so that it differentiates cleanly. ``segment`` and
    ``phase`` give, per sample, the index of the segment and of the phase (into
    ``phase_kinds``, one kind string per phase of the trajectory) the instant falls in; -1 where
    unknown. ``rate_hz`` is the sample rate where the grid is uniform.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray | None
    segment: np.ndarray
    phase: np.ndarray
    phase_kinds: tuple[str, ...] = ()
    rate_hz: float | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.t)[0] if np.ndim(self.t) == 1 else -1
        if n < 0:
            raise TrajectoryError("samples.t must be a 1-D array")
        for f in ("q", "qd", "qdd", "jerk"):
            arr = getattr(self, f)
            if arr is None and f == "jerk":
                continue
            if np.shape(arr) != (n, N_DOF):
                raise TrajectoryError(f"samples.{f} must have shape ({n}, 6), got {np.shape(arr)}")
        for f in ("segment", "phase"):
            if np.shape(getattr(self, f)) != (n,):
                raise TrajectoryError(f"samples.{f} must have shape ({n},)")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0


def check_rate(rate_hz: object) -> float:
    try:
        r = float(rate_hz)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TrajectoryError(f"rate_hz must be a number > 0, got {rate_hz!r}") from None
    if not math.isfinite(r) or r <= 0.0:
        raise TrajectoryError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
    return r


def uniform_grid(duration: float, rate_hz: float) -> np.ndarray:
    """``k / rate`` for k = 0..ceil(duration * rate): uniform, and the last instant is at or
    after the end, where the robot already rests at the goal."""
    n = int(math.ceil(duration * rate_hz - 1e-9)) if duration > 0 else 0
    return np.arange(n + 1, dtype=float) / rate_hz


@dataclass(frozen=True, eq=False)
class Track:
    """One DoF over the whole trajectory: pieces with global start times (non-decreasing)."""

    start: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        i = np.searchsorted(self.start, t, side="right") - 1
        np.clip(i, 0, None, out=i)
        dt = t - self.start[i]
        j = self.j[i]
        a = self.a[i]
        v = self.v[i]
        acc = a + j * dt
        vel = v + dt * (a + 0.5 * j * dt)
        pos = self.p[i] + dt * (v + dt * (0.5 * a + j * dt / 6.0))
        return pos, vel, acc, j
