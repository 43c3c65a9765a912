"""Chains of segments: build, evaluate and sample a whole timed trajectory."""

from __future__ import annotations

import gc
import itertools
import logging
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from trajectories.batch import SEQ_ROWS, chain_phases, continuous_headings
from trajectories.dofs import N_DOF, PSI, Limits, Y, as_poses
from trajectories.errors import TrajectoryError
from trajectories.ocp import realise_segment_ocp
from trajectories.power import Loads, PowerModel, per_segment_loads
from trajectories.profile import (
    BLENDED,
    EPS_MOTION,
    SEQUENTIAL_ORDER,
    PhaseSpec,
    RuckigPlanner,
    continuous_goal,
    phase_specs,
    to_dof_pieces,
)
from trajectories.runs import cut, pass_time, run_pieces, straight_runs
from trajectories.sample import Samples, Track, check_rate, uniform_grid

log = logging.getLogger(__name__)

SEQUENTIAL = "sequential"
MODES = (SEQUENTIAL, BLENDED)
METHODS = ("ruckig", "ocp")


@dataclass(frozen=True, eq=False)
class Phase:
    """One phase of a segment.

    ``kind`` is "transformation", "orientation", "translation" or "blended"; ``t_start`` is
    global [s]; ``pieces`` maps each DoF the phase moves to its ``(5, m)`` piece array (rows:
    start local to the phase, p0, v0, a0, jerk; last column the hold at the goal).
    ``min_duration`` is the phase's time-optimal duration; ``duration`` what was realised.
    """

    kind: str
    segment: int
    t_start: float
    duration: float
    min_duration: float
    q_from: np.ndarray
    q_to: np.ndarray
    pieces: dict[int, np.ndarray] = field(repr=False)
    method: str = "ruckig"

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration

    @property
    def dofs(self) -> tuple[int, ...]:
        return tuple(sorted(self.pieces))


@dataclass(frozen=True, eq=False)
class Segment:
    """Motion between two consecutive waypoints.

    ``q_start`` / ``q_goal`` are the planned poses (6,), with a continuous heading: the goal's
    psi is the start's plus the shortest wrapped turn, so it may differ from the waypoint's psi
    by a multiple of 2*pi. ``mode`` is the mode used; ``requested_mode`` the one asked for;
    ``fallback_reason`` says why a requested blend was planned sequentially (else None).
    """

    index: int
    q_start: np.ndarray
    q_goal: np.ndarray
    mode: str
    requested_mode: str
    fallback_reason: str | None
    t_start: float
    duration: float
    min_duration: float
    phases: tuple[Phase, ...]

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration


