"""Degrees of freedom and their kinematic limits.

The robot moves six named DoFs, always in this order: ``x, y`` [m] (base position in the
frame), ``psi`` [rad] (heading), ``h1, h2, h3`` [rad] (hinge angles). Limits come in three
groups: *planar* (applied to the speed along the straight path, so a diagonal move is not
faster than an axis-aligned one), *heading* and *hinge* (one set shared by all three hinges or
one per hinge).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from trajectories.errors import TrajectoryError

DOF_NAMES: tuple[str, ...] = ("x", "y", "psi", "h1", "h2", "h3")
DOF_UNITS: tuple[str, ...] = ("m", "m", "rad", "rad", "rad", "rad")
X, Y, PSI, H1, H2, H3 = range(6)
HINGES: tuple[int, int, int] = (H1, H2, H3)
N_DOF = 6


def _positive(value: object, field: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TrajectoryError(f"{field} must be a number > 0, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise TrajectoryError(f"{field} must be a finite number > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class AxisLimits:
    """Velocity [unit/s], acceleration [unit/s^2] and jerk [unit/s^3] bounds of one axis."""

    velocity: float
    acceleration: float
    jerk: float
    name: str = "axis"

    def __post_init__(self) -> None:
        for f in ("velocity", "acceleration", "jerk"):
            object.__setattr__(self, f, _positive(getattr(self, f), f"limits.{self.name}.{f}"))

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.velocity, self.acceleration, self.jerk)

    @classmethod
    def from_mapping(cls, data: object, name: str) -> AxisLimits:
        if isinstance(data, AxisLimits):
            return cls(data.velocity, data.acceleration, data.jerk, name)
        if not isinstance(data, Mapping):
            raise TrajectoryError(
                f"limits.{name} must be a mapping with velocity, acceleration, jerk; "
                f"got {type(data).__name__}"
            )
        for f in ("velocity", "acceleration", "jerk"):
            if f not in data:
                raise TrajectoryError(f"limits.{name}.{f} is missing")
        return cls(data["velocity"], data["acceleration"], data["jerk"], name)


@dataclass(frozen=True)
class Limits:
    """Kinematic limits of the robot.

    ``planar`` bounds the speed / acceleration / jerk along the straight translation path [m];
    ``heading`` the turn rate of psi [rad]; ``hinge`` is one :class:`AxisLimits` for all three
    hinges or a tuple of three (h1, h2, h3) [rad]. After construction ``hinge`` is always a
    tuple of three.
    """

    planar: AxisLimits
    heading: AxisLimits
    hinge: AxisLimits | tuple[AxisLimits, AxisLimits, AxisLimits]

    def __post_init__(self) -> None:
        object.__setattr__(self, "planar", AxisLimits.from_mapping(self.planar, "planar"))
        object.__setattr__(self, "heading", AxisLimits.from_mapping(self.heading, "heading"))
        h = self.hinge
        if isinstance(h, AxisLimits | Mapping):
            hs = tuple(AxisLimits.from_mapping(h, f"hinge.h{i + 1}") for i in range(3))
        elif isinstance(h, tuple | list) and len(h) == 3:
            hs = tuple(AxisLimits.from_mapping(x, f"hinge.h{i + 1}") for i, x in enumerate(h))
        else:
            raise TrajectoryError("limits.hinge must be one AxisLimits or a tuple of three")
        object.__setattr__(self, "hinge", hs)

    @classmethod
    def default(cls) -> Limits:
        """Plausible limits for a ~4 kg hTetran (see module docs of trajectories)."""
        return cls(
            planar=AxisLimits(0.3, 0.5, 2.0, "planar"),
            heading=AxisLimits(1.0, 2.0, 8.0, "heading"),
            hinge=AxisLimits(1.0, 2.0, 10.0, "hinge"),
        )

    @classmethod
    def from_mapping(cls, data: object) -> Limits:
        """Build from ``{"planar": {...}, "heading": {...}, "hinge": {...} | [{...}] * 3}``."""
        if not isinstance(data, Mapping):
            raise TrajectoryError(f"limits must be a mapping, got {type(data).__name__}")
        for f in ("planar", "heading", "hinge"):
            if f not in data:
                raise TrajectoryError(f"limits.{f} is missing")
        hinge = data["hinge"]
        if isinstance(hinge, list):
            hinge = tuple(hinge)
        return cls(data["planar"], data["heading"], hinge)

    def dof_limits(self) -> np.ndarray:
        """(6, 3) array of (velocity, acceleration, jerk) per DoF; x and y get the planar set."""
        rows = [self.planar, self.planar, self.heading, *self.hinge]  # type: ignore[misc]
        return np.array([r.as_tuple() for r in rows], dtype=float)


def wrap_angle(a):
    """Wrap angles (float or array) into [-pi, pi)."""
    w = (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi
    return float(w) if np.ndim(w) == 0 else w


def as_poses(waypoints: object, field: str = "waypoints") -> np.ndarray:
    """Validate a sequence of 6-D poses into an (n, 6) float array."""
    try:
        arr = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{field} must be an (n, 6) array of numbers") from None
    if arr.ndim == 1 and arr.shape[0] == N_DOF:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != N_DOF:
        raise TrajectoryError(
            f"{field} must have shape (n, 6) for {', '.join(DOF_NAMES)}; got {arr.shape}"
        )
    if arr.shape[0] == 0:
        raise TrajectoryError(f"{field} is empty; need at least one pose")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, d = bad[0]
        raise TrajectoryError(f"{field}[{i}].{DOF_NAMES[d]} is not finite ({arr[i, d]})")
    return arr
