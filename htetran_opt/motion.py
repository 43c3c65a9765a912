"""From a plan to timed trajectories: poses, loads, limits, the blend footprint check, report.

A region tour becomes one trajectory of rest-to-rest segments (``trajectories`` package) through
the 6-D poses of its tiles, in tour order; a closed tour ends with the return segment to its
first tile. Regions are not connected (the robot cannot drive from one to the next), so each
region tour is its own trajectory starting at t = 0; the plan report sums them.

Pose of a tile: ``x, y`` = the waypoint (centroid of B2, world metres), ``psi`` = the heading
(direction of B2), ``h1, h2, h3`` = the morphology's hinge angles as servo values inside the
robot's ranges (:func:`htetran_opt.morphology.servo_angles_rad`). The pose fixes every block:
B2 moves rigidly with (x, y, psi), B1 hangs off B2.R at angle psi - h1, B3 off B2.P at
psi + h2, B4 off B3.P at psi + h2 + h3 (the hinge rule of DESIGN §3);
:func:`block_vertices` places the four triangles for any pose, and reproduces the tiles'
blocks exactly at the waypoints.

Loads of a segment s -> g (``trajectories.Loads``, (mass, lever) pairs per DoF group):

- planar: the four block masses, lever 1 (every block moves with the base);
- heading: each block at its distance from the robot's centroid (mean of the four block
  centroids) in the destination shape g, since the turn comes after the shape change (the
  kinematic energy profile's orientation lever, DESIGN §4). The trajectory turns psi about the
  pose point (B2's centroid); the levers follow the paper's model of a turn about the centroid;
- h1, h2, h3: the blocks each hinge swings with B2 held still, at their distance from that
  hinge, as :func:`htetran_opt.morphology.kinematic_swings` finds them for s -> g.

Blended segments move every DoF at once; one is accepted only if its swept footprint stays in
free space (:class:`Footprint`): the realised blended motion is sampled so densely that no
point of a block strays more than ``tol / 4`` from the chord between two samples (a bound from
the kinematic limits), and the convex hull of each block's triangles at consecutive samples
must not overlap a blocked wedge (or the outside of the map) by more than ``tol - stray``
(separating-axis test). The hull plus the stray bound contains everything the block sweeps
between the two samples, so the check is sound up to the contact tolerance ``tol`` (1 mm by
default: tiles sit flush against walls, so exact contact must count as free). A rejected
segment is planned sequentially and its record says where the footprint would hit.
Sequential segments are not footprint-checked: the paper's three actions are taken as given.
Their translations follow the plan's moves, which are routed around obstacles with the
default geodesic travel (``htetran_opt.travel``: the anchor's path never leaves free space);
with ``travel="straight"`` a long straight move may cross an obstacle, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache

import numpy as np

import trajectories as tj

from .errors import HtetranError, PlanFileError
from .lattice import BASE_BLOCKS, MORPHOLOGIES, vertex, wedge_centroid
from .morphology import SWUNG, kinematic_swings, servo_angles_rad
from .robot import Robot

MODES = ("sequential", "blended")
#: Contact tolerance of the blend check [m]: overlaps up to this depth count as touching.
CONTACT_TOL_M = 1e-3
#: Sample rate [Hz] of the power-model integration behind the report.
ENERGY_RATE_HZ = 100.0

# Block frame offsets from the R vertex in cell units (an S wedge: R at the top).
_P_OFF = np.array([-0.5, -0.5])
_Q_OFF = np.array([0.5, -0.5])
_C_OFF = np.array([0.0, -1.0 / 3.0])
#: (4, 3, 2) vertices R, P, Q of the wedges d = 0..3 of cell (0, 0), cell units.
_WEDGE_VERTS = np.array([[vertex((0, 0, d), n) for n in "RPQ"] for d in range(4)], dtype=float)


# --------------------------------------------------------------------------- robot -> limits


def robot_limits(robot: Robot) -> tj.Limits:
    """Kinematic limits from the robot description ([limits] of robot.toml)."""
    return tj.Limits(
        planar=tj.AxisLimits(robot.planar_v_mps, robot.planar_a_mps2, robot.planar_j_mps3,
                             "planar"),
        heading=tj.AxisLimits(robot.heading_w_radps, robot.heading_a_radps2,
                              robot.heading_j_radps3, "heading"),
        hinge=tj.AxisLimits(robot.hinge_w_radps, robot.hinge_a_radps2, robot.hinge_j_radps3,
                            "hinge"),
    )


def robot_power_model(robot: Robot) -> tj.PowerModel:
    """Power-model parameters from the robot description ([power] of robot.toml)."""
    return tj.PowerModel(
        rolling_coefficient=robot.rolling_mu,
        gravity=robot.gravity_mps2,
        idle_power_W=robot.idle_W,
        copper_coefficient_W_per_N2=robot.copper_loss_W_per_N2,
    )


# --------------------------------------------------------------------------- poses and loads


def poses(morph: np.ndarray, xy: np.ndarray, heading: np.ndarray, robot: Robot) -> np.ndarray:
    """(n, 6) poses x, y, psi, h1, h2, h3 of tiles given by morphology index, waypoint, heading."""
    servo = servo_angles_rad(robot)
    morph = np.asarray(morph, dtype=np.int64)
    return np.column_stack([np.asarray(xy, dtype=float).reshape(-1, 2),
                            np.asarray(heading, dtype=float), servo[morph]])


def tile_poses(tiles, robot: Robot) -> np.ndarray:
    """(n, 6) poses of :class:`htetran_opt.waypoints.Tiles`."""
    return poses(tiles.morph, tiles.xy, tiles.heading, robot)


def hinge_swings(robot: Robot, src: str, dst: str) -> tuple[tuple[tuple[int, float], ...], ...]:
    """Per hinge h1, h2, h3: the (block index, lever m) pairs it swings for ``src -> dst``."""
    servo = servo_angles_rad(robot)
    i, j = MORPHOLOGIES.index(src), MORPHOLOGIES.index(dst)
    swings, _ = kinematic_swings(robot, src, dst)
    out, k = [], 0
    # kinematic_swings lists the swings hinge by hinge, skipping hinges that do not turn
    for h in range(3):
        if abs(servo[j, h] - servo[i, h]) < 1e-12:
            out.append(())
            continue
        group = swings[k:k + len(SWUNG[h])]
        k += len(SWUNG[h])
        assert tuple(b for b, _, _ in group) == SWUNG[h]
        out.append(tuple((b, lever) for b, _, lever in group))
    assert k == len(swings)
    return tuple(out)


def heading_levers(robot: Robot, shape: str) -> np.ndarray:
    """(4,) distance of each block's centroid from the robot's centroid in ``shape`` [m]."""
    cents = np.array([wedge_centroid(w) for w in BASE_BLOCKS[shape]]) * robot.cell_size_m
    return np.linalg.norm(cents - cents.mean(axis=0), axis=1)


def segment_loads(robot: Robot, src: str, dst: str) -> tj.Loads:
    """The :class:`trajectories.Loads` of a move from a ``src``-shaped tile to a ``dst`` one."""
    return _loads_table(robot)[MORPHOLOGIES.index(src)][MORPHOLOGIES.index(dst)]


@cache
def _loads_table(robot: Robot) -> tuple[tuple[tj.Loads, ...], ...]:
    m = robot.blocks_kg
    rows = []
    for src in MORPHOLOGIES:
        row = []
        for dst in MORPHOLOGIES:
            hinges = hinge_swings(robot, src, dst)
            row.append(tj.Loads(
                planar=tuple((mb, 1.0) for mb in m),
                heading=tuple(zip(m, heading_levers(robot, dst).tolist(), strict=True)),
                h1=tuple((m[b], r) for b, r in hinges[0]),
                h2=tuple((m[b], r) for b, r in hinges[1]),
                h3=tuple((m[b], r) for b, r in hinges[2]),
            ))
        rows.append(tuple(row))
    return tuple(rows)


# --------------------------------------------------------------------------- block geometry


def _rot(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate the fixed 2-vector ``v`` by every angle in ``theta`` -> (..., 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=-1)


def block_vertices(q: np.ndarray, cell_m: float) -> np.ndarray:
    """(k, 4, 3, 2) world vertices R, P, Q of B1..B4 for poses ``q`` (k, 6) [m, rad]."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    c, psi = q[:, :2], q[:, 2]
    angles = (psi - q[:, 3], psi, psi + q[:, 4], psi + q[:, 4] + q[:, 5])
    out = np.empty((len(q), 4, 3, 2))

    def place(b: int, r: np.ndarray) -> None:
        out[:, b, 0] = r
        out[:, b, 1] = r + _rot(angles[b], _P_OFF * cell_m)
        out[:, b, 2] = r + _rot(angles[b], _Q_OFF * cell_m)

    place(1, c - _rot(psi, _C_OFF * cell_m))  # B2: its centroid is the pose point
    place(0, out[:, 1, 0])  # h1: B1.R = B2.R
    place(2, out[:, 1, 1] - _rot(angles[2], _Q_OFF * cell_m))  # h2: B3.Q = B2.P
    place(3, out[:, 2, 1] - _rot(angles[3], _Q_OFF * cell_m))  # h3: B4.Q = B3.P
    return out


