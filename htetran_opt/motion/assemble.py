"""From a plan to timed trajectories: one trajectory per region tour, and the plan-level report.

A region tour becomes one trajectory of rest-to-rest segments (``trajectories`` package) through
the 6-D poses of its tiles (:mod:`htetran_opt.motion.kinematics`), in tour order; a closed tour
ends with the return segment to its first tile. Regions are not connected (the robot cannot
drive from one to the next), so each region tour is its own trajectory starting at t = 0; the
plan report sums them.

Blended segments are accepted only if their swept footprint stays free
(:mod:`htetran_opt.motion.footprint`); a rejected segment is planned sequentially and its
record says where the footprint would hit. Sequential segments are not footprint-checked: the
paper's three actions are taken as given. Their translations follow the plan's moves, which are
routed around obstacles with the default geodesic travel (``htetran_opt.planning.travel``: the
anchor's path never leaves free space).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import get_type_hints

import numpy as np

import trajectories as tj
from htetran_opt.errors import HtetranError
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.model.robot import Robot
from htetran_opt.motion.footprint import CONTACT_TOL_M, Footprint, blend_hits
from htetran_opt.motion.kinematics import _loads_table, robot_limits, robot_power_model, tile_poses

MODES = tj.MODES  # declared once, by the trajectories package
#: Sample rate [Hz] of the power-model integration behind the report; None: integrated
#: exactly, piece by piece in closed form (``trajectories.integrals``: the same totals as a
#: fine sampling to ~1e-5 relative, about 30x faster than 100 Hz sampling).
ENERGY_RATE_HZ: float | None = None


@dataclass(frozen=True)
class SegmentRecord:
    """One segment of a region tour's trajectory: which move it belongs to and how it went.

    ``src``, ``dst``: the tiles of its move; ``part`` of ``parts``: its place in that move (a
    move routed through via poses has several segments); ``mode``: as planned ("blended" or
    "sequential"); ``fallback_reason``: why a segment asked to blend was planned sequentially
    (None otherwise); times [s] and its energy [J] from the tour's report.
    """

    index: int
    src: int
    dst: int
    part: int
    parts: int
    mode: str
    fallback_reason: str | None
    t_start_s: float
    duration_s: float
    min_duration_s: float
    energy_J: float

    def to_dict(self, region: int | None = None) -> dict:
        """plan.json's ``trajectory.segments[]`` entry (``region`` appended when given)."""
        out = {"index": self.index, "from": self.src, "to": self.dst, "part": self.part,
               "parts": self.parts, "mode": self.mode, "fallback_reason": self.fallback_reason,
               "t_start_s": self.t_start_s, "duration_s": self.duration_s,
               "min_duration_s": self.min_duration_s, "energy_J": self.energy_J}
        if region is not None:
            out["region"] = region
        return out


@dataclass(frozen=True, eq=False)
class MotionTotals:
    """The plan-level report: ``report`` is the tours' energy reports summed (every total;
    the per-segment arrays one after the other, in tour order) and ``motion_energy_J`` the
    tours' energies without idle summed (what moving costs beyond standing still: the energy
    objective; ``report.motion_J`` up to rounding)."""

    report: tj.EnergyReport
    motion_energy_J: float

    @classmethod
    def of(cls, reports: Sequence[tj.EnergyReport]) -> MotionTotals:
        summed = {}
        for name, kind in get_type_hints(tj.EnergyReport).items():
            values = [getattr(r, name) for r in reports]
            if kind is np.ndarray:
                summed[name] = np.concatenate(values) if values else np.zeros(0)
            elif kind is float:
                summed[name] = float(sum(values))
            else:  # a new kind of field needs its own rule here
                raise TypeError(f"EnergyReport.{name}: no rule to sum a {kind}")
        return cls(tj.EnergyReport(**summed), float(sum(r.motion_J for r in reports)))

    def to_dict(self) -> dict[str, float]:
        """The totals as plan.json's ``trajectory`` object holds them: the report's totals in
        its field order, then ``motion_energy_J``."""
        out = {name: getattr(self.report, name)
               for name, kind in get_type_hints(tj.EnergyReport).items() if kind is float}
        out["motion_energy_J"] = self.motion_energy_J
        return out


@dataclass(frozen=True, eq=False)
class TourMotion:
    """The trajectory of one region tour and what went into it."""

    region: int
    tiles: tuple[int, ...]  # tile indices in visiting order (without the return)
    closed: bool
    trajectory: tj.Trajectory
    loads: tuple[tj.Loads, ...]  # one per segment
    report: tj.EnergyReport
    records: tuple[SegmentRecord, ...]  # one per segment (plan.json trajectory.segments)

    @property
    def n_segments(self) -> int:
        return len(self.trajectory.segments)


