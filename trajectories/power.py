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

Energy split: a DoF's motion energy goes to its group (x, y: translation; psi: orientation;
hinges: transformation). Idle energy goes to the phase it occurs in; in a blended phase it is
split between the groups in proportion to their motion energy in that phase (equally among the
groups that move when that is zero, and to translation when nothing moves).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trajectories.errors import TrajectoryError
from trajectories.profile import BLENDED, ORIENTATION, TRANSFORMATION, TRANSLATION

# Loads groups, matching trajectories.profile.G_*: planar, heading, h1, h2, h3.
GROUP_NAMES: tuple[str, ...] = ("planar", "heading", "h1", "h2", "h3")
_GROUP_CATEGORY = (0, 2, 1, 1, 1)  # -> translation, transformation, orientation
_CATEGORIES = (TRANSLATION, TRANSFORMATION, ORIENTATION)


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


@dataclass(frozen=True, eq=False)
class EnergyReport:
    """Time and energy of a trajectory. All energies in J include idle energy except the term
    fields; ``translation_J + transformation_J + orientation_J == energy_J``."""

    time_s: float
    energy_J: float
    translation_J: float
    transformation_J: float
    orientation_J: float
    idle_J: float
    rolling_J: float
    inertial_J: float
    copper_J: float
    segment_time_s: np.ndarray
    segment_energy_J: np.ndarray

    @property
    def motion_J(self) -> float:
        return self.rolling_J + self.inertial_J + self.copper_J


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


def energy(
    source: object,
    loads: object,
    model: PowerModel | None = None,
    *,
    rate_hz: float = 100.0,
) -> EnergyReport:
    """Integrate the power model over a :class:`~trajectories.trajectory.Trajectory` (sampled
    per phase at ``rate_hz`` with both phase ends included, trapezoid rule) or over given
    :class:`~trajectories.sample.Samples` (trapezoid between consecutive samples; each interval
    counts for the phase of its left sample; idle energy covers ``t[-1] - t[0]``, which for
    ``Trajectory.sample`` may run up to one sample period past the end).

    ``loads``: one :class:`Loads` for all segments or one per segment.
    """
    from trajectories.sample import Samples, check_rate
    from trajectories.trajectory import Trajectory

    model = PowerModel() if model is None else model
    if isinstance(source, Trajectory):
        return _energy_trajectory(source, loads, model, check_rate(rate_hz))
    if isinstance(source, Samples):
        return _energy_samples(source, loads, model)
    raise TrajectoryError(f"energy() needs a Trajectory or Samples, got {type(source).__name__}")