def wedge_vertices(blocks: np.ndarray, cell_m: float, origin) -> np.ndarray:
    """(..., 3, 2) world vertices R, P, Q of lattice wedges ``blocks`` (..., 3) = (cx, cy, d)."""
    b = np.asarray(blocks, dtype=np.int64)
    v = b[..., None, :2] + _WEDGE_VERTS[b[..., 2]]
    return v * cell_m + np.asarray(origin, dtype=float)


def max_point_acceleration(limits: tj.Limits, cell_m: float, margin: float = 1.05,
                           moving=None) -> float:
    """Upper bound [m/s^2] of any block point's acceleration under ``limits``.

    A point of B4 is c + rot(psi) u2 + rot(psi + h2) u3 + rot(psi + h2 + h3) u4 (|u2| <= the
    B2 centroid-vertex distance, |u3|, |u4| <= the hypotenuse); each rotating term adds at most
    |u| (|theta''| + theta'^2). B4 or B1 is the worst block; ``margin`` covers solver round-off.
    ``moving`` (6 bools) leaves out the DoFs that stay still.
    """
    dl = limits.dof_limits() * margin
    if moving is not None:
        dl = dl * np.asarray(moving, dtype=float)[:, None]
    v, a = dl[:, 0], dl[:, 1]
    lin = a[0]
    r2 = math.hypot(0.5, 1.0 / 6.0) * cell_m
    terms = ((r2, v[2], a[2]), (cell_m, v[2] + v[4], a[2] + a[4]),
             (cell_m, v[2] + v[4] + v[5], a[2] + a[4] + a[5]))
    b4 = lin + sum(r * (acc + w * w) for r, w, acc in terms)
    b1 = lin + cell_m / 3 * (a[2] + v[2] ** 2) + cell_m / math.sqrt(2) * (
        a[2] + a[3] + (v[2] + v[3]) ** 2)
    return float(max(b1, b4))