@dataclass(frozen=True, eq=False)
class Motion:
    """Trajectories of every region tour of a plan, with the plan-level report."""

    mode: str
    speed: float
    method: str
    limits: tj.Limits
    power_model: tj.PowerModel
    tours: tuple[TourMotion, ...]
    footprint: Footprint | None = field(default=None, repr=False)
    timings_s: dict = field(default_factory=dict)
    vias: dict = field(default_factory=dict, repr=False)  # (from, to) -> (k, 2) points [m]
    pace: float = 1.0  # the drive's pace: fraction of the planar limits (``limits`` hold it)

    def totals(self) -> MotionTotals:
        return MotionTotals.of([t.report for t in self.tours])

    def samples(self, rate_hz: float = 100.0) -> list[tj.Samples]:
        return [t.trajectory.sample(rate_hz) for t in self.tours]


def export_names(motion: Motion, fmt: str) -> list[str]:
    """File names of the exports in ``fmt``: ``trajectory.<ext>`` for the first (largest) region
    tour, ``trajectory_region<R>.<ext>`` for every further region; a ROS 2 bag is a folder
    ``trajectory_bag`` (``.bag`` is ROS 1's file extension); the mission is one ``mission.yaml``."""
    if fmt == "mission":
        return ["mission.yaml"]
    ext = {"csv": ".csv", "json": ".json", "rosbag": "_bag"}[fmt]
    return [f"trajectory{ext}" if i == 0 else f"trajectory_region{t.region}{ext}"
            for i, t in enumerate(motion.tours)]


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise HtetranError(f"unknown trajectory mode {mode!r} (expected one of {', '.join(MODES)})")
    return mode