def _phase_grid(traj: object, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, per-sample phase index and trapezoid weights of a per-phase uniform grid."""
    phases = traj.phases
    dur = np.array([p.duration for p in phases])
    t0 = np.array([p.t_start for p in phases])
    n_int = np.where(dur > 0.0, np.ceil(dur * rate_hz - 1e-9), 0).astype(np.int64)
    moving = np.flatnonzero(n_int > 0)
    counts = n_int[moving] + 1
    ph = np.repeat(moving, counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    k = np.arange(ph.size) - first
    h = dur[ph] / n_int[ph]
    t = t0[ph] + k * h
    w = h.copy()
    ends = (k == 0) | (k == n_int[ph])
    w[ends] *= 0.5
    return t, ph, w


def _aggregate(
    kinds: Sequence[str],
    phase_durations: np.ndarray,
    phase_segment: np.ndarray,
    n_segments: int,
    ph: np.ndarray,
    w: np.ndarray,
    kin: np.ndarray,
    coef: np.ndarray,
    idle_W: float,
    total_time: float,
) -> EnergyReport:
    """``kin`` (m, 5, 3) kinematic terms at quadrature points ``ph`` with weights ``w``;
    ``coef`` (n_segments, 5, 3)."""
    n_ph = len(kinds)
    flat = (kin * w[:, None, None]).reshape(-1, 15)
    integ = np.stack(
        [np.bincount(ph, weights=flat[:, c], minlength=n_ph)[:n_ph] for c in range(15)], axis=1
    ).reshape(n_ph, 5, 3)
    e = integ * coef[phase_segment] if n_ph else np.zeros((0, 5, 3))
    per_ph_group = e.sum(axis=2)
    terms = e.sum(axis=(0, 1))
    cat = np.zeros(3)
    for g in range(5):
        cat[_GROUP_CATEGORY[g]] += per_ph_group[:, g].sum()
    idle_ph = idle_W * phase_durations
    kind_cat = {TRANSLATION: 0, TRANSFORMATION: 1, ORIENTATION: 2}
    for i, kind in enumerate(kinds):
        if idle_ph[i] == 0.0:
            continue
        if kind != BLENDED:
            cat[kind_cat[kind]] += idle_ph[i]
            continue
        share = np.zeros(3)
        for g in range(5):
            share[_GROUP_CATEGORY[g]] += per_ph_group[i, g]
        if share.sum() <= 0.0:
            share = np.array([1.0, 0.0, 0.0])
        cat += idle_ph[i] * share / share.sum()
    seg_e = np.bincount(
        phase_segment, weights=per_ph_group.sum(axis=1) + idle_ph, minlength=n_segments
    )[:n_segments]
    seg_t = np.bincount(phase_segment, weights=phase_durations, minlength=n_segments)[:n_segments]
    return EnergyReport(
        time_s=float(total_time),
        energy_J=float(cat.sum()),
        translation_J=float(cat[0]),
        transformation_J=float(cat[1]),
        orientation_J=float(cat[2]),
        idle_J=float(idle_W * total_time),
        rolling_J=float(terms[0]),
        inertial_J=float(terms[1]),
        copper_J=float(terms[2]),
        segment_time_s=seg_t,
        segment_energy_J=seg_e,
    )


def _coef_table(loads: object, n_segments: int, model: PowerModel) -> np.ndarray:
    if n_segments == 0:
        return np.zeros((1, 5, 3))
    seg_loads = per_segment_loads(loads, n_segments)
    cache: dict[int, np.ndarray] = {}
    rows = []
    for ld in seg_loads:
        key = id(ld)
        if key not in cache:
            cache[key] = ld.coefficients(model)
        rows.append(cache[key])
    return np.stack(rows)


def _energy_trajectory(traj: object, loads: object, model: PowerModel, rate: float):
    n_seg = len(traj.segments)
    coef = _coef_table(loads, n_seg, model)
    t, ph, w = _phase_grid(traj, rate)
    phases = traj.phases
    ph_seg = np.array([p.segment for p in phases], dtype=np.int64)
    if t.size:
        s = traj.evaluate(t)
        kin = group_kinematics(s.qd, s.qdd)
    else:
        kin = np.zeros((0, 5, 3))
    return _aggregate(
        tuple(p.kind for p in phases),
        np.array([p.duration for p in phases]),
        ph_seg,
        n_seg,
        ph,
        w,
        kin,
        coef,
        model.idle_power_W,
        traj.duration,
    )


def _energy_samples(s: object, loads: object, model: PowerModel) -> EnergyReport:
    n = len(s)
    if n == 0:
        raise TrajectoryError("samples are empty")
    if np.any(s.segment < 0) or np.any(s.phase < 0) or not s.phase_kinds:
        raise TrajectoryError("samples lack segment/phase indices; cannot split energy")
    n_seg = int(s.segment.max()) + 1
    n_ph = len(s.phase_kinds)
    if int(s.phase.max()) >= n_ph:
        raise TrajectoryError("samples.phase refers to a phase beyond phase_kinds")
    coef = _coef_table(loads, n_seg, model)
    dt = np.diff(s.t)
    if np.any(dt < 0.0):
        raise TrajectoryError("samples.t must be non-decreasing")
    kin = group_kinematics(s.qd, s.qdd)
    # trapezoid; an interval counts for the phase of its left sample (the segment of a
    # phase is the same for all its samples, so the coefficients stay per segment)
    kin = 0.5 * (kin[:-1] + kin[1:])
    ph = s.phase[:-1]
    ph_dur = np.bincount(ph, weights=dt, minlength=n_ph)[:n_ph]
    ph_seg = np.zeros(n_ph, dtype=np.int64)
    ph_seg[s.phase] = s.segment
    return _aggregate(
        s.phase_kinds, ph_dur, ph_seg, n_seg, ph, dt, kin, coef, model.idle_power_W, s.duration
    )