@dataclass(frozen=True, eq=False)
class PieceTable:
    """A trajectory's phases and their DoF pieces as flat arrays, what the energy integration
    reads (``Trajectory._piece_table``): per phase its ``segment``, ``duration``, ``kinds``
    and ``planar_delta`` ((n, 2) ``q_to - q_from`` in x and y); per entry (each DoF a phase
    moves, in phase order and by DoF within a phase) ``entry_phase``, ``entry_dof`` and
    ``entry_count``, the columns of its ``(5, m)`` piece array; ``pieces`` (5, sum of the
    counts) those arrays side by side."""

    segment: np.ndarray
    duration: np.ndarray
    kinds: tuple[str, ...]
    planar_delta: np.ndarray
    entry_phase: np.ndarray
    entry_dof: np.ndarray
    entry_count: np.ndarray
    pieces: np.ndarray

    @classmethod
    def of(cls, phases: Sequence[Phase]) -> PieceTable:
        """The table of ``phases`` (any trajectory's; the batch planner fills its own)."""
        entries = [(i, d, pc) for i, p in enumerate(phases) for d, pc in p.pieces.items()]
        e_ph = np.array([e[0] for e in entries], dtype=np.int64)
        e_dof = np.array([e[1] for e in entries], dtype=np.int64)
        delta = np.zeros((len(phases), 2))
        planar = np.unique(e_ph[e_dof <= Y])
        if planar.size:
            delta[planar] = [(phases[i].q_to - phases[i].q_from)[:2] for i in planar.tolist()]
        return cls(
            segment=np.array([p.segment for p in phases], dtype=np.int64),
            duration=np.array([p.duration for p in phases], dtype=float),
            kinds=tuple(p.kind for p in phases),
            planar_delta=delta,
            entry_phase=e_ph,
            entry_dof=e_dof,
            entry_count=np.array([e[2].shape[1] for e in entries], dtype=np.int64),
            pieces=np.concatenate([e[2] for e in entries], axis=1) if entries
            else np.zeros((5, 0)),
        )


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A timed chain of rest-to-rest segments starting at ``q0`` at t = 0."""

    q0: np.ndarray
    segments: tuple[Segment, ...]
    limits: Limits
    speed: float = 1.0
    method: str = "ruckig"
    #: (first, last) segments of each straight run driven without stopping (``pass_through``)
    runs: tuple[tuple[int, int], ...] = ()

    @property
    def duration(self) -> float:
        return self.segments[-1].t_end if self.segments else 0.0

    @cached_property
    def phases(self) -> tuple[Phase, ...]:
        return tuple(p for s in self.segments for p in s.phases)

    @cached_property
    def _piece_table(self) -> PieceTable:
        """Every phase's pieces as flat arrays (:class:`PieceTable`)."""
        return PieceTable.of(self.phases)

    @cached_property
    def _tracks(self) -> tuple[Track, ...]:
        cols: list[list[np.ndarray]] = [[] for _ in range(N_DOF)]
        for d in range(N_DOF):
            cols[d].append(np.array([[0.0], [self.q0[d]], [0.0], [0.0], [0.0]]))
        for ph in self.phases:
            for d, pc in ph.pieces.items():
                g = pc.copy()
                g[0] += ph.t_start
                cols[d].append(g)
        tracks = []
        for d in range(N_DOF):
            m = np.concatenate(cols[d], axis=1)
            tracks.append(Track(*(np.ascontiguousarray(r) for r in m)))
        return tuple(tracks)

    @cached_property
    def _phase_index(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        starts = np.array([p.t_start for p in self.phases], dtype=float)
        seg = np.array([p.segment for p in self.phases], dtype=np.int64)
        kinds = tuple(p.kind for p in self.phases)
        return starts, seg, kinds

    def evaluate(self, t: object) -> Samples:
        """State at arbitrary times ``t`` [s] (vectorised); before 0 / after the end it rests."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if tt.ndim != 1 or not np.all(np.isfinite(tt)):
            raise TrajectoryError("t must be a 1-D array of finite times")
        n = tt.shape[0]
        q = np.empty((n, N_DOF))
        qd = np.empty((n, N_DOF))
        qdd = np.empty((n, N_DOF))
        jerk = np.empty((n, N_DOF))
        for d, tr in enumerate(self._tracks):
            q[:, d], qd[:, d], qdd[:, d], jerk[:, d] = tr.evaluate(tt)
        starts, seg, kinds = self._phase_index
        if starts.size:
            ph = np.searchsorted(starts, tt, side="right") - 1
            np.clip(ph, 0, None, out=ph)
            sg = seg[ph]
        else:
            ph = np.full(n, -1, dtype=np.int64)
            sg = ph.copy()
        return Samples(tt, q, qd, qdd, jerk, sg, ph, kinds)

    def sample(self, rate_hz: float = 100.0) -> Samples:
        """Uniform samples ``k / rate_hz`` from 0 until the first instant at or after the end."""
        r = check_rate(rate_hz)
        s = self.evaluate(uniform_grid(self.duration, r))
        return Samples(s.t, s.q, s.qd, s.qdd, s.jerk, s.segment, s.phase, s.phase_kinds, r)


def _check_mode(mode: object) -> str:
    if mode not in MODES:
        raise TrajectoryError(f"mode must be one of {', '.join(MODES)}; got {mode!r}")
    return str(mode)


def _check_speed(speed: object) -> float:
    try:
        s = float(speed)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TrajectoryError(f"speed must be a number in (0, 1], got {speed!r}") from None
    if not (math.isfinite(s) and 0.0 < s <= 1.0):
        raise TrajectoryError(f"speed must be in (0, 1], got {speed!r}")
    return s


def build_trajectory(
    waypoints: object,
    limits: Limits | None = None,
    *,
    mode: str = SEQUENTIAL,
    blend_allowed: Sequence[bool] | None = None,
    speed: float = 1.0,
    method: str = "ruckig",
    loads: Loads | Sequence[Loads] | None = None,
    power_model: PowerModel | None = None,
    ocp_nodes: int = 50,
    pass_through: Sequence[bool] | None = None,
    batch: bool = True,
) -> Trajectory:
    """Plan rest-to-rest segments through ``waypoints`` ((n, 6) poses: x, y, psi, h1, h2, h3).

    See the package docstring for the meaning of every argument.
    """
    poses = as_poses(waypoints)
    lim = Limits.default() if limits is None else limits
    if not isinstance(lim, Limits):
        lim = Limits.from_mapping(lim)
    mode = _check_mode(mode)
    speed = _check_speed(speed)
    if method not in METHODS:
        raise TrajectoryError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    n_seg = poses.shape[0] - 1
    if blend_allowed is not None:
        allowed = list(blend_allowed)
        if len(allowed) != n_seg:
            raise TrajectoryError(
                f"blend_allowed has {len(allowed)} entries; need one per segment ({n_seg})"
            )
    else:
        allowed = [True] * n_seg
    seg_loads: list[Loads] = []
    model = PowerModel() if power_model is None else power_model
    if method == "ocp":
        seg_loads = per_segment_loads(loads, n_seg)

    planner = RuckigPlanner()
    if pass_through is not None and len(pass_through) != max(n_seg - 1, 0):
        raise TrajectoryError(
            f"pass_through has {len(pass_through)} entries; need one per inner waypoint "
            f"({max(n_seg - 1, 0)})"
        )
    runs = []
    if speed == 1.0 and method == "ruckig":
        runs = straight_runs(poses, pass_through)
    table = None
    if batch and speed == 1.0 and method == "ruckig":
        segments, table = _build_batch(poses, lim, mode, allowed, planner, runs)
    else:
        run_phases = _run_translations(poses, runs, lim, planner)
        segments = _build_per_segment(
            poses, lim, mode, allowed, planner, run_phases, speed, method, seg_loads, model,
            ocp_nodes,
        )
    t = segments[-1].t_end if segments else 0.0
    if poses.shape[0] > 1:
        log.debug("planned %d segments, %.3f s", n_seg, t)
    q0 = poses[0].copy()
    traj = Trajectory(q0, tuple(segments), lim, speed, method, tuple(runs))
    if table is not None:  # what the cached property would compute from the phases
        traj.__dict__["_piece_table"] = table
    return traj


def _segment_modes(mode: str, allowed: Sequence[bool]) -> list[tuple[str, str | None]]:
    """The mode each segment is planned in and why it is not the requested one (else None),
    for both build paths: a blended request falls back to sequential where ``allowed[k]`` is
    False; a sequential one never falls back (one ``(mode, None)`` for all its segments)."""
    if mode != BLENDED:
        return [(mode, None)] * len(allowed)
    out: list[tuple[str, str | None]] = []
    for k, ok in enumerate(allowed):
        if bool(ok):
            out.append((mode, None))
            continue
        reason = f"blend_allowed[{k}] is False (caller: blending not allowed)"
        log.debug("segment %d: %s; planned sequentially", k, reason)
        out.append((SEQUENTIAL, reason))
    return out


def _build_per_segment(
    poses, lim, mode, allowed, planner, run_phases, speed, method, seg_loads, model, ocp_nodes
) -> list[Segment]:
    """Every phase planned on its own (ruckig, or casadi for ``method="ocp"``)."""
    segments: list[Segment] = []
    t = 0.0
    q = poses[0].copy()
    modes = _segment_modes(mode, allowed)
    for k in range(poses.shape[0] - 1):
        goal = continuous_goal(q, poses[k + 1])
        used, reason = modes[k]
        specs = phase_specs(q, goal, lim, used)
        if method == "ocp" and speed < 1.0:
            realised = realise_segment_ocp(specs, planner, seg_loads[k], model, speed, ocp_nodes, k)
        else:
            realised = _realise_ruckig(specs, planner, speed, k)
        if k in run_phases:  # the translation of a straight run, passing its inner waypoints
            dur, axis_pc = run_phases[k]
            # the segment's last phase drives it: translation, or the blended phase
            realised[-1] = (dur, dur, to_dof_pieces(specs[-1], [axis_pc]), "ruckig")
        phases = []
        t0 = t
        for spec, (dur, tmin, pieces, meth) in zip(specs, realised, strict=True):
            phases.append(Phase(spec.kind, k, t, dur, tmin, spec.q_from, spec.q_to, pieces, meth))
            t += dur
        mins = sum(p.min_duration for p in phases)
        segments.append(Segment(k, q.copy(), goal, used, mode, reason, t0, t - t0, mins,
                                tuple(phases)))
        q = goal
    return segments


def _build_batch(
    poses, lim, mode, allowed, planner, runs
) -> tuple[list[Segment], PieceTable | None]:
    """The same phases as :func:`_build_per_segment` at ``speed=1`` with ruckig, their
    profiles computed all at once (:mod:`trajectories.batch`); a phase ruckig would
    synchronise in time is planned by ruckig. Also the trajectory's :class:`PieceTable`,
    straight from the batch's arrays (None where ruckig planned a phase: then it is read from
    the phases when needed)."""
    goals = poses.copy()
    goals[:, PSI] = continuous_headings(poses[:, PSI])
    used = _segment_modes(mode, allowed)
    blended = np.array([u == BLENDED for u, _ in used], dtype=bool)
    lim5 = np.array([lim.planar.as_tuple(), lim.heading.as_tuple(),
                     *(h.as_tuple() for h in lim.hinge)])
    passing = run_pieces(poses, runs, lim.planar.as_tuple()) if runs else None
    res = chain_phases(goals[:-1], goals[1:], lim5, blended, EPS_MOTION, passing)
    seg_of, kind_of = res["segment"].tolist(), res["kind"].tolist()
    durations = res["duration"].tolist()
    counts = res["n_pieces"][res["entry_phase"]] + 1
    replanned = np.flatnonzero(~res["exact"]).tolist()
    kinds = (*SEQUENTIAL_ORDER, BLENDED)
    names = [kinds[c] for c in kind_of]
    table = _batch_table(res, counts, durations, names)
    ends = np.cumsum(counts)
    with _gc_paused():  # some 300,000 small objects for 20,000 segments, no cycles among them
        pieces: list[dict[int, np.ndarray]] = [{} for _ in seg_of]
        for p, d, lo, hi in zip(res["entry_phase"].tolist(), res["entry_dof"].tolist(),
                                (ends - counts).tolist(), ends.tolist(), strict=True):
            pieces[p][d] = table.pieces[:, lo:hi]  # each entry's (5, m) pieces, a view
        for p in replanned:  # time-synchronised by ruckig
            k = seg_of[p]
            spec = phase_specs(goals[k], goals[k + 1], lim, used[k][0])[kind_of[p] % SEQ_ROWS]
            durations[p], axis_pieces = planner.plan(spec, where=f"segment {k} ({spec.kind}): ")
            pieces[p] = to_dof_pieces(spec, axis_pieces)
        # running sums, as the per-segment path adds them: where each phase starts, then the end
        starts = list(itertools.accumulate(durations, initial=0.0))
        flat = _batch_phases(names, seg_of, starts, durations, res["q_from"], res["q_to"],
                             pieces)
        segments = _batch_segments(goals, used, mode, blended, starts, durations, flat)
    return segments, None if replanned else table


def _batch_phases(names, seg_of, starts, durations, q_from, q_to, pieces) -> list[Phase]:
    """The :class:`Phase` objects of :func:`_build_batch`, phase ``p`` starting at
    ``starts[p]`` (``starts[-1]``: the end of the last phase); a batch phase's minimum duration
    is its duration."""
    return _instances(Phase, [
        {"kind": kd, "segment": k, "t_start": ts, "duration": dur, "min_duration": dur,
         "q_from": qf, "q_to": qt, "pieces": pc, "method": "ruckig"}
        for kd, k, ts, dur, qf, qt, pc in zip(names, seg_of, starts[:-1], durations, q_from,
                                              q_to, pieces, strict=True)
    ])


def _batch_segments(goals, used, mode, blended, starts, durations, flat) -> list[Segment]:
    """The :class:`Segment` objects of :func:`_build_batch` over its phases ``flat``; phase
    ``p`` starts at ``starts[p]`` (``starts[-1]``: the end of the last phase)."""
    bounds = np.concatenate(([0], np.cumsum(np.where(blended, 1, SEQ_ROWS)))).tolist()
    q_start = goals[:-1].copy()
    return _instances(Segment, [
        {"index": k, "q_start": qs, "q_goal": qg, "mode": used_k, "requested_mode": mode,
         "fallback_reason": reason, "t_start": starts[lo], "duration": starts[hi] - starts[lo],
         "min_duration": sum(durations[lo:hi]), "phases": tuple(flat[lo:hi])}
        for k, ((used_k, reason), qs, qg, lo, hi) in enumerate(zip(
            used, q_start, goals[1:], bounds[:-1], bounds[1:], strict=True))
    ])


def _batch_table(res: dict, counts: np.ndarray, durations: list[float],
                 names: list[str]) -> PieceTable:
    """The :class:`PieceTable` of the phases :func:`_build_batch` makes from ``res``
    (:func:`~trajectories.batch.chain_phases`): what :meth:`PieceTable.of` reads from them."""
    e_pcs = res["entry_pieces"]
    used_cols = np.arange(e_pcs.shape[2])[None, :] < counts[:, None]
    return PieceTable(
        segment=res["segment"],
        duration=np.array(durations, dtype=float),
        kinds=tuple(names),
        planar_delta=res["q_to"][:, :2] - res["q_from"][:, :2],
        entry_phase=res["entry_phase"],
        entry_dof=res["entry_dof"],
        entry_count=counts,
        pieces=e_pcs.transpose(1, 0, 2)[:, used_cols],
    )


@contextmanager
def _gc_paused() -> Iterator[None]:
    """The cyclic garbage collector off for a block that makes many objects and no cycles:
    otherwise it runs every 700 new objects, scanning the young ones and now and then all of
    them (a third of the batch build's time)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _instances(cls, values: list[dict]) -> list:
    """Instances of the frozen dataclass ``cls``, one per dict of its field values (every
    field, by name), made without its ``__init__`` (which sets each field through
    ``object.__setattr__``: twice as slow, and the batch path makes four per segment)."""
    new, put = object.__new__, object.__setattr__
    out = []
    for attrs in values:
        obj = new(cls)
        put(obj, "__dict__", attrs)
        out.append(obj)
    return out


def _run_translations(
    poses: np.ndarray, runs: list[tuple[int, int]], lim: Limits, planner: RuckigPlanner
) -> dict[int, tuple[float, np.ndarray]]:
    """Per segment of a straight run: its share of the run's time-optimal translation
    (duration, axis pieces local to the segment)."""
    out: dict[int, tuple[float, np.ndarray]] = {}
    for k0, k1 in runs:
        lengths = np.hypot(*(poses[k0 + 1 : k1 + 2, :2] - poses[k0 : k1 + 1, :2]).T)
        spec = phase_specs(poses[k0], poses[k1 + 1], lim, SEQUENTIAL)[2]
        _, (pc,) = planner.plan(spec, where=f"run {k0}-{k1}: ")
        marks = np.concatenate(([0.0], np.cumsum(lengths)))
        times = [0.0] + [pass_time(pc, float(m)) for m in marks[1:-1]] + [float(pc[0, -1])]
        for i, k in enumerate(range(k0, k1 + 1)):
            out[k] = (times[i + 1] - times[i], cut(pc, times[i], times[i + 1], float(marks[i])))
    return out


def _realise_ruckig(
    specs: list[PhaseSpec], planner: RuckigPlanner, speed: float, k: int
) -> list[tuple[float, float, dict[int, np.ndarray], str]]:
    out = []
    for spec in specs:
        where = f"segment {k} ({spec.kind}): "
        tmin, axis_pieces = planner.plan(spec, where=where)
        dur = tmin
        if speed < 1.0 and tmin > 0.0:
            dur, axis_pieces = planner.plan(spec, min_duration=tmin / speed, where=where)
        out.append((dur, tmin, to_dof_pieces(spec, axis_pieces), "ruckig"))
    return out
