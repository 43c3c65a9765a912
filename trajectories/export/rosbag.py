"""ROS 2 bag (rosbag2 metadata version 8; ``mcap`` or ``sqlite3`` storage) written with
``rosbags``, no ROS install needed. Names, frames and topics come from a
:class:`~trajectories.export.ros.RosConfig`; below, the default topic names.

Streams, one message per sample, stamped (header and bag time) at ``start_ns + t``:

- ``/joint_states``: ``sensor_msgs/msg/JointState`` of the three hinges (position = hinge
  angle - the joint's zero offset, velocity) [rad, rad/s];
- ``/tf``: ``tf2_msgs/msg/TFMessage``, map frame -> base frame (x, y, 0; yaw psi);
- ``/cmd_vel``: ``geometry_msgs/msg/TwistStamped`` in the base frame (ROS's convention for a
  base velocity): linear x, y = the planar velocity turned into the body, angular z = psi rate.

Latched (transient-local QoS, depth 1), stamped at ``start_ns``: the whole trajectory in three
messages (``/htetran/hinge_trajectory`` ``trajectory_msgs/msg/JointTrajectory`` with positions,
velocities, accelerations; ``/htetran/base_trajectory`` ``MultiDOFJointTrajectory`` with twists
in the map frame; ``/htetran/base_path`` ``nav_msgs/msg/Path``; points at ``time_from_start`` =
t), and the scene when given: ``/map`` ``nav_msgs/msg/OccupancyGrid`` and ``/htetran/markers``
``visualization_msgs/msg/MarkerArray``. The bag lasts exactly the samples' time span.

Reading back returns psi unwrapped from its first value wrapped into [-pi, pi) (a quaternion
holds no turn count) and the hinge angles with the zero offsets added back; segment and phase
indices are not stored (-1).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from trajectories.errors import TrajectoryError
from trajectories.export.ros import RosConfig, Scene
from trajectories.export.ros_messages import Builder
from trajectories.sample import Samples, check_rate, uniform_grid

#: Default names, kept for callers of the first version of this module.
HINGE_TOPIC = "/htetran/hinge_trajectory"
BASE_TOPIC = "/htetran/base_trajectory"
PATH_TOPIC = "/htetran/base_path"
HINGE_JOINTS = ("h1", "h2", "h3")
BASE_JOINT = "base"


def bag_samples(trajectory, rate_hz: float) -> Samples:
    """Samples at ``k / rate`` before the end plus one at exactly the end, so that a bag of
    them lasts as long as the trajectory (the uniform grid overshoots the end by < 1 / rate)."""
    r = check_rate(rate_hz)
    T = float(trajectory.duration)
    grid = uniform_grid(T, r)
    t = np.append(grid[grid < T - 1e-9], T) if T > 0 else grid[:1]
    s = trajectory.evaluate(t)
    return Samples(s.t, s.q, s.qd, s.qdd, s.jerk, s.segment, s.phase, s.phase_kinds, r)


def _storage_plugin(name: str):
    from rosbags.rosbag2 import StoragePlugin

    return {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[name]


def write_rosbag(samples: Samples, path: Path, *, frame_id: str | None = None, start_ns: int = 0,
                 config: RosConfig | None = None, scene: Scene | None = None,
                 storage: str | None = None) -> None:
    """Write ``samples`` (and the latched ``scene``) as a bag folder ``path`` (must not exist).

    ``frame_id`` overrides ``config.map_frame``; ``storage`` overrides ``config.storage``."""
    from rosbags.rosbag2 import Writer

    cfg = config or RosConfig()
    if frame_id is not None and frame_id != cfg.map_frame:
        from dataclasses import replace

        cfg = replace(cfg, map_frame=frame_id)
    if storage is not None:
        cfg = cfg.with_storage(storage)
    path = Path(path)
    if path.exists():
        raise TrajectoryError(f"{path}: already exists; a bag is written to a new directory")
    if path.suffix == ".bag":
        raise TrajectoryError(f"{path}: a ROS 2 bag folder must not end in .bag "
                              "(ROS 1's file extension: readers take it for a ROS 1 bag)")
    if not isinstance(start_ns, int) or start_ns < 0:
        raise TrajectoryError(f"start_ns must be an integer >= 0, got {start_ns!r}")
    b = Builder(cfg)
    latched = b.whole_trajectory(samples, start_ns)
    if scene is not None and scene.grid is not None:
        latched.append((cfg.topics["map"], b.T_GRID, b.occupancy_grid(scene.grid, start_ns)))
    if scene is not None and scene.markers:
        latched.append((cfg.topics["markers"], b.T_MARKERS,
                        b.marker_array(scene.markers, start_ns)))
    try:
        with Writer(path, version=8, storage_plugin=_storage_plugin(cfg.storage)) as writer:
            for topic, typ, msg in latched:
                conn = writer.add_connection(topic, typ, typestore=b.ts,
                                             offered_qos_profiles=[b.latched_qos()])
                writer.write(conn, start_ns, b.ts.serialize_cdr(msg, typ))
            conns = {
                key: writer.add_connection(cfg.topics[key], typ, typestore=b.ts,
                                           offered_qos_profiles=[b.stream_qos(depth)])
                for key, typ, depth in (("joint_states", b.T_JOINT_STATE, 10),
                                        ("tf", b.T_TF, 100), ("cmd_vel", b.T_TWIST, 10))
            }
            for key, stamp, raw in b.streams(samples, start_ns):
                writer.write(conns[key], stamp, raw)
    except TrajectoryError:
        raise
    except Exception as exc:  # rosbags' own errors, disk errors
        raise TrajectoryError(f"{path}: cannot write the bag ({exc})") from None


def read_rosbag(path: Path, config: RosConfig | None = None) -> tuple[Samples, str]:
    """The samples of the whole-trajectory messages of a bag written by :func:`write_rosbag`
    (names from ``config``; by default they are recognised by message type), and its frame."""
    from rosbags.highlevel import AnyReader

    b = Builder(config or RosConfig())
    found: dict[str, object] = {}
    want = {b.T_JT: "jt", b.T_MJT: "mj"}
    topics = None if config is None else {config.topics["hinge_trajectory"]: "jt",
                                          config.topics["base_trajectory"]: "mj"}
    try:
        with AnyReader([Path(path)], default_typestore=b.ts) as reader:
            for conn, _, raw in reader.messages():
                key = want.get(conn.msgtype) if topics is None else topics.get(conn.topic)
                if key is not None and key not in found:
                    found[key] = reader.deserialize(raw, conn.msgtype)
    except TrajectoryError:
        raise
    except Exception as exc:  # rosbags raises its own hierarchy for unreadable bags
        raise TrajectoryError(f"{path}: not a readable ROS 2 bag ({exc})") from None
    for key, typ in (("jt", b.T_JT), ("mj", b.T_MJT)):
        if key not in found:
            raise TrajectoryError(f"{path}: no {typ} message (the whole trajectory) in the bag")
    jt, mj = found["jt"], found["mj"]
    zero = np.zeros(3)
    if config is not None:
        if list(jt.joint_names) != list(config.hinge_joints):
            raise TrajectoryError(f"{path}: joint_names must be {list(config.hinge_joints)}")
        zero = np.asarray(config.hinge_zero_rad, dtype=float)
    elif len(jt.joint_names) != 3:
        raise TrajectoryError(f"{path}: the hinge trajectory must name 3 joints")
    n = len(jt.points)
    if len(mj.points) != n or n == 0:
        raise TrajectoryError(f"{path}: hinge and base trajectories must have the same points")
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in jt.points])
    q, qd, qdd = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    for i, (hp, bp) in enumerate(zip(jt.points, mj.points, strict=True)):
        if len(hp.positions) != 3 or len(hp.velocities) != 3 or len(hp.accelerations) != 3:
            raise TrajectoryError(f"{path}: hinge trajectory point {i} must have 3 values each")
        if not (bp.transforms and bp.velocities and bp.accelerations):
            raise TrajectoryError(f"{path}: base trajectory point {i} lacks transform or twists")
        q[i, 3:], qd[i, 3:], qdd[i, 3:] = hp.positions, hp.velocities, hp.accelerations
        tr, v, a = bp.transforms[0], bp.velocities[0], bp.accelerations[0]
        q[i, 0], q[i, 1] = tr.translation.x, tr.translation.y
        q[i, 2] = 2.0 * math.atan2(tr.rotation.z, tr.rotation.w)
        qd[i, :3] = (v.linear.x, v.linear.y, v.angular.z)
        qdd[i, :3] = (a.linear.x, a.linear.y, a.angular.z)
    q[:, 3:] += zero
    psi0 = (q[0, 2] + math.pi) % (2 * math.pi) - math.pi
    q[:, 2] = np.unwrap(q[:, 2]) + (psi0 - q[0, 2])
    dt = np.diff(t)
    rate = float(np.round(1.0 / dt.mean(), 9)) if dt.size and np.allclose(dt, dt.mean()) else None
    if rate is None and dt.size > 1 and np.allclose(dt[:-1], dt[0]) and dt[-1] <= dt[0] + 1e-9:
        rate = float(np.round(1.0 / dt[0], 9))  # a uniform grid closed at the exact end
    minus = np.full(n, -1, dtype=np.int64)
    s = Samples(t, q, qd, qdd, None, minus, minus.copy(), (), rate)
    return s, str(jt.header.frame_id)
