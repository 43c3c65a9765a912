"""Energy and time of a motion, integrated from its samples under a stated power model.

Power model (per load, i.e. per block a DoF moves; speed ``v = lever * |q_dot|`` and tangential
acceleration ``a = lever * q_ddot``)::

    P = mu * m * g * |v|            rolling resistance of the block's wheels
      + max(0, m * a * v)           positive inertial power: motors cannot regenerate
      + k_cu * (m * a)**2           copper loss, proportional to the square of the force
    plus P_idle for the whole duration (computer, lidar, servo holding, drivers).

For the planar DoFs the loads move with the base: ``|v|`` is the planar speed
``hypot(x_dot, y_dot)``, ``m a v`` uses ``x_ddot x_dot + y_ddot y_dot`` and the copper loss
``x_ddot**2 + y_ddot**2`` (lever 1 normally). The heading's loads are the blocks at their
distance from the turning centre; a hinge's loads are the blocks it swings, at their distance
from the hinge. During a blended phase each DoF's terms are evaluated on its own and summed
(cross terms of simultaneous turning and translating are neglected): a stated approximation.

The integration over a trajectory and the energy split are in :mod:`trajectories.energy`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trajectories.errors import TrajectoryError

# Loads groups, matching trajectories.profile.G_*: planar, heading, h1, h2, h3.
GROUP_NAMES: tuple[str, ...] = ("planar", "heading", "h1", "h2", "h3")


@dataclass(frozen=True)
class PowerModel:
    """Parameters of the power model; defaults chosen for a ~4 kg, four-block hTetran.

    - ``rolling_coefficient`` 0.03: rubber castors and drive wheels on hard floor with gearbox
      drag (pure rolling on tile is ~0.01-0.02; gear trains add about as much again).
    - ``gravity`` 9.81 m/s^2.
    - ``idle_power_W`` 5.0 W: a single-board computer, a 2-D lidar and motor drivers idling
      (about 1.0 A at 5 V), the term that dominates at ~0.3 m/s.
    - ``copper_coefficient_W_per_N2`` 0.07 W/N^2: R / (force per ampere)^2 for a small 12 V
      gear motor per block (R ~ 5 ohm, 0.01 N m/A, 30:1 at 70 %, wheel radius 25 mm gives
      ~8.4 N/A); the same figure is used for the hinge servos.
    """

    rolling_coefficient: float = 0.03
    gravity: float = 9.81
    idle_power_W: float = 5.0
    copper_coefficient_W_per_N2: float = 0.07

    def __post_init__(self) -> None:
        for f in ("rolling_coefficient", "gravity", "idle_power_W", "copper_coefficient_W_per_N2"):
            v = getattr(self, f)
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise TrajectoryError(f"power_model.{f} must be a number >= 0") from None
            if not math.isfinite(x) or x < 0.0:
                raise TrajectoryError(f"power_model.{f} must be a finite number >= 0, got {v!r}")
            object.__setattr__(self, f, x)


def _load_pairs(value: object, field: str) -> tuple[tuple[float, float], ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{field} must be (mass_kg, lever_m) pairs") from None
    if arr.size == 0:
        return ()
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise TrajectoryError(f"{field} must be (mass_kg, lever_m) pairs, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise TrajectoryError(f"{field} must hold finite masses and levers >= 0")
    return tuple((float(m), float(r)) for m, r in arr)


@dataclass(frozen=True)
class Loads:
    """What each DoF group moves, as (mass_kg, lever_m) pairs.

    ``planar``: the blocks moving with the base, lever 1 (block speed = planar speed).
    ``heading``: each block at its distance from the turning centre [m].
    ``h1``, ``h2``, ``h3``: the blocks each hinge swings, at their distance from that hinge.
    """

    planar: tuple[tuple[float, float], ...] = ()
    heading: tuple[tuple[float, float], ...] = ()
    h1: tuple[tuple[float, float], ...] = ()
    h2: tuple[tuple[float, float], ...] = ()
    h3: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        for f in GROUP_NAMES:
            object.__setattr__(self, f, _load_pairs(getattr(self, f), f"loads.{f}"))

    @classmethod
    def example(cls) -> Loads:
        """Four 1 kg blocks (2 kg for B2, which carries the battery); levers of a square-ish
        hTetran. For tests and benchmarks only: htetran_opt derives real loads per shape."""
        m = (1.0, 2.0, 1.0, 1.0)
        return cls(
            planar=tuple((mi, 1.0) for mi in m),
            heading=tuple(zip(m, (0.12, 0.07, 0.12, 0.16), strict=True)),
            h1=((m[0], 0.099),),
            h2=((m[2], 0.11), (m[3], 0.25)),
            h3=((m[3], 0.11),),
        )

    def coefficients(self, model: PowerModel) -> np.ndarray:
        """(5, 3) array per group: rolling [N], inertial [kg m^2], copper [W s^4 / unit^2]."""
        out = np.zeros((5, 3))
        for g, f in enumerate(GROUP_NAMES):
            for m, r in getattr(self, f):
                out[g, 0] += model.rolling_coefficient * m * model.gravity * r
                out[g, 1] += m * r * r
                out[g, 2] += model.copper_coefficient_W_per_N2 * (m * r) ** 2
        return out


def per_segment_loads(loads: object, n_segments: int) -> list[Loads]:
    """One :class:`Loads` for every segment, from a single one or a sequence."""
    if loads is None:
        raise TrajectoryError("loads is missing: give a Loads or one Loads per segment")
    if isinstance(loads, Loads):
        return [loads] * n_segments
    if isinstance(loads, Sequence) and not isinstance(loads, str):
        if len(loads) != n_segments:
            raise TrajectoryError(
                f"loads has {len(loads)} entries; need one per segment ({n_segments})"
            )
        for i, x in enumerate(loads):
            if not isinstance(x, Loads):
                raise TrajectoryError(f"loads[{i}] must be a Loads, got {type(x).__name__}")
        return list(loads)
    raise TrajectoryError(f"loads must be a Loads or a sequence of Loads, got {type(loads)}")


def group_kinematics(qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Per sample and group (planar, heading, h1..h3): ``|v|``, ``max(0, a v)``, ``a^2``.

    Multiplied by :meth:`Loads.coefficients` (same (5, 3) layout) this is the power per term.
    """
    n = qd.shape[0]
    out = np.empty((n, 5, 3))
    out[:, 0, 0] = np.hypot(qd[:, 0], qd[:, 1])
    out[:, 0, 1] = qd[:, 0] * qdd[:, 0] + qd[:, 1] * qdd[:, 1]
    out[:, 0, 2] = qdd[:, 0] ** 2 + qdd[:, 1] ** 2
    out[:, 1:, 0] = np.abs(qd[:, 2:])
    out[:, 1:, 1] = qd[:, 2:] * qdd[:, 2:]
    out[:, 1:, 2] = qdd[:, 2:] ** 2
    np.maximum(out[:, :, 1], 0.0, out=out[:, :, 1])
    return out