# --------------------------------------------------------------------------- footprint check


@dataclass(frozen=True)
class Hit:
    """Where a swept footprint leaves free space."""

    t_s: float  # time into the segment of the deepest offending sample interval
    block: int  # 0..3 for B1..B4
    wedge: tuple[int, int, int]  # the blocked (or outside) wedge it overlaps
    depth_m: float

    def describe(self) -> str:
        cx, cy, d = self.wedge
        return (f"swept footprint leaves free space: B{self.block + 1} overlaps blocked wedge "
                f"({cx}, {cy}, {'SENW'[d]}) by up to {1000 * self.depth_m:.1f} mm "
                f"(t = {self.t_s:.2f} s into the segment)")


@dataclass(frozen=True, eq=False)
class Footprint:
    """Blocked wedges of a workspace (the outside counts as blocked) for the blend check."""

    free: np.ndarray  # (ny, nx, 4) bool, [cy, cx, d]
    cell_size_m: float
    origin: tuple[float, float]
    tol_m: float = CONTACT_TOL_M

    @classmethod
    def from_workspace(cls, ws, tol_m: float = CONTACT_TOL_M) -> Footprint:
        return cls(np.asarray(ws.free, dtype=bool), float(ws.cell_size_m),
                   (float(ws.origin[0]), float(ws.origin[1])), tol_m)

    def obstacles(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Blocked wedges (m, 3) and their vertices (m, 3, 2) in cells touching box lo..hi."""
        a = self.cell_size_m
        o = np.asarray(self.origin)
        c0 = np.floor((lo - o) / a).astype(int) - 1
        c1 = np.floor((hi - o) / a).astype(int) + 1
        cx, cy = np.meshgrid(np.arange(c0[0], c1[0] + 1), np.arange(c0[1], c1[1] + 1))
        cx, cy = cx.ravel(), cy.ravel()
        ny, nx, _ = self.free.shape
        inside = (cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)
        blocked = np.ones((len(cx), 4), dtype=bool)
        blocked[inside] = ~self.free[cy[inside], cx[inside]]
        ci, d = np.nonzero(blocked)
        wedges = np.stack([cx[ci], cy[ci], d], axis=1)
        if len(wedges) == 0:
            return wedges, np.zeros((0, 3, 2))
        return wedges, wedge_vertices(wedges, a, self.origin)

    def check(self, verts: np.ndarray, t: np.ndarray, stray_m: float) -> Hit | None:
        """First place where the motion through sampled block vertices ``verts`` (k, 4, 3, 2)
        at times ``t`` (k,) overlaps a blocked wedge by more than ``tol - stray_m``."""
        thr = self.tol_m - stray_m
        if thr <= 0:
            raise HtetranError(f"blend check: sample stray {stray_m} m exceeds the tolerance")
        pts = verts.reshape(len(verts), 4, 3, 2)
        lo = pts.reshape(-1, 2).min(axis=0) - self.tol_m
        hi = pts.reshape(-1, 2).max(axis=0) + self.tol_m
        wedges, obs = self.obstacles(lo, hi)
        if len(obs) == 0:
            return None
        if len(pts) == 1:
            hull = np.concatenate([pts, pts], axis=2)  # (1, 4, 6, 2)
        else:
            hull = np.concatenate([pts[:-1], pts[1:]], axis=2)  # (k-1, 4, 6, 2)
        hmin, hmax = hull.min(axis=2), hull.max(axis=2)  # (k-1, 4, 2)
        omin, omax = obs.min(axis=1), obs.max(axis=1)  # (m, 2)
        # x and y are separating axes too: a box overlap <= thr already rules a pair out.
        # First per block over the whole motion, then per sample interval.
        bmin, bmax = hmin.min(axis=0), hmax.max(axis=0)  # (4, 2)
        ki, bi, oi = [], [], []
        for b in range(4):
            cand = np.flatnonzero(((bmax[b] - omin > thr) & (omax - bmin[b] > thr)).all(axis=1))
            if len(cand) == 0:
                continue
            near = ((hmax[:, b, None, :] - omin[None, cand] > thr)
                    & (omax[None, cand] - hmin[:, b, None, :] > thr)).all(axis=-1)
            k, o = np.nonzero(near)
            ki.append(k)
            bi.append(np.full(len(k), b))
            oi.append(cand[o])
        if not ki or sum(len(k) for k in ki) == 0:
            return None
        ki, bi, oi = np.concatenate(ki), np.concatenate(bi), np.concatenate(oi)
        depth = _sat_depth(hull[ki, bi], obs[oi])
        bad = np.flatnonzero(depth > thr)
        if len(bad) == 0:
            return None
        first = bad[np.argmax(depth[bad])]  # report the deepest overlap
        return Hit(float(t[ki[first]] - t[0]), int(bi[first]),
                   tuple(int(v) for v in wedges[oi[first]]), float(depth[first]))


_PAIRS = np.array([(i, j) for i in range(6) for j in range(i + 1, 6)])


def _sat_depth(hull: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Penetration depth of conv(hull points) (p, 6, 2) and triangles (p, 3, 2); <= 0 apart.

    Axes: the normals of every pair of hull points (a superset of the hull's edge normals) and
    of the triangle's edges. For convex polygons the smallest projection overlap over the edge
    normals is the penetration depth, and no other axis can give less.
    """
    e1 = hull[:, _PAIRS[:, 1]] - hull[:, _PAIRS[:, 0]]
    e2 = tri[:, [1, 2, 0]] - tri
    e = np.concatenate([e1, e2], axis=1)  # (p, 18, 2)
    n = np.stack([-e[..., 1], e[..., 0]], axis=-1)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.where(norm > 1e-12, n / np.maximum(norm, 1e-300), np.array([1.0, 0.0]))
    ph = n[:, :, None, 0] * hull[:, None, :, 0] + n[:, :, None, 1] * hull[:, None, :, 1]
    pt = n[:, :, None, 0] * tri[:, None, :, 0] + n[:, :, None, 1] * tri[:, None, :, 1]
    overlap = np.minimum(ph.max(-1) - pt.min(-1), pt.max(-1) - ph.min(-1))
    return overlap.min(axis=1)


def blend_hits(traj: tj.Trajectory, footprint: Footprint, cell_m: float,
               segments=None) -> dict[int, Hit]:
    """Check the blended segments of ``traj`` (or those listed); returns the ones that hit."""
    hits = {}
    for seg in traj.segments:
        if seg.mode != "blended" or (segments is not None and seg.index not in segments):
            continue
        moving = np.abs(seg.q_goal - seg.q_start) > 1e-12
        a_max = max(max_point_acceleration(traj.limits, cell_m, moving=moving), 1e-9)
        # chord stray <= dt^2 / 8 * a_max; keep it at a quarter of the tolerance
        dt = min(0.05, math.sqrt(2.0 * footprint.tol_m / a_max))
        stray = dt * dt / 8.0 * a_max
        k = max(1, math.ceil(seg.duration / dt))
        t = seg.t_start + np.linspace(0.0, seg.duration, k + 1)
        q = traj.evaluate(t).q
        hit = footprint.check(block_vertices(q, cell_m), t, stray)
        if hit is not None:
            hits[seg.index] = hit
    return hits


# --------------------------------------------------------------------------- the motion of a plan


@dataclass(frozen=True, eq=False)
class TourMotion:
    """The trajectory of one region tour and what went into it."""

    region: int
    tiles: tuple[int, ...]  # tile indices in visiting order (without the return)
    closed: bool
    trajectory: tj.Trajectory
    loads: tuple[tj.Loads, ...]  # one per segment
    report: tj.EnergyReport
    records: tuple[dict, ...]  # one per segment (see README, plan.json trajectory.segments)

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

    def totals(self) -> dict[str, float]:
        keys = ("time_s", "energy_J", "translation_J", "transformation_J", "orientation_J",
                "idle_J", "rolling_J", "inertial_J", "copper_J")
        return {k: float(sum(getattr(t.report, k) for t in self.tours)) for k in keys}

    def samples(self, rate_hz: float = 100.0) -> list[tj.Samples]:
        return [t.trajectory.sample(rate_hz) for t in self.tours]


def export_names(motion: Motion, fmt: str) -> list[str]:
    """File names of the exports in ``fmt``: ``trajectory.<ext>`` for the first (largest) region
    tour, ``trajectory_region<R>.<ext>`` for every further region."""
    ext = {"csv": "csv", "json": "json", "rosbag": "bag"}[fmt]
    return [f"trajectory.{ext}" if i == 0 else f"trajectory_region{t.region}.{ext}"
            for i, t in enumerate(motion.tours)]


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise HtetranError(f"unknown trajectory mode {mode!r} (expected one of {', '.join(MODES)})")
    return mode


def build_motion(q: np.ndarray, morph: np.ndarray, tours, robot: Robot, *, closed: bool = True,
                 mode: str = "sequential", speed: float = 1.0, method: str = "ruckig",
                 footprint: Footprint | None = None, no_footprint_reason: str | None = None,
                 vias: dict | None = None, energy_rate_hz: float = ENERGY_RATE_HZ) -> Motion:
    """Trajectories through the poses ``q`` (n, 6) of tiles with morphology indices ``morph``,
    one per tour in ``tours`` (pairs (region, tile indices in order)).

    ``vias`` maps a move ``(from tile, to tile)`` to the (k, 2) intermediate points [m] its
    anchor passes (a route around obstacles): the move becomes k + 1 segments, the first
    changing shape and heading, every via pose in the destination shape and heading.
    In blended mode without a ``footprint`` every segment falls back to sequential with
    ``no_footprint_reason``.
    """
    import time

    _check_mode(mode)
    limits, power = robot_limits(robot), robot_power_model(robot)
    table = _loads_table(robot)
    out, timings = [], {"plan": 0.0, "blend_check": 0.0, "energy": 0.0}
    for region, order in tours:
        order = [int(i) for i in order]
        stops = order + ([order[0]] if closed and len(order) > 1 else [])
        rows, seg_loads, parts = [q[stops[0]]], [], []
        for a, b in zip(stops[:-1], stops[1:], strict=True):
            pts = np.asarray((vias or {}).get((a, b), np.zeros((0, 2))), dtype=float)
            for p in pts.reshape(-1, 2):
                via = q[b].copy()
                via[:2] = p
                rows.append(via)
            rows.append(q[b])
            n = len(pts.reshape(-1, 2)) + 1
            seg_loads += [table[morph[a]][morph[b]]] * n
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
        traj = tj.build_trajectory(wp, limits, mode=mode, blend_allowed=allowed, speed=speed,
                                   method=method, loads=list(loads), power_model=power)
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
                                           power_model=power)
                timings["plan"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        report = tj.energy(traj, list(loads), power, rate_hz=energy_rate_hz)
        timings["energy"] += time.perf_counter() - t0
        records = tuple(
            {
                "index": seg.index,
                "from": parts[seg.index][0],
                "to": parts[seg.index][1],
                "part": parts[seg.index][2],
                "parts": parts[seg.index][3],
                "mode": seg.mode,
                "fallback_reason": reasons.get(seg.index) if seg.mode != mode else None,
                "t_start_s": seg.t_start,
                "duration_s": seg.duration,
                "min_duration_s": seg.min_duration,
                "energy_J": float(report.segment_energy_J[seg.index]),
            }
            for seg in traj.segments
        )
        out.append(TourMotion(int(region), tuple(order), closed and len(order) > 1, traj, loads,
                              report, records))
    return Motion(mode, float(speed), method, limits, power, tuple(out), footprint, timings,
                  dict(vias or {}))


def plan_motion(plan, *, mode: str = "sequential", speed: float = 1.0, method: str = "ruckig",
                tol_m: float = CONTACT_TOL_M) -> Motion:
    """Trajectories of a :class:`htetran_opt.pipeline.Plan`, one per region tour."""
    fp = Footprint.from_workspace(plan.workspace, tol_m) if mode == "blended" else None
    return build_motion(tile_poses(plan.tiles, plan.robot), plan.tiles.morph,
                        [(t.region, t.order) for t in plan.tours], plan.robot, closed=plan.closed,
                        mode=mode, speed=speed, method=method, footprint=fp,
                        vias=plan_vias(plan))


def plan_vias(plan) -> dict:
    """Intermediate anchor points of the plan's routed moves (tours' ``moves`` with a
    ``path`` polyline from the source to the destination waypoint), if the plan has any."""
    out = {}
    xy = plan.tiles.xy
    for tour in plan.tours:
        for move in getattr(tour, "moves", ()) or ():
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


# --------------------------------------------------------------------------- plan.json


def free_mask_hex(free: np.ndarray) -> list[str]:
    """Rows cy = 0.. of hex digits, one per cell: bit d set when wedge d (S, E, N, W) is free."""
    bits = (np.asarray(free, dtype=np.int64) << np.arange(4)).sum(axis=2)
    return ["".join("0123456789abcdef"[v] for v in row) for row in bits.tolist()]


def _free_mask_from_hex(rows, nx: int, ny: int, where: str) -> np.ndarray:
    if not isinstance(rows, list) or len(rows) != ny:
        raise PlanFileError(f"{where}: trajectory.free_mask_hex must be a list of {ny} rows")
    free = np.zeros((ny, nx, 4), dtype=bool)
    for cy, row in enumerate(rows):
        if not isinstance(row, str) or len(row) != nx:
            raise PlanFileError(
                f"{where}: trajectory.free_mask_hex[{cy}] must be a string of {nx} hex digits")
        try:
            vals = np.array([int(ch, 16) for ch in row], dtype=np.int64)
        except ValueError:
            raise PlanFileError(
                f"{where}: trajectory.free_mask_hex[{cy}] holds a non-hex digit") from None
        free[cy] = (vals[:, None] >> np.arange(4)) & 1
    return free


def motion_inputs_from_doc(doc: dict, robot: Robot, where: str = "plan.json"):
    """Poses, morphology indices, tours, closed flag, footprint (or None) and vias of a plan
    document that :func:`htetran_opt.planfile.read_plan` accepted. Errors name the field."""
    cell = float(doc["cell_size_m"])
    if not math.isclose(cell, robot.cell_size_m, rel_tol=1e-9):
        raise PlanFileError(
            f"{where}: cell_size_m {cell} does not match the robot's cell size "
            f"{robot.cell_size_m} (leg_m * sqrt(2)); use the robot file the plan was made with")
    origin = doc["origin"]
    if not (isinstance(origin, list) and len(origin) == 2
            and all(isinstance(v, int | float) for v in origin)):
        raise PlanFileError(f"{where}: origin must be [x, y]")
    tiles = doc["tiles"]
    morph = np.array([MORPHOLOGIES.index(t["morphology"]) for t in tiles], dtype=np.int64)
    wp = np.array([t["waypoint"] for t in tiles], dtype=float).reshape(-1, 3)
    q = poses(morph, wp[:, :2], wp[:, 2], robot)
    _check_blocks(doc, q, cell, origin, where)
    closed = doc.get("closed", True)
    if not isinstance(closed, bool):
        raise PlanFileError(f"{where}: closed must be true or false")
    if "regions" not in doc:
        raise PlanFileError(f"{where}: missing field 'regions'")
    regions = doc["regions"]
    if not isinstance(regions, list):
        raise PlanFileError(f"{where}: regions must be a list")
    tours, seen = [], []
    for i, r in enumerate(regions):
        order = r.get("order") if isinstance(r, dict) else None
        if not (isinstance(order, list) and order
                and all(isinstance(v, int) and not isinstance(v, bool) for v in order)):
            raise PlanFileError(f"{where}: regions[{i}].order must be a non-empty list of "
                                "tile indices")
        region = r.get("region", i)
        if not isinstance(region, int) or isinstance(region, bool):
            raise PlanFileError(f"{where}: regions[{i}].region must be an integer")
        tours.append((region, order))
        seen += order
    if sorted(seen) != list(range(len(tiles))):
        raise PlanFileError(f"{where}: regions[].order must list every tile index exactly once")
    footprint = None
    traj = doc.get("trajectory")
    if isinstance(traj, dict) and "free_mask_hex" in traj:
        grid = doc.get("grid_cells")
        if not (isinstance(grid, list) and len(grid) == 2
                and all(isinstance(v, int) and v > 0 for v in grid)):
            raise PlanFileError(f"{where}: grid_cells must be [nx, ny]")
        free = _free_mask_from_hex(traj["free_mask_hex"], grid[0], grid[1], where)
        footprint = Footprint(free, cell, (float(origin[0]), float(origin[1])))
    vias = {}
    for i, v in enumerate(traj.get("vias", []) if isinstance(traj, dict) else []):
        pts = v.get("points") if isinstance(v, dict) else None
        ok = (isinstance(pts, list) and all(
            isinstance(p, list) and len(p) == 2
            and all(isinstance(c, int | float) and math.isfinite(c) for c in p) for p in pts)
            and all(isinstance(v.get(k), int) and 0 <= v[k] < len(tiles) for k in ("from", "to")))
        if not ok:
            raise PlanFileError(f"{where}: trajectory.vias[{i}] must be "
                                "{from: tile, to: tile, points: [[x, y], ...]}")
        vias[(v["from"], v["to"])] = np.array(pts, dtype=float).reshape(-1, 2)
    return q, morph, tours, closed, footprint, vias


def _check_blocks(doc: dict, q: np.ndarray, cell: float, origin, where: str) -> None:
    """Where tiles list their blocks, the pose must reproduce them (a cheap consistency check)."""
    tiles = doc["tiles"]
    idx, blocks = [], []
    for i, t in enumerate(tiles):
        b = t.get("blocks")
        if b is None:
            continue
        if not (isinstance(b, list) and len(b) == 4 and all(
                isinstance(w, list) and len(w) == 3
                and all(isinstance(v, int) and not isinstance(v, bool) for v in w) for w in b)
                and all(0 <= w[2] <= 3 for w in b)):
            raise PlanFileError(f"{where}: tiles[{i}].blocks must be 4 wedges [cx, cy, d]")
        idx.append(i)
        blocks.append(b)
    if not idx:
        return
    want = wedge_vertices(np.array(blocks), cell, origin)
    got = block_vertices(q[idx], cell)
    err = np.abs(got - want).max(axis=(1, 2, 3))
    bad = np.flatnonzero(err > 1e-6 * max(1.0, cell))
    if len(bad):
        i = idx[bad[0]]
        raise PlanFileError(
            f"{where}: tiles[{i}]: waypoint {tiles[i]['waypoint']} does not place a "
            f"{tiles[i]['morphology']} on its blocks {tiles[i]['blocks']}")


def motion_from_doc(doc: dict, robot: Robot, *, mode: str = "sequential", speed: float = 1.0,
                    method: str = "ruckig", where: str = "plan.json") -> Motion:
    """Rebuild the trajectories of a plan document (see :func:`motion_inputs_from_doc`)."""
    _check_mode(mode)
    q, morph, tours, closed, footprint, vias = motion_inputs_from_doc(doc, robot, where)
    reason = (f"{where} holds no free-space mask (trajectory.free_mask_hex): "
              "the swept footprint cannot be checked")
    return build_motion(q, morph, tours, robot, closed=closed, mode=mode, speed=speed,
                        method=method, footprint=footprint, no_footprint_reason=reason,
                        vias=vias)


def trajectory_section(motion: Motion, cost: dict | None = None, *,
                       free: np.ndarray | None = None, files: list[str] | None = None,
                       rate_hz: float | None = None) -> dict:
    """The ``trajectory`` object of plan.json (fields in the README)."""
    tot = motion.totals()
    segs = [dict(r, region=t.region) for t in motion.tours for r in t.records]
    out = {
        "mode": motion.mode,
        "speed": motion.speed,
        "method": motion.method,
        "energy_rate_hz": ENERGY_RATE_HZ,
        **tot,
        "cost_weight": None if cost is None else {k: float(v) for k, v in cost.items()},
        "segments_total": len(segs),
        "segments_blended": sum(s["mode"] == "blended" for s in segs),
        "segments_fallback": sum(s["fallback_reason"] is not None for s in segs),
        "limits": {
            "planar": dict(zip(("velocity", "acceleration", "jerk"),
                               motion.limits.planar.as_tuple(), strict=True)),
            "heading": dict(zip(("velocity", "acceleration", "jerk"),
                                motion.limits.heading.as_tuple(), strict=True)),
            "hinge": dict(zip(("velocity", "acceleration", "jerk"),
                              motion.limits.hinge[0].as_tuple(), strict=True)),
        },
        "power_model": {
            "rolling_coefficient": motion.power_model.rolling_coefficient,
            "gravity_mps2": motion.power_model.gravity,
            "idle_W": motion.power_model.idle_power_W,
            "copper_loss_W_per_N2": motion.power_model.copper_coefficient_W_per_N2,
        },
        "contact_tol_m": None if motion.footprint is None else motion.footprint.tol_m,
        "regions": [
            {
                "region": t.region,
                "tiles": len(t.tiles),
                "closed": t.closed,
                "segments": t.n_segments,
                "time_s": t.report.time_s,
                "energy_J": t.report.energy_J,
                "translation_J": t.report.translation_J,
                "transformation_J": t.report.transformation_J,
                "orientation_J": t.report.orientation_J,
            }
            for t in motion.tours
        ],
        "segments": segs,
        "vias": [{"from": a, "to": b, "points": np.asarray(p).tolist()}
                 for (a, b), p in motion.vias.items()],
    }
    if files is not None:
        out["export"] = {"rate_hz": rate_hz, "files": files}
    if free is not None:
        out["free_mask_hex"] = free_mask_hex(free)
    return out
