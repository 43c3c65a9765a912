"""ROS 2 messages of a sampled trajectory and its scene (``rosbags`` types, Humble store).

The per-sample streams are many small messages of a fixed layout: one is serialised with
``rosbags`` and the rest are made by writing each sample's numbers into copies of its bytes
(offsets found by serialising marker values), which is ~100x faster than building message
objects sample by sample and gives byte-identical CDR.
"""

from __future__ import annotations

import struct

import numpy as np

from trajectories.export.ros import GridMap, Marker, RosConfig
from trajectories.sample import Samples

_KINDS = {"triangles": "TRIANGLE_LIST", "lines": "LINE_LIST", "line_strip": "LINE_STRIP",
          "arrows": "ARROW", "text": "TEXT_VIEW_FACING"}


def _split_ns(ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.divmod(np.asarray(ns, dtype=np.int64), 1_000_000_000)


class Builder:
    """Message factory for one :class:`RosConfig`."""

    T_JOINT_STATE = "sensor_msgs/msg/JointState"
    T_TF = "tf2_msgs/msg/TFMessage"
    T_TWIST = "geometry_msgs/msg/TwistStamped"
    T_JT = "trajectory_msgs/msg/JointTrajectory"
    T_MJT = "trajectory_msgs/msg/MultiDOFJointTrajectory"
    T_PATH = "nav_msgs/msg/Path"
    T_GRID = "nav_msgs/msg/OccupancyGrid"
    T_MARKERS = "visualization_msgs/msg/MarkerArray"

    def __init__(self, config: RosConfig):
        from rosbags.typesys import Stores, get_typestore

        self.cfg = config
        self.ts = get_typestore(Stores.ROS2_HUMBLE)
        self.T = self.ts.types

    # ------------------------------------------------------------------ small pieces
    def stamp(self, ns: int):
        return self.T["builtin_interfaces/msg/Time"](sec=int(ns // 1_000_000_000),
                                                      nanosec=int(ns % 1_000_000_000))

    def header(self, ns: int, frame: str | None = None):
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(ns),
                                             frame_id=frame or self.cfg.map_frame)

    def vec(self, x=0.0, y=0.0, z=0.0):
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def quat_yaw(self, yaw: float):
        return self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(yaw / 2)),
                                                      w=float(np.cos(yaw / 2)))

    def pose(self, x: float, y: float, yaw: float = 0.0, z: float = 0.0):
        P = self.T["geometry_msgs/msg/Pose"]
        return P(position=self.T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z)),
                 orientation=self.quat_yaw(yaw))

    def _qos(self, durability: str, depth: int):
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )

        zero = QosTime(0, 0)
        return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
                   getattr(QosDurability, durability), zero, zero, QosLiveliness.AUTOMATIC, zero,
                   False)

    def latched_qos(self):
        """Transient local, reliable, depth 1: a late subscriber (RViz) still gets it."""
        return self._qos("TRANSIENT_LOCAL", 1)

    def stream_qos(self, depth: int):
        return self._qos("VOLATILE", depth)

    # ------------------------------------------------------------------ latched messages
    def whole_trajectory(self, s: Samples, start_ns: int) -> list[tuple[str, str, object]]:
        T, cfg = self.T, self.cfg
        Duration = T["builtin_interfaces/msg/Duration"]
        Transform, Twist = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/Twist"]
        JTP, MJTP = (T["trajectory_msgs/msg/JointTrajectoryPoint"],
                     T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"])
        PoseStamped = T["geometry_msgs/msg/PoseStamped"]
        Vec, Quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        Point, Pose = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Pose"]
        Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
        ns = np.round(np.asarray(s.t) * 1e9).astype(np.int64)
        secs, nsecs = _split_ns(ns)
        asecs, ansecs = _split_ns(ns + start_ns)
        zero = np.asarray(cfg.hinge_zero_rad, dtype=float)
        # row views of contiguous copies: no array is built per point
        hq = np.ascontiguousarray(s.q[:, 3:] - zero)
        hv, ha = np.ascontiguousarray(s.qd[:, 3:]), np.ascontiguousarray(s.qdd[:, 3:])
        q, qd, qdd = s.q[:, :3].tolist(), s.qd[:, :3].tolist(), s.qdd[:, :3].tolist()
        half = 0.5 * s.q[:, 2]
        qz, qw = np.sin(half).tolist(), np.cos(half).tolist()
        header = self.header(start_ns)
        empty = np.zeros(0)
        frame = cfg.map_frame
        hinge_pts, base_pts, poses = [], [], []
        for i, (sec, nsec, asec, ansec) in enumerate(zip(
                secs.tolist(), nsecs.tolist(), asecs.tolist(), ansecs.tolist(), strict=True)):
            (x, y, _), (vx, vy, vz), (ax, ay, az) = q[i], qd[i], qdd[i]
            tfs = Duration(sec=sec, nanosec=nsec)
            hinge_pts.append(JTP(positions=hq[i], velocities=hv[i], accelerations=ha[i],
                                 effort=empty, time_from_start=tfs))
            rot = Quat(x=0.0, y=0.0, z=qz[i], w=qw[i])
            base_pts.append(MJTP(
                transforms=[Transform(translation=Vec(x=x, y=y, z=0.0), rotation=rot)],
                velocities=[Twist(linear=Vec(x=vx, y=vy, z=0.0),
                                  angular=Vec(x=0.0, y=0.0, z=vz))],
                accelerations=[Twist(linear=Vec(x=ax, y=ay, z=0.0),
                                     angular=Vec(x=0.0, y=0.0, z=az))],
                time_from_start=tfs))
            poses.append(PoseStamped(
                header=Header(stamp=Time(sec=asec, nanosec=ansec), frame_id=frame),
                pose=Pose(position=Point(x=x, y=y, z=0.0), orientation=rot)))
        return [
            (cfg.topics["hinge_trajectory"], self.T_JT,
             T[self.T_JT](header=header, joint_names=list(cfg.hinge_joints), points=hinge_pts)),
            (cfg.topics["base_trajectory"], self.T_MJT,
             T[self.T_MJT](header=header, joint_names=[cfg.base_joint], points=base_pts)),
            (cfg.topics["path"], self.T_PATH, T[self.T_PATH](header=header, poses=poses)),
        ]

    def occupancy_grid(self, g: GridMap, start_ns: int):
        T = self.T
        cells = np.asarray(g.cells, dtype=np.int8)
        h, w = cells.shape
        info = T["nav_msgs/msg/MapMetaData"](
            map_load_time=self.stamp(start_ns), resolution=float(g.resolution), width=w,
            height=h, origin=self.pose(g.origin[0], g.origin[1], g.yaw))
        return T[self.T_GRID](header=self.header(start_ns), info=info,
                              data=np.ascontiguousarray(cells).reshape(-1))

    def marker_array(self, markers: tuple[Marker, ...], start_ns: int):
        T = self.T
        M = T["visualization_msgs/msg/Marker"]
        Colour = T["std_msgs/msg/ColorRGBA"]
        Point = T["geometry_msgs/msg/Point"]
        Duration = T["builtin_interfaces/msg/Duration"]
        out = []

        def colour(c) -> object:
            return Colour(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))

        def make(m: Marker, mid: int, pts, kind: str, text: str = ""):
            pts = np.asarray(pts, dtype=float).reshape(-1, 2)
            cols = ([colour(c) for c in m.colours] if m.colours is not None
                    and kind in ("TRIANGLE_LIST", "LINE_LIST") else [])
            if kind == "TEXT_VIEW_FACING":
                pose, points, scale = self.pose(pts[0, 0], pts[0, 1], z=m.z), [], \
                    self.vec(z=m.width)
            else:
                pose = self.pose(0.0, 0.0)
                points = [Point(x=float(x), y=float(y), z=float(m.z)) for x, y in pts]
                if kind == "TRIANGLE_LIST":
                    scale = self.vec(1.0, 1.0, 1.0)
                elif kind == "ARROW":
                    scale = self.vec(m.width, 2.5 * m.width, 3.0 * m.width)
                else:
                    scale = self.vec(m.width)
            return M(header=self.header(start_ns), ns=m.ns, id=mid, type=getattr(M, kind),
                     action=M.ADD, pose=pose, scale=scale, color=colour(m.rgba),
                     lifetime=Duration(sec=0, nanosec=0), frame_locked=False, points=points,
                     colors=cols, texture_resource="", texture=T["sensor_msgs/msg/CompressedImage"](
                         header=self.header(start_ns), format="", data=np.zeros(0, np.uint8)),
                     uv_coordinates=[], text=text, mesh_resource="",
                     mesh_file=T["visualization_msgs/msg/MeshFile"](
                         filename="", data=np.zeros(0, np.uint8)),
                     mesh_use_embedded_materials=False)

        for m in markers:
            kind = _KINDS[m.kind]
            if kind == "ARROW":
                for k in range(len(m.points) // 2):
                    out.append(make(m, m.id + k, m.points[2 * k:2 * k + 2], kind))
            else:
                out.append(make(m, m.id, m.points, kind, m.text))
        return T[self.T_MARKERS](markers=out)

    # ------------------------------------------------------------------ streams
    def _template(self, typ: str, msg_of) -> tuple[bytes, list[int]]:
        """CDR bytes of one message and the byte offset of each of its varying values:
        ``msg_of(values)`` builds the message (values[0], values[1]: the stamp's sec and
        nanosec, then floats), ``msg_of(None)`` says how many values there are. Each value is
        set to a distinct marker and found in the bytes."""
        n = msg_of(None)
        marks = [0x5A5A1234, 987654321] + [1234.5678125 + 1.0625 * k for k in range(n - 2)]
        base = bytes(self.ts.serialize_cdr(msg_of(marks), typ))
        if base[:2] != b"\x00\x01":  # little-endian CDR, which the copies below assume
            raise AssertionError(f"{typ}: unexpected CDR encapsulation {base[:4]!r}")
        offsets = []
        for k, v in enumerate(marks):
            pat = struct.pack("<i" if k == 0 else "<I", v) if k < 2 else struct.pack("<d", v)
            at = base.find(pat)
            if at < 0 or base.find(pat, at + 1) >= 0:
                raise AssertionError(f"{typ}: value {k} not found once in its CDR bytes")
            offsets.append(at)
        return base, offsets

    def streams(self, s: Samples, start_ns: int):
        """``(key, stamp_ns, cdr bytes)`` of /joint_states, /tf and /cmd_vel, in time order."""
        T, cfg = self.T, self.cfg
        n = len(s)
        stamps = np.round(np.asarray(s.t) * 1e9).astype(np.int64) + start_ns
        sec, nsec = _split_ns(stamps)
        psi = s.q[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        # body-frame twist: the planar velocity turned by -psi
        vbx = c * s.qd[:, 0] + sn * s.qd[:, 1]
        vby = -sn * s.qd[:, 0] + c * s.qd[:, 1]
        hinge = s.q[:, 3:] - np.asarray(cfg.hinge_zero_rad, dtype=float)
        Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]

        def hdr(v, frame):
            return Header(stamp=Time(sec=int(v[0]), nanosec=int(v[1])), frame_id=frame)

        def joint_state(v):
            if v is None:
                return 8
            return T[self.T_JOINT_STATE](header=hdr(v, ""), name=list(cfg.hinge_joints),
                                         position=np.array(v[2:5], float),
                                         velocity=np.array(v[5:8], float), effort=np.zeros(0))

        def tf(v):
            if v is None:
                return 6
            ts = T["geometry_msgs/msg/TransformStamped"](
                header=hdr(v, cfg.map_frame), child_frame_id=cfg.base_frame,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=self.vec(v[2], v[3]),
                    rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(v[4]),
                                                                w=float(v[5]))))
            return T[self.T_TF](transforms=[ts])

        def twist(v):
            if v is None:
                return 5
            return T[self.T_TWIST](header=hdr(v, cfg.base_frame), twist=T[
                "geometry_msgs/msg/Twist"](linear=self.vec(v[2], v[3]), angular=self.vec(z=v[4])))

        cols = {
            "joint_states": (self.T_JOINT_STATE, joint_state,
                             np.column_stack([hinge, s.qd[:, 3:]])),
            "tf": (self.T_TF, tf, np.column_stack([s.q[:, :2], np.sin(psi / 2),
                                                   np.cos(psi / 2)])),
            "cmd_vel": (self.T_TWIST, twist, np.column_stack([vbx, vby, s.qd[:, 2]])),
        }
        blobs = {}
        for key, (typ, fn, values) in cols.items():
            base, offs = self._template(typ, fn)
            buf = np.tile(np.frombuffer(base, np.uint8), (n, 1))
            buf[:, offs[0]:offs[0] + 4] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
            buf[:, offs[1]:offs[1] + 4] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
            for k, off in enumerate(offs[2:]):
                buf[:, off:off + 8] = np.ascontiguousarray(values[:, k], dtype="<f8").view(
                    np.uint8).reshape(n, 8)
            blobs[key] = buf
        for i, ts_ in enumerate(stamps.tolist()):
            for key in ("joint_states", "tf", "cmd_vel"):
                yield key, ts_, blobs[key][i].tobytes()
