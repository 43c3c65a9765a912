"""Energy report of a motion: the power model of :mod:`trajectories.power` integrated over a
:class:`~trajectories.trajectory.Trajectory` or its :class:`~trajectories.sample.Samples`.

Energy split: a DoF's motion energy goes to its group (x, y: translation; psi: orientation;
hinges: transformation). Idle energy goes to the phase it occurs in; in a blended phase it is
split between the groups in proportion to their motion energy in that phase (equally among the
groups that move when that is zero, and to translation when nothing moves).

Top of the package's import stack: dofs -> profile, sample -> power -> ocp_shooting -> ocp ->
trajectory -> energy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trajectories.dofs import Y
from trajectories.errors import TrajectoryError
from trajectories.integrals import piece_features
from trajectories.power import (
    DRIVE_GROUPS,
    GROUP_NAMES,
    N_FEATURES,
    SERVO_GROUPS,
    Loads,
    PowerModel,
    group_kinematics,
    per_segment_loads,
)
from trajectories.profile import BLENDED, ORIENTATION, TRANSFORMATION, TRANSLATION
from trajectories.sample import Samples, check_rate
from trajectories.trajectory import PieceTable, Trajectory

# planar, heading, h1..h3 -> translation (0), transformation (1), orientation (2)
_GROUP_CATEGORY = (0, 2, 1, 1, 1)


@dataclass(frozen=True, eq=False)
class EnergyReport:
    """Time and energy of a trajectory [s, J].

    ``translation_J + transformation_J + orientation_J == energy_J`` (idle included in the
    phase it occurs in); ``energy_J == idle_J + motion_J``. The motion energy by physical term:
    ``rolling_J`` (wheel rolling resistance and the swung wheels' drag over the floor),
    ``inertial_J`` (positive mechanical power to accelerate), ``copper_J`` (motor and servo
    copper loss), ``hold_J`` (servos while they move); by actuator: ``drive_J`` (wheels) and
    ``servo_J`` (hinges). Per segment: time, energy and motion energy.
    """

    time_s: float
    energy_J: float
    translation_J: float
    transformation_J: float
    orientation_J: float
    idle_J: float
    rolling_J: float
    inertial_J: float
    copper_J: float
    hold_J: float
    drive_J: float
    servo_J: float
    segment_time_s: np.ndarray
    segment_energy_J: np.ndarray
    segment_motion_J: np.ndarray

    @property
    def motion_J(self) -> float:
        """Energy without idle [J]."""
        return self.rolling_J + self.inertial_J + self.copper_J + self.hold_J


def energy(
    source: Trajectory | Samples,
    loads: Loads | Sequence[Loads],
    model: PowerModel | None = None,
    *,
    rate_hz: float | None = 100.0,
) -> EnergyReport:
    """Integrate the power model over a :class:`~trajectories.trajectory.Trajectory` (sampled
    per phase at ``rate_hz`` with both phase ends included, trapezoid rule; the time-bound
    terms from the phase durations; ``rate_hz=None``: exactly, piece by piece in closed form,
    :mod:`trajectories.integrals`) or over given :class:`~trajectories.sample.Samples`
    (trapezoid between consecutive samples; each interval counts for the phase of its left
    sample; idle energy covers ``t[-1] - t[0]``, which for ``Trajectory.sample`` may run up to
    one sample period past the end).

    ``loads``: one :class:`Loads` for all segments or one per segment.
    """
    model = PowerModel() if model is None else model
    if isinstance(source, Trajectory):
        return _energy_trajectory(source, loads, model,
                                  None if rate_hz is None else check_rate(rate_hz))
    if isinstance(source, Samples):
        return _energy_samples(source, loads, model)
    raise TrajectoryError(f"energy() needs a Trajectory or Samples, got {type(source).__name__}")


def _phase_grid(traj: Trajectory, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    integ: np.ndarray,
    coef: np.ndarray,
    hold_W: np.ndarray,
    idle_W: float,
    total_time: float,
) -> EnergyReport:
    """``integ`` (n_phases, 5, N_FEATURES): the feature integrals per phase and group;
    ``coef`` (n_segments, 5, N_FEATURES); ``hold_W`` (n_segments, 5) the hold power per group."""
    n_ph = len(kinds)
    if n_ph:
        e = integ * coef[phase_segment]
        hold = integ[:, :, 4] * hold_W[phase_segment]
    else:
        e, hold = np.zeros((0, 5, N_FEATURES)), np.zeros((0, 5))
    per_ph_group = e.sum(axis=2)
    terms = e.sum(axis=(0, 1))
    cat = np.zeros(3)
    for g in range(5):
        cat[_GROUP_CATEGORY[g]] += per_ph_group[:, g].sum()
    idle_ph = idle_W * phase_durations
    where, amount = _idle_shares(kinds, idle_ph, per_ph_group)
    np.add.at(cat, where, amount)  # in phase order, one after the other
    motion_ph = per_ph_group.sum(axis=1)
    seg_m = np.bincount(phase_segment, weights=motion_ph, minlength=n_segments)[:n_segments]
    seg_e = seg_m + np.bincount(phase_segment, weights=idle_ph, minlength=n_segments)[:n_segments]
    seg_t = np.bincount(phase_segment, weights=phase_durations, minlength=n_segments)[:n_segments]
    hold_J = float(hold.sum())
    return EnergyReport(
        time_s=float(total_time),
        energy_J=float(cat.sum()),
        translation_J=float(cat[0]),
        transformation_J=float(cat[1]),
        orientation_J=float(cat[2]),
        idle_J=float(idle_W * total_time),
        rolling_J=float(terms[0]),
        inertial_J=float(terms[1]),
        copper_J=float(terms[2] + terms[3] + terms[4]) - hold_J,
        hold_J=hold_J,
        drive_J=float(per_ph_group[:, list(DRIVE_GROUPS)].sum()),
        servo_J=float(per_ph_group[:, list(SERVO_GROUPS)].sum()),
        segment_time_s=seg_t,
        segment_energy_J=seg_e,
        segment_motion_J=seg_m,
    )


# a phase's kind -> the category its idle energy goes to (a blended phase's: split)
_KIND_CATEGORY = {TRANSLATION: 0, TRANSFORMATION: 1, ORIENTATION: 2, BLENDED: 3}


def _idle_shares(
    kinds: Sequence[str], idle_ph: np.ndarray, per_ph_group: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The idle energy of the phases as (category, amount) pairs in phase order: a
    sequential phase's to its kind's category, a blended phase's split over the three in
    proportion to their motion energy there (all to translation when that is zero)."""
    code = np.array([_KIND_CATEGORY[k] for k in kinds], dtype=np.int64)
    live = np.flatnonzero(idle_ph != 0.0)
    code, idle = code[live], idle_ph[live]
    blend = code == _KIND_CATEGORY[BLENDED]
    # a blended phase's shares summed as a loop over the groups adds them (from zero)
    pg = per_ph_group[live[blend]]
    share = np.column_stack([0.0 + pg[:, 0], ((0.0 + pg[:, 2]) + pg[:, 3]) + pg[:, 4],
                             0.0 + pg[:, 1]])
    total = (share[:, 0] + share[:, 1]) + share[:, 2]
    none = total <= 0.0
    share[none] = (1.0, 0.0, 0.0)
    total[none] = 1.0
    # one pair per sequential phase, three (categories 0, 1, 2) per blended one
    width = np.where(blend, 3, 1)
    where = np.repeat(code, width)
    amount = np.repeat(idle, width)
    at = np.flatnonzero(np.repeat(blend, width))
    where[at] = np.tile(np.arange(3), int(blend.sum()))
    amount[at] = (idle[blend][:, None] * share / total[:, None]).ravel()
    return where, amount


def _coef_table(
    loads: Loads | Sequence[Loads], n_segments: int, model: PowerModel
) -> tuple[np.ndarray, np.ndarray]:
    """Per segment the (5, N_FEATURES) coefficients and the (5,) servo hold power."""
    if n_segments == 0:
        return np.zeros((1, 5, N_FEATURES)), np.zeros((1, 5))
    seg_loads = per_segment_loads(loads, n_segments)
    distinct = {id(ld): ld for ld in seg_loads}  # the segments share a few Loads objects
    slot = {key: i for i, key in enumerate(distinct)}
    which = [slot[id(ld)] for ld in seg_loads]
    rows = np.stack([ld.coefficients(model) for ld in distinct.values()])
    holds = np.array([
        [model.servo_hold_W if g in SERVO_GROUPS and getattr(ld, f) else 0.0
         for g, f in enumerate(GROUP_NAMES)]
        for ld in distinct.values()
    ])
    return rows[which], holds[which]


def _moving_groups(table: PieceTable) -> np.ndarray:
    """(n_phases, 5) 1 for each group a phase moves (DoFs x, y -> planar, psi -> heading,
    h_i -> h_i)."""
    out = np.zeros((len(table.kinds), 5))
    out[table.entry_phase, np.maximum(table.entry_dof - 1, 0)] = 1.0
    return out


def _integrate_phases(ph: np.ndarray, w: np.ndarray, kin: np.ndarray, n_ph: int) -> np.ndarray:
    flat = (kin * w[:, None, None]).reshape(kin.shape[0], 5 * N_FEATURES)
    cols = flat.shape[1]
    integ = np.stack(
        [np.bincount(ph, weights=flat[:, c], minlength=n_ph)[:n_ph] for c in range(cols)], axis=1
    )
    return integ.reshape(n_ph, 5, N_FEATURES)


_CHUNK = 50_000  # samples evaluated at once by the energy integration


def _sampled_integrals(traj: Trajectory, rate: float) -> np.ndarray:
    """(n_phases, 5, N_FEATURES) feature integrals on the per-phase sample grid."""
    t, ph, w = _phase_grid(traj, rate)
    n_ph = len(traj.phases)
    # in chunks of samples: the kinematics of a whole long trajectory at once took ~2 kB a
    # sample (13 GB for a slow 32-tile tour); the integrals are sums over samples
    integ = np.zeros((n_ph, 5, N_FEATURES))
    for lo in range(0, t.size, _CHUNK):
        s = traj.evaluate(t[lo:lo + _CHUNK])
        kin = group_kinematics(s.qd, s.qdd)
        integ += _integrate_phases(ph[lo:lo + _CHUNK], w[lo:lo + _CHUNK], kin, n_ph)
    return integ


def _exact_integrals(table: PieceTable) -> np.ndarray:
    """(n_phases, 5, N_FEATURES) feature integrals piece by piece in closed form. The planar
    group moves along the phase's straight line: its rate is the path rate, x's and y's
    pieces (which share their instants) projected on the line's direction."""
    n_ph = len(table.kinds)
    if not table.entry_phase.size:
        return np.zeros((n_ph, 5, N_FEATURES))
    ph_of, dof_of = table.entry_phase, table.entry_dof
    count, big = table.entry_count, table.pieces
    first = np.concatenate(([0], np.cumsum(count)[:-1]))
    entry = np.repeat(np.arange(count.size), count)
    col = np.arange(big.shape[1])
    # x and y: scaled by the line's direction and folded onto the phase's first of the two
    planar = dof_of <= Y
    scale = np.ones(count.size)
    target = col.copy()
    if planar.any():
        d = table.planar_delta[ph_of[planar]]
        scale[planar] = d[np.arange(d.shape[0]), dof_of[planar]] / np.hypot(d[:, 0], d[:, 1])
        lead = np.flatnonzero(planar)
        # y after x of the same phase folds onto x's columns
        fold = lead[1:][ph_of[lead[1:]] == ph_of[lead[:-1]]]
        host = np.zeros(count.size, dtype=np.int64)
        host[fold] = fold - 1
        folded = np.zeros(count.size, dtype=bool)
        folded[fold] = True
        moved = folded[entry]
        target[moved] = col[moved] - first[entry[moved]] + first[host[entry[moved]]]
    w = scale[entry]
    v = np.bincount(target, weights=w * big[2], minlength=col.size)
    acc = np.bincount(target, weights=w * big[3], minlength=col.size)
    jerk = np.bincount(target, weights=w * big[4], minlength=col.size)
    # the pieces that carry a group: every column but an entry's last (its end state) and
    # but the columns folded away
    last = first + count - 1
    keep = np.ones(col.size, dtype=bool)
    keep[last] = False
    keep &= target == col
    idx = np.flatnonzero(keep)
    h = big[0, idx + 1] - big[0, idx]
    feats = piece_features(v[idx], acc[idx], jerk[idx], h)
    group = np.where(dof_of <= Y, 0, dof_of - 1)[entry[idx]]
    # the four features of every (phase, group) summed piece by piece, in one pass
    slot = (ph_of[entry[idx]] * 5 + group)[:, None] * N_FEATURES + np.arange(4)
    integ = np.bincount(slot.ravel(), weights=feats[:, :4].ravel(),
                        minlength=n_ph * 5 * N_FEATURES)
    return integ.reshape(n_ph, 5, N_FEATURES)


def _energy_trajectory(
    traj: Trajectory, loads: Loads | Sequence[Loads], model: PowerModel, rate: float | None
) -> EnergyReport:
    n_seg = len(traj.segments)
    coef, hold = _coef_table(loads, n_seg, model)
    table = traj._piece_table
    durations = table.duration
    if rate is None:
        integ = _exact_integrals(table)
    else:
        integ = _sampled_integrals(traj, rate)
    # the time a group moves comes from the phases themselves: a sampled indicator would miss
    # half a sample period at each end
    if table.kinds:
        integ[:, :, 4] = _moving_groups(table) * durations[:, None]
    return _aggregate(
        table.kinds,
        durations,
        table.segment,
        n_seg,
        integ,
        coef,
        hold,
        model.idle_power_W,
        traj.duration,
    )


def _energy_samples(s: Samples, loads: Loads | Sequence[Loads], model: PowerModel) -> EnergyReport:
    n = len(s)
    if n == 0:
        raise TrajectoryError("samples are empty")
    if np.any(s.segment < 0) or np.any(s.phase < 0) or not s.phase_kinds:
        raise TrajectoryError("samples lack segment/phase indices; cannot split energy")
    n_seg = int(s.segment.max()) + 1
    n_ph = len(s.phase_kinds)
    if int(s.phase.max()) >= n_ph:
        raise TrajectoryError("samples.phase refers to a phase beyond phase_kinds")
    coef, hold = _coef_table(loads, n_seg, model)
    dt = np.diff(s.t)
    if np.any(dt < 0.0):
        raise TrajectoryError("samples.t must be non-decreasing")
    kin = group_kinematics(s.qd, s.qdd)
    # trapezoid; an interval counts for the phase of its left sample (the segment of a
    # phase is the same for all its samples, so the coefficients stay per segment). A group
    # moves during an interval when it moves at either end.
    mid = 0.5 * (kin[:-1] + kin[1:])
    mid[:, :, 4] = np.maximum(kin[:-1, :, 4], kin[1:, :, 4])
    ph = s.phase[:-1]
    ph_dur = np.bincount(ph, weights=dt, minlength=n_ph)[:n_ph]
    ph_seg = np.zeros(n_ph, dtype=np.int64)
    ph_seg[s.phase] = s.segment
    integ = _integrate_phases(ph, dt, mid, n_ph)
    return _aggregate(
        s.phase_kinds, ph_dur, ph_seg, n_seg, integ, coef, hold, model.idle_power_W, s.duration
    )
