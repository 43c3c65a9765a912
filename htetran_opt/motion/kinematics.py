"""The robot as degrees of freedom: limits, power model, 6-D poses and per-segment loads.

Pose of a tile: ``x, y`` = the waypoint (centroid of B2, world metres), ``psi`` = the heading
(direction of B2), ``h1, h2, h3`` = the morphology's hinge angles as servo values inside the
robot's ranges (:func:`htetran_opt.model.morphology.servo_angles_rad`).

Loads of a segment s -> g (``trajectories.Loads``, (mass, lever) pairs per DoF group):

- planar: the four block masses, lever 1 (every block moves with the base);
- heading: each block at its distance from the robot's centroid (mean of the four block
  centroids) in the destination shape g, since the turn comes after the shape change (the
  kinematic energy profile's orientation lever, DESIGN §4). The trajectory turns psi about the
  pose point (B2's centroid); the levers follow the paper's model of a turn about the centroid;
- h1, h2, h3: the blocks each hinge swings with B2 held still, at their distance from that
  hinge, as :func:`htetran_opt.model.morphology.kinematic_swings` finds them for s -> g.
"""

from __future__ import annotations

from functools import cache

import numpy as np

import trajectories as tj
from htetran_opt.model.lattice import BASE_BLOCKS, MORPHOLOGIES, wedge_centroid
from htetran_opt.model.morphology import SWUNG, kinematic_swings, servo_angles_rad
from htetran_opt.model.robot import Robot


def robot_limits(robot: Robot, pace: float = 1.0) -> tj.Limits:
    """Kinematic limits from the robot description ([limits] of robot.toml).

    ``pace`` in (0, 1]: the drive's pace, a fraction of its planar limits applied as a time
    scale (velocity x pace, acceleration x pace^2, jerk x pace^3), so every drive profile is
    the full-pace one slowed by 1 / pace; turns and shape changes keep their limits."""
    p = float(pace)
    return tj.Limits(
        planar=tj.AxisLimits(robot.planar_v_mps * p, robot.planar_a_mps2 * p**2,
                             robot.planar_j_mps3 * p**3, "planar"),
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
        drive_efficiency=robot.drive_efficiency,
        turn_friction_coefficient=robot.turn_mu,
        servo_friction_coefficient=robot.servo_friction_mu,
        servo_efficiency=robot.servo_efficiency,
        servo_copper_W_per_Nm2=robot.servo_copper_W_per_Nm2,
        servo_hold_W=robot.servo_hold_W,
    )


# --------------------------------------------------------------------------- poses and loads


def poses(morph: np.ndarray, xy: np.ndarray, heading: np.ndarray, robot: Robot) -> np.ndarray:
    """(n, 6) poses x, y, psi, h1, h2, h3 of tiles given by morphology index, waypoint, heading."""
    servo = servo_angles_rad(robot)
    morph = np.asarray(morph, dtype=np.int64)
    return np.column_stack([np.asarray(xy, dtype=float).reshape(-1, 2),
                            np.asarray(heading, dtype=float), servo[morph]])


def tile_poses(tiles, robot: Robot) -> np.ndarray:
    """(n, 6) poses of :class:`htetran_opt.tiling.waypoints.Tiles`."""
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
