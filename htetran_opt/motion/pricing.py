"""Time and motion energy of moves between tiles, in closed form (``trajectories.closed_form``).

The same jerk-limited rest-to-rest profiles, loads and power model as the exported trajectory
(:mod:`htetran_opt.motion.kinematics`), priced without planning or sampling:

- :meth:`MovePricing.direct` / :meth:`MovePricing.matrices`: the direct move of tile s to tile
  g as the whole-body planner makes it (:mod:`htetran_opt.motion.moves`: swings along the
  shape path at s, one hinge per rest-to-rest segment; quarter turns in place; a straight
  drive of the given length), for candidate lists or whole matrices. Per shape pair the shape
  change is a table look-up, the turn and the drive closed-form profiles, so a 2,000-tile
  matrix takes seconds.
- :meth:`MovePricing.segments` / :func:`motion_prices`: the segments of a built trajectory
  (whatever motion planned them), priced segment by segment: the check that the closed form
  and the exported trajectory agree.

Energies are without idle power (the motion energy); idle energy is ``idle_W x time``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

import trajectories as tj
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.model.robot import Robot
from htetran_opt.motion.kinematics import _loads_table, robot_limits, robot_power_model
from htetran_opt.motion.primitives import lattice
from trajectories.closed_form import rest_to_rest, segment_cost

_N = len(MORPHOLOGIES)


@dataclass(frozen=True, eq=False)
class MovePricing:
    """Closed-form prices of one robot's moves (build with :meth:`of`)."""

    limits: tj.Limits
    power: tj.PowerModel
    coef: np.ndarray  # (5, 5, 5, N_FEATURES): per (source, destination) shape
    shape_time: np.ndarray  # (5, 5) [s] of the hinge phase
    shape_energy: np.ndarray  # (5, 5) [J]
    cell_time: float  # [s] of a straight one-cell move (the unit of weighted objectives)
    cell_energy: float  # [J]

    @classmethod
    def of(cls, robot: Robot) -> MovePricing:
        return _pricing(robot)

    def turn(self, dpsi: np.ndarray, dst_morph: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Time and energy of turns in place by ``dpsi`` [rad, wrapped here] in the destination
        shape. The whole-body planner turns in quarter turns, each rest to rest
        (:mod:`htetran_opt.motion.moves`); a turn that is not a multiple of a quarter is one
        profile."""
        d = np.abs(tj.wrap_angle(np.asarray(dpsi, dtype=float)))
        quarters = np.rint(d / (np.pi / 2))
        on_grid = np.abs(d - quarters * np.pi / 2) <= 1e-9
        step = np.where(on_grid, np.pi / 2, d)
        count = np.where(on_grid, quarters, (d > 1e-12).astype(float))
        t, w, a2 = rest_to_rest(step, *self.limits.heading.as_tuple())
        c = self.coef[0, np.asarray(dst_morph), 1]  # heading row: levers of the dst shape
        e = c[..., 0] * step + c[..., 1] * 0.5 * w * w + c[..., 2] * a2 + c[..., 4] * t
        return count * t, count * e

    def drive(self, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Time and energy of straight rest-to-rest drives of ``length`` [m]."""
        shape = np.shape(length)
        d = np.abs(np.asarray(length, dtype=float)).reshape(-1)
        d[d <= 1e-12] = 0.0
        t, w, a2 = rest_to_rest(d, *self.limits.planar.as_tuple())
        c = self.coef[0, 0, 0]  # the planar loads do not depend on the shapes
        # c0 d + c1 / 2 w^2 + c2 a2 + c4 t (t where d > 0), summed term by term in that
        # order, in place (tour re-ordering prices long arrays of drives)
        e = c[0] * d
        term = (c[1] * 0.5) * w
        term *= w
        e += term
        np.multiply(c[2], a2, out=term)
        e += term
        np.multiply(c[4], t, out=term)
        term[~(d > 0.0)] = c[4] * 0.0
        e += term
        return t.reshape(shape), e.reshape(shape)

    def passing(self, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Time and energy of driving ``length`` [m] at full speed without stopping: the part
        of a long straight run (``trajectories.runs``) that passes a tile."""
        d = np.abs(np.asarray(length, dtype=float))
        v = self.limits.planar.velocity
        c = self.coef[0, 0, 0]
        return d / v, c[0] * d + c[4] * d / v

    def direct(self, tiles, src, dst, length=None) -> tuple[np.ndarray, np.ndarray]:
        """Time [s] and motion energy [J] of the direct sequential moves ``src[i] -> dst[i]``
        between tiles (``Tiles``); ``length`` [m] the distance driven (default: straight
        between the waypoints)."""
        src, dst = np.asarray(src), np.asarray(dst)
        if length is None:
            x, y = tiles.xy[:, 0], tiles.xy[:, 1]
            length = np.hypot(np.take(x, dst) - np.take(x, src),
                              np.take(y, dst) - np.take(y, src))
        ms, md = np.take(tiles.morph, src), np.take(tiles.morph, dst)
        pair = ms * _N + md
        turn = np.abs((np.take(tiles.heading, dst) - np.take(tiles.heading, src) + np.pi)
                      % (2 * np.pi) - np.pi)
        quarters = np.rint(turn * (2 / np.pi)).astype(np.int64)
        t_drive, e_drive = self.drive(length)
        t = np.take(self.shape_time, pair) + t_drive
        e = np.take(self.shape_energy, pair) + e_drive
        if np.abs(turn - quarters * (np.pi / 2)).max(initial=0.0) <= 1e-9:
            qt, qe = _quarter_turns(self)  # tiles' headings are quarter turns: look-ups
            t += np.take(qt, quarters)
            e += np.take(qe, md * 3 + quarters)
        else:
            t_turn, e_turn = self.turn(turn, md)
            t += t_turn
            e += e_turn
        same = src == dst
        if same.any():
            t[same] = 0.0
            e[same] = 0.0
        return t, e

    def matrices(self, tiles, factor: np.ndarray | None = None, chunk: int = 512
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Dense (n, n) time and motion-energy matrices of direct moves (row = source);
        ``factor`` (n, n) scales the straight distance (travel around obstacles)."""
        n = len(tiles)
        times, energies = np.empty((n, n)), np.empty((n, n))
        cols = np.arange(n)
        for lo in range(0, n, chunk):
            hi = min(n, lo + chunk)
            rows = np.arange(lo, hi)
            src = np.repeat(rows, n)
            dst = np.tile(cols, hi - lo)
            length = np.linalg.norm(tiles.xy[dst] - tiles.xy[src], axis=-1)
            if factor is not None:
                length = length * np.asarray(factor)[lo:hi].ravel()
            t, e = self.direct(tiles, src, dst, length)
            times[lo:hi], energies[lo:hi] = t.reshape(-1, n), e.reshape(-1, n)
        return times, energies

    def segments(self, q_start, q_goal, coefficients, mode: str = "sequential"):
        """Closed-form time and motion energy of trajectory segments (see
        :func:`trajectories.closed_form.segment_cost`)."""
        return segment_cost(q_start, q_goal, self.limits, coefficients, mode)


@cache
def _quarter_turns(pricing: MovePricing) -> tuple[np.ndarray, np.ndarray]:
    """Time (3,) and energy (5, 3) of turns by 0, 1 and 2 quarters in each destination shape."""
    ang = np.array([0.0, np.pi / 2, np.pi])
    t = np.empty(3)
    e = np.empty((_N, 3))
    for m in range(_N):
        t, e[m] = pricing.turn(ang, np.full(3, m))
    return t, e


@cache
def _pricing(robot: Robot) -> MovePricing:
    limits, power = robot_limits(robot), robot_power_model(robot)
    table = _loads_table(robot)
    coef = np.array([[table[i][j].coefficients(power) for j in range(_N)] for i in range(_N)])
    servo = servo_angles_rad(robot)
    # one swing: a rest-to-rest hinge segment between neighbouring shapes, with its own loads
    q0 = np.zeros((_N * _N, 6))
    q1 = np.zeros((_N * _N, 6))
    q0[:, 3:] = np.repeat(servo, _N, axis=0)
    q1[:, 3:] = np.tile(servo, (_N, 1))
    t1, e1 = segment_cost(q0, q1, limits, coef.reshape(_N * _N, 5, -1))
    t1, e1 = t1.reshape(_N, _N), e1.reshape(_N, _N)
    # a shape change swings along the planner's shape path, one hinge (one segment) at a time
    paths = lattice(servo).shape_path
    t, e = np.zeros((_N, _N)), np.zeros((_N, _N))
    for i in range(_N):
        for j in range(_N):
            path = paths.get((i, j), (i, j))
            for u, w in zip(path[:-1], path[1:], strict=True):
                t[i, j] += t1[u, w]
                e[i, j] += e1[u, w]
    probe = MovePricing(limits, power, coef, t, e, 1.0, 1.0)
    ct, ce = probe.drive(np.array([robot.cell_size_m]))
    return MovePricing(limits, power, coef, t, e, float(ct[0]), float(ce[0]))


def motion_prices(motion, pricing: MovePricing) -> list[list[tuple[tuple[int, ...], float, float]]]:
    """Per region tour of a :class:`~htetran_opt.motion.assemble.Motion`: closed-form time [s]
    and motion energy [J] of each *unit* of its trajectory -- a segment, or a straight run
    driven without stopping (``Trajectory.runs``) -- as ``(segment indices, time, energy)``,
    from the segments' own end poses and loads (the independent check of the sampled report).
    """
    out = []
    for tour in motion.tours:
        traj = tour.trajectory
        segs = traj.segments
        if not segs:
            out.append([])
            continue
        cache_: dict[int, np.ndarray] = {}
        coef = np.stack([cache_.setdefault(id(ld), ld.coefficients(motion.power_model))
                         for ld in tour.loads])
        q0 = np.array([s.q_start for s in segs])
        q1 = np.array([s.q_goal for s in segs])
        in_run = {k: r for r in traj.runs for k in range(r[0], r[1] + 1)}
        # a run is priced as its one straight rest-to-rest segment, first pose to last
        first = [k for k in range(len(segs)) if k not in in_run or in_run[k][0] == k]
        goal = np.array([q1[in_run[k][1]] if k in in_run else q1[k] for k in first])
        modes = np.array([segs[k].mode for k in first])
        t, e = np.zeros(len(first)), np.zeros(len(first))
        for mode in ("sequential", "blended"):
            sel = np.flatnonzero(modes == mode)
            if sel.size:
                idx = np.array(first)[sel]
                t[sel], e[sel] = segment_cost(q0[idx], goal[sel], motion.limits, coef[idx], mode)
        units = []
        for i, k in enumerate(first):
            ks = tuple(range(k, in_run[k][1] + 1)) if k in in_run else (k,)
            units.append((ks, float(t[i]), float(e[i])))
        out.append(units)
    return out


def _segments(parts) -> list[list]:
    """The parts of one move grouped into trajectory segments the way the planner groups them
    (a swing, then a spin, then a drive; a part of an earlier kind starts a new segment)."""
    rank = {"swing": 0, "spin": 1, "drive": 2}
    segs: list[list] = []
    last = -1
    for p in parts:
        r = rank[p.kind]
        if segs and r > last:
            segs[-1].append(p)
        else:
            segs.append([p])
        last = r
    return segs


def parts_prices(moves, pricing: MovePricing, world=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`parts_price` of many moves (each given as its parts) in one closed-form call:
    (m,) time [s] and motion energy [J], each move's the sum of its own segments' (the same
    values as pricing the moves one at a time)."""
    segs, count = [], []
    for parts in moves:
        ss = _segments(parts)
        segs += ss
        count.append(len(ss))
    t_out, e_out = np.zeros(len(count)), np.zeros(len(count))
    if not segs:
        return t_out, e_out
    q0 = np.array([s[0].q_from for s in segs], dtype=float)
    q1 = np.array([s[-1].q_to for s in segs], dtype=float)
    if world is not None:
        q0, q1 = world(q0), world(q1)
    mf = np.array([s[0].morph_from for s in segs], dtype=np.int64)
    mt = np.array([s[-1].morph_to for s in segs], dtype=np.int64)
    t, e = segment_cost(q0, q1, pricing.limits, pricing.coef[mf, mt])
    lo = 0
    for k, c in enumerate(count):
        if c:  # a move's own slice, summed as an array of its own would be
            t_out[k], e_out[k] = t[lo:lo + c].sum(), e[lo:lo + c].sum()
        lo += c
    return t_out, e_out


def parts_price(parts, pricing: MovePricing, world=None) -> tuple[float, float]:
    """Closed-form time [s] and motion energy [J] of a planned move given as its parts
    (``htetran_opt.motion.moves.Part``: swing, spin, drive, in order), grouped into trajectory
    segments the way the planner groups them (a swing, then a spin, then a drive; a part of an
    earlier kind starts a new segment). ``world`` maps the parts' poses to metres."""
    t, e = parts_prices([parts], pricing, world)
    return float(t[0]), float(e[0])
