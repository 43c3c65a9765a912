"""ROS 2 bag (rosbag2, sqlite3 storage, metadata version 8) written with ``rosbags``.

Topics (one message each, the whole trajectory; ``header.stamp`` = ``start_ns``, points
at ``time_from_start`` = t):

- ``/htetran/hinge_trajectory``: ``trajectory_msgs/msg/JointTrajectory``, joints h1, h2, h3
  with positions, velocities and accelerations [rad, rad/s, rad/s^2];
- ``/htetran/base_trajectory``: ``trajectory_msgs/msg/MultiDOFJointTrajectory``, joint
  ``base``: transform (x, y, 0; yaw psi as a quaternion), velocities and accelerations as
  twists expressed in the frame ``frame_id`` (linear x, y; angular z = psi rate);
- ``/htetran/base_path``: ``nav_msgs/msg/Path`` of stamped poses in ``frame_id``.

Reading back returns psi unwrapped from its first value wrapped into [-pi, pi) (a quaternion
holds no turn count); segment and phase indices are not stored (-1).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from trajectories.errors import TrajectoryError
from trajectories.sample import Samples

HINGE_TOPIC = "/htetran/hinge_trajectory"
BASE_TOPIC = "/htetran/base_trajectory"
PATH_TOPIC = "/htetran/base_path"
HINGE_JOINTS = ("h1", "h2", "h3")
BASE_JOINT = "base"


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def write_rosbag(samples: Samples, path: Path, *, frame_id: str = "map", start_ns: int = 0) -> None:
    from rosbags.rosbag2 import Writer

    if path.exists():
        raise TrajectoryError(f"{path}: already exists; a bag is written to a new directory")
    ts = _typestore()
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    Duration = T["builtin_interfaces/msg/Duration"]
    Header = T["std_msgs/msg/Header"]
    Vec = T["geometry_msgs/msg/Vector3"]
    Quat = T["geometry_msgs/msg/Quaternion"]
    Point = T["geometry_msgs/msg/Point"]
    Pose = T["geometry_msgs/msg/Pose"]
    PoseStamped = T["geometry_msgs/msg/PoseStamped"]
    Transform = T["geometry_msgs/msg/Transform"]
    Twist = T["geometry_msgs/msg/Twist"]
    JTP = T["trajectory_msgs/msg/JointTrajectoryPoint"]
    JT = T["trajectory_msgs/msg/JointTrajectory"]
    MJTP = T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"]
    MJT = T["trajectory_msgs/msg/MultiDOFJointTrajectory"]
    PathMsg = T["nav_msgs/msg/Path"]

    def stamp(ns: int):
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    # Python floats and precomputed stamps: building ~10 message objects per sample is the
    # cost here, so avoid numpy scalars and repeated conversions inside the loop.
    ns = np.round(np.asarray(samples.t) * 1e9).astype(np.int64)
    secs, nsecs = np.divmod(ns, 1_000_000_000)
    abs_secs, abs_nsecs = np.divmod(ns + start_ns, 1_000_000_000)
    q, qd, qdd = samples.q.tolist(), samples.qd.tolist(), samples.qdd.tolist()
    half = 0.5 * samples.q[:, 2]
    sz, cw = np.sin(half).tolist(), np.cos(half).tolist()
    header = Header(stamp=stamp(start_ns), frame_id=frame_id)
    empty = np.zeros(0)
    hinge_pts, base_pts, poses = [], [], []
    for i, (sec, nsec, asec, ansec) in enumerate(
        zip(secs.tolist(), nsecs.tolist(), abs_secs.tolist(), abs_nsecs.tolist(), strict=True)
    ):
        qi, vi, ai = q[i], qd[i], qdd[i]
        tfs = Duration(sec=sec, nanosec=nsec)
        hinge_pts.append(
            JTP(
                positions=np.array(qi[3:]),
                velocities=np.array(vi[3:]),
                accelerations=np.array(ai[3:]),
                effort=empty,
                time_from_start=tfs,
            )
        )
        rot = Quat(x=0.0, y=0.0, z=sz[i], w=cw[i])
        base_pts.append(
            MJTP(
                transforms=[Transform(translation=Vec(x=qi[0], y=qi[1], z=0.0), rotation=rot)],
                velocities=[
                    Twist(linear=Vec(x=vi[0], y=vi[1], z=0.0), angular=Vec(x=0.0, y=0.0, z=vi[2]))
                ],
                accelerations=[
                    Twist(linear=Vec(x=ai[0], y=ai[1], z=0.0), angular=Vec(x=0.0, y=0.0, z=ai[2]))
                ],
                time_from_start=tfs,
            )
        )
        poses.append(
            PoseStamped(
                header=Header(stamp=Time(sec=asec, nanosec=ansec), frame_id=frame_id),
                pose=Pose(position=Point(x=qi[0], y=qi[1], z=0.0), orientation=rot),
            )
        )
    msgs = [
        (
            HINGE_TOPIC,
            "trajectory_msgs/msg/JointTrajectory",
            JT(header=header, joint_names=list(HINGE_JOINTS), points=hinge_pts),
        ),
        (
            BASE_TOPIC,
            "trajectory_msgs/msg/MultiDOFJointTrajectory",
            MJT(header=header, joint_names=[BASE_JOINT], points=base_pts),
        ),
        (PATH_TOPIC, "nav_msgs/msg/Path", PathMsg(header=header, poses=poses)),
    ]
    with Writer(path, version=8) as writer:
        for topic, typ, msg in msgs:
            conn = writer.add_connection(topic, typ, typestore=ts)
            writer.write(conn, start_ns, ts.serialize_cdr(msg, typ))


def read_rosbag(path: Path) -> tuple[Samples, str]:
    from rosbags.rosbag2 import Reader

    ts = _typestore()
    found: dict[str, object] = {}
    try:
        with Reader(path) as reader:
            for conn, _, raw in reader.messages():
                if conn.topic in (HINGE_TOPIC, BASE_TOPIC, PATH_TOPIC):
                    found[conn.topic] = ts.deserialize_cdr(raw, conn.msgtype)
    except TrajectoryError:
        raise
    except Exception as exc:  # rosbags raises its own hierarchy for unreadable bags
        raise TrajectoryError(f"{path}: not a readable ROS 2 bag ({exc})") from None
    for topic in (HINGE_TOPIC, BASE_TOPIC):
        if topic not in found:
            raise TrajectoryError(f"{path}: topic {topic} is missing")
    jt, mj = found[HINGE_TOPIC], found[BASE_TOPIC]
    if list(jt.joint_names) != list(HINGE_JOINTS):
        raise TrajectoryError(f"{path}: {HINGE_TOPIC} joint_names must be {list(HINGE_JOINTS)}")
    n = len(jt.points)
    if len(mj.points) != n or n == 0:
        raise TrajectoryError(f"{path}: hinge and base trajectories must have the same points")
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in jt.points])
    q = np.zeros((n, 6))
    qd = np.zeros((n, 6))
    qdd = np.zeros((n, 6))
    for i, (hp, bp) in enumerate(zip(jt.points, mj.points, strict=True)):
        if len(hp.positions) != 3 or len(hp.velocities) != 3 or len(hp.accelerations) != 3:
            raise TrajectoryError(f"{path}: {HINGE_TOPIC} point {i} must have 3 values each")
        if not (bp.transforms and bp.velocities and bp.accelerations):
            raise TrajectoryError(f"{path}: {BASE_TOPIC} point {i} lacks transform or twists")
        q[i, 3:], qd[i, 3:], qdd[i, 3:] = hp.positions, hp.velocities, hp.accelerations
        tr, v, a = bp.transforms[0], bp.velocities[0], bp.accelerations[0]
        q[i, 0], q[i, 1] = tr.translation.x, tr.translation.y
        q[i, 2] = 2.0 * math.atan2(tr.rotation.z, tr.rotation.w)
        qd[i, :3] = (v.linear.x, v.linear.y, v.angular.z)
        qdd[i, :3] = (a.linear.x, a.linear.y, a.angular.z)
    psi0 = (q[0, 2] + math.pi) % (2 * math.pi) - math.pi
    q[:, 2] = np.unwrap(q[:, 2]) + (psi0 - q[0, 2])
    dt = np.diff(t)
    rate = float(np.round(1.0 / dt.mean(), 9)) if dt.size and np.allclose(dt, dt.mean()) else None
    minus = np.full(n, -1, dtype=np.int64)
    s = Samples(t, q, qd, qdd, None, minus, minus.copy(), (), rate)
    return s, str(jt.header.frame_id)