def build_motion(q: np.ndarray, morph: np.ndarray, tours, robot: Robot, *, closed: bool = True,
                 mode: str = "sequential", speed: float = 1.0, method: str = "ruckig",
                 footprint: Footprint | None = None, no_footprint_reason: str | None = None,
                 vias: dict | None = None, energy_rate_hz: float | None = ENERGY_RATE_HZ,
                 nonstop: bool = True, pace: float = 1.0) -> Motion:
    """Trajectories through the poses ``q`` (n, 6) of tiles with morphology indices ``morph``,
    one per tour in ``tours`` (pairs (region, tile indices in order)).

    ``nonstop``: straight runs of pure translations (consecutive moves keeping shape and
    heading along one line) pass their inner waypoints without stopping, one time-optimal
    profile per run (sequential mode at speed 1; ``trajectories.runs``).
    ``vias`` maps a move ``(from tile, to tile)`` to the (k, 2) intermediate points [m] its
    anchor passes (a route around obstacles): the move becomes k + 1 segments, the first
    changing shape and heading, every via pose in the destination shape and heading.
    In blended mode without a ``footprint`` every segment falls back to sequential with
    ``no_footprint_reason``. ``pace``: the drive's pace, a fraction of the planar limits
    (:func:`~htetran_opt.motion.kinematics.robot_limits`; a plan's objective chooses it).
    """
    _check_mode(mode)
    limits, power = robot_limits(robot, pace), robot_power_model(robot)
    table = _loads_table(robot)
    servo = servo_angles_rad(robot)
    out, timings = [], {"plan": 0.0, "blend_check": 0.0, "energy": 0.0}
    for region, order in tours:
        order = [int(i) for i in order]
        stops = order + ([order[0]] if closed and len(order) > 1 else [])
        rows, seg_loads, parts = [q[stops[0]]], [], []
        for a, b in zip(stops[:-1], stops[1:], strict=True):
            pts = np.asarray((vias or {}).get((a, b), np.zeros((0, 2))), dtype=float)
            if pts.ndim == 2 and pts.shape[1] == 6:
                # full via poses of a planned move: each segment's loads from its own shapes
                shapes = [int(morph[a])] + [_shape_of(v[3:], servo) for v in pts] + [
                    int(morph[b])]
                rows += [v for v in pts]
                n = len(pts) + 1
                seg_loads += [table[u][w] for u, w in zip(shapes[:-1], shapes[1:], strict=True)]
            else:
                for p in pts.reshape(-1, 2):
                    via = q[b].copy()
                    via[:2] = p
                    rows.append(via)
                n = len(pts.reshape(-1, 2)) + 1
                seg_loads += [table[morph[a]][morph[b]]] * n
            rows.append(q[b])
            parts += [(a, b, j, n) for j in range(n)]
        wp = np.array(rows)
        loads = tuple(seg_loads)
        n_seg = len(loads)
        reasons: dict[int, str] = {}
        allowed = [True] * n_seg
        t0 = time.perf_counter()
        if mode == "blended" and footprint is None:
            why = no_footprint_reason or "no workspace map to check the swept footprint"
            reasons = dict.fromkeys(range(n_seg), why)
            allowed = [False] * n_seg
        # straight runs of pure translations pass their inner waypoints without stopping
        # (trajectories.runs): the body sweeps the same checked straight drives
        passing = [nonstop] * max(len(wp) - 2, 0)
        traj = tj.build_trajectory(wp, limits, mode=mode, blend_allowed=allowed, speed=speed,
                                   method=method, loads=list(loads), power_model=power,
                                   pass_through=passing)
        timings["plan"] += time.perf_counter() - t0
        if mode == "blended" and footprint is not None and n_seg:
            t0 = time.perf_counter()
            hits = blend_hits(traj, footprint, robot.cell_size_m)
            timings["blend_check"] += time.perf_counter() - t0
            if hits:
                for k, hit in hits.items():
                    allowed[k] = False
                    reasons[k] = hit.describe()
                t0 = time.perf_counter()
                # segments are rest to rest and planned independently: the others stay as checked
                traj = tj.build_trajectory(wp, limits, mode=mode, blend_allowed=allowed,
                                           speed=speed, method=method, loads=list(loads),
                                           power_model=power, pass_through=passing)
                timings["plan"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        report = tj.energy(traj, list(loads), power, rate_hz=energy_rate_hz)
        timings["energy"] += time.perf_counter() - t0
        records = tuple(
            SegmentRecord(
                seg.index, *parts[seg.index], mode=seg.mode,
                fallback_reason=reasons.get(seg.index) if seg.mode != mode else None,
                t_start_s=seg.t_start, duration_s=seg.duration,
                min_duration_s=seg.min_duration,
                energy_J=float(report.segment_energy_J[seg.index]))
            for seg in traj.segments
        )
        out.append(TourMotion(int(region), tuple(order), closed and len(order) > 1, traj, loads,
                              report, records))
    return Motion(mode, float(speed), method, limits, power, tuple(out), footprint, timings,
                  dict(vias or {}), float(pace))


def plan_motion(plan, *, mode: str = "sequential", speed: float = 1.0, method: str = "ruckig",
                tol_m: float = CONTACT_TOL_M, nonstop: bool = True,
                pace: float | None = None) -> Motion:
    """Trajectories of a :class:`htetran_opt.planning.pipeline.Plan`, one per region tour,
    at the plan's drive pace (``plan.params.pace``) unless ``pace`` is given."""
    fp = Footprint.from_workspace(plan.workspace, tol_m) if mode == "blended" else None
    if pace is None:
        pace = plan_pace(plan)
    return build_motion(tile_poses(plan.tiles, plan.robot), plan.tiles.morph,
                        [(t.region, t.order) for t in plan.tours], plan.robot, closed=plan.closed,
                        mode=mode, speed=speed, method=method, footprint=fp,
                        vias=plan_vias(plan), nonstop=nonstop, pace=pace)


def plan_pace(plan) -> float:
    """The drive pace a plan drives at: what its parameters record (1 when none is set)."""
    pace = getattr(getattr(plan, "params", None), "pace", None)
    return 1.0 if pace is None else float(pace)


def _shape_of(hinges: np.ndarray, servo: np.ndarray) -> int:
    """The morphology whose servo angles these are (a via pose of a planned move)."""
    err = np.abs(servo - np.asarray(hinges)[None, :]).max(axis=1)
    m = int(np.argmin(err))
    if err[m] > 1e-6:
        raise HtetranError(f"via pose hinges {np.round(hinges, 4).tolist()} are not a shape")
    return m


def plan_vias(plan) -> dict:
    """Intermediate poses of the plan's moves: the (k, 6) segment end poses of planned
    whole-body moves, else the (k, 2) points of a routed ``path`` (the older anchor model)."""
    out = {}
    xy = plan.tiles.xy
    for tour in plan.tours:
        for move in getattr(tour, "moves", ()) or ():
            poses = getattr(move, "poses", None)
            if poses is not None and len(poses):
                out[(int(move.src), int(move.dst))] = np.asarray(poses, dtype=float)
                continue
            if getattr(move, "motion", ()):
                continue  # planned as one segment
            path = getattr(move, "path", None)
            if path is None:
                continue
            pts = np.asarray(path, dtype=float).reshape(-1, 2)
            if len(pts) and np.allclose(pts[0], xy[move.src], atol=1e-9):
                pts = pts[1:]
            if len(pts) and np.allclose(pts[-1], xy[move.dst], atol=1e-9):
                pts = pts[:-1]
            if len(pts):
                out[(int(move.src), int(move.dst))] = pts
    return out
