"""The power model: what the wheel drives and the hinge servos draw, idle power apart.

Every DoF group moves loads, (mass m_b, lever r_b) pairs: the blocks it carries and their
distance from its axis (planar: lever 1, the blocks move with the base; heading: distance from
the turning centre; a hinge: distance of each swung block from the hinge). For an axis with
rate ``w`` and acceleration ``al`` a block moves at ``v = r_b w``, ``a = r_b al``.

**Wheel drive** (planar and heading groups; every block has its own steered, driven wheel)::

    F_b   = m_b a + mu_r m_b g sgn(v)             traction force: inertia + rolling resistance
                                                  (mu_t in place of mu_r while turning)
    P     = (mu_r m_b g |v| + max(0, m_b a v)) / eta_d      mechanical power, no regeneration
          + k_d F_b^2                             copper loss of the block's motor

**Hinge servos** (h1, h2, h3; one servo per hinge swings its blocks, whose wheels are dragged
round the hinge over the floor)::

    tau   = I al + tau_f sgn(w),   I = sum m_b r_b^2,   tau_f = sum mu_s m_b g r_b
    P     = (tau_f |w| + max(0, I al w)) / eta_s + k_s tau^2 + P_hold   while the hinge moves

**Idle**: ``P_idle`` for the whole duration (compute, lidar, drivers), reported apart.

Per group the energy is linear in five integrals of the axis motion (the *features*)::

    E_g = c_D int|w| + c_K int max(0, al w) + c_A int al^2 + c_X int al sgn(w) + c_T T_move

with the coefficients of :meth:`Loads.coefficients`. For a monotone rest-to-rest profile
``int|w|`` is the displacement, ``int max(0, al w) = w_peak^2 / 2`` and ``int al sgn(w) = 0``,
which is what :mod:`trajectories.closed_form` uses; :mod:`trajectories.energy` integrates the
power of the samples instead (an independent path). During a blended phase each group's terms
are evaluated on their own and summed (cross terms of simultaneous motions are neglected).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from trajectories.errors import TrajectoryError

# Loads groups, matching trajectories.profile.G_*: planar, heading, h1, h2, h3.
GROUP_NAMES: tuple[str, ...] = ("planar", "heading", "h1", "h2", "h3")
DRIVE_GROUPS: tuple[int, ...] = (0, 1)
SERVO_GROUPS: tuple[int, ...] = (2, 3, 4)
#: The feature columns of :meth:`Loads.coefficients` and :func:`group_kinematics`.
FEATURES: tuple[str, ...] = ("distance", "kinetic", "accel2", "accel_sign", "moving_time")
N_FEATURES = len(FEATURES)


@dataclass(frozen=True)
class PowerModel:
    """Parameters of the power model (SI units; see the module docstring for the equations).

    Defaults are generic figures for a ~4 kg robot; the robot description ships values fitted
    to the paper's Table 4 (``htetran_opt/data/robot.toml``, ``benchmarks/bench_calibrate.py``).

    - ``rolling_coefficient`` mu_r: rolling resistance of the driven wheels.
    - ``gravity`` [m/s^2].
    - ``idle_power_W``: drawn the whole time, moving or not.
    - ``copper_coefficient_W_per_N2`` k_d: R / (N per A)^2 of a block's drive motor.
    - ``drive_efficiency`` eta_d in (0, 1]: gears and driver, mechanical power over electrical.
    - ``turn_friction_coefficient`` mu_t: takes mu_r's place in a turn (heading group): the
      wheels scrub while the robot turns in place.
    - ``servo_friction_coefficient`` mu_s: drag of a swung block's wheel over the floor
      (sideways scrub and caster steering; larger than rolling).
    - ``servo_efficiency`` eta_s in (0, 1].
    - ``servo_copper_W_per_Nm2`` k_s: R / (N m per A)^2 of a hinge servo.
    - ``servo_hold_W``: what a servo draws beyond idle while it moves (driver, position loop).
    """

    rolling_coefficient: float = 0.03
    gravity: float = 9.81
    idle_power_W: float = 5.0
    copper_coefficient_W_per_N2: float = 0.07
    drive_efficiency: float = 0.7
    turn_friction_coefficient: float = 0.03
    servo_friction_coefficient: float = 0.3
    servo_efficiency: float = 0.5
    servo_copper_W_per_Nm2: float = 2.0
    servo_hold_W: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool):
                raise TrajectoryError(f"power_model.{f.name} must be a number, got {v!r}")
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise TrajectoryError(f"power_model.{f.name} must be a number >= 0") from None
            if not math.isfinite(x) or x < 0.0:
                raise TrajectoryError(
                    f"power_model.{f.name} must be a finite number >= 0, got {v!r}"
                )
            if f.name.endswith("efficiency") and not 0.0 < x <= 1.0:
                raise TrajectoryError(f"power_model.{f.name} must be in (0, 1], got {v!r}")
            object.__setattr__(self, f.name, x)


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
        """(5, 5) array: per group (planar, heading, h1..h3) the coefficients of the features
        (distance, kinetic, accel2, accel_sign, moving_time); energy = coefficients . features."""
        out = np.zeros((5, N_FEATURES))
        g0 = model.gravity
        for g, f in enumerate(GROUP_NAMES):
            pairs = getattr(self, f)
            if not pairs:
                continue
            m = np.array([p[0] for p in pairs])
            r = np.array([p[1] for p in pairs])
            if g in DRIVE_GROUPS:
                mu = model.rolling_coefficient if g == 0 else model.turn_friction_coefficient
                eta, k = model.drive_efficiency, model.copper_coefficient_W_per_N2
                inertia, rolling = m * r, mu * m * g0  # per motor: N per unit al, N
                out[g] = (
                    float(np.sum(rolling * r)) / eta,
                    float(np.sum(m * r * r)) / eta,
                    k * float(np.sum(inertia**2)),
                    2.0 * k * float(np.sum(inertia * rolling)),
                    k * float(np.sum(rolling**2)),
                )
            else:
                mu, eta, k = model.servo_friction_coefficient, model.servo_efficiency, \
                    model.servo_copper_W_per_Nm2
                inertia = float(np.sum(m * r * r))  # one servo: N m per unit al
                tau_f = float(np.sum(mu * m * g0 * r))
                out[g] = (
                    tau_f / eta,
                    inertia / eta,
                    k * inertia**2,
                    2.0 * k * inertia * tau_f,
                    k * tau_f**2 + (model.servo_hold_W if np.any(m > 0) else 0.0),
                )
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
    """(n, 5, 5): per sample and group (planar, heading, h1..h3) the integrands of the
    features: ``|w|``, ``max(0, al w)``, ``al^2``, ``al sgn(w)``, and 1 where the group moves.

    For the planar group ``w`` is the planar speed ``hypot(x_dot, y_dot)`` and ``al w`` is
    ``x_ddot x_dot + y_ddot y_dot``; ``al^2`` is ``x_ddot^2 + y_ddot^2`` and ``al sgn(w)`` the
    tangential acceleration. Multiplied by :meth:`Loads.coefficients` it is the power.
    """
    n = qd.shape[0]
    out = np.empty((n, 5, N_FEATURES))
    speed = np.hypot(qd[:, 0], qd[:, 1])
    power = qd[:, 0] * qdd[:, 0] + qd[:, 1] * qdd[:, 1]
    out[:, 0, 0] = speed
    out[:, 0, 1] = power
    out[:, 0, 2] = qdd[:, 0] ** 2 + qdd[:, 1] ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, 0, 3] = np.where(speed > 0.0, power / speed, 0.0)
    out[:, 0, 4] = speed > 0.0
    rate = qd[:, 2:]
    out[:, 1:, 0] = np.abs(rate)
    out[:, 1:, 1] = rate * qdd[:, 2:]
    out[:, 1:, 2] = qdd[:, 2:] ** 2
    out[:, 1:, 3] = qdd[:, 2:] * np.sign(rate)
    out[:, 1:, 4] = rate != 0.0
    np.maximum(out[:, :, 1], 0.0, out=out[:, :, 1])
    return out
