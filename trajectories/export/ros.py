"""What a ROS 2 export is called and what it shows beside the motion: names, frames, topics,
hinge zero offsets, bag storage (:class:`RosConfig`), and the static scene (:class:`Scene`:
an occupancy grid and RViz markers given as plain geometry).

This module knows ROS conventions and DoF names, nothing of tiles: the caller turns its own
world (a map, tiles, a route) into a :class:`GridMap` and :class:`Marker` s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from trajectories.errors import TrajectoryError

#: rosbag2 storage plugins rosbags writes: ``mcap`` (the default since ROS 2 Iron) and
#: ``sqlite3`` (Humble's default).
STORAGES: tuple[str, ...] = ("mcap", "sqlite3")
#: Marker kinds and the visualization_msgs/Marker type each becomes.
MARKER_KINDS: tuple[str, ...] = ("triangles", "lines", "line_strip", "arrows", "text")

_TOPIC_KEYS = ("joint_states", "tf", "cmd_vel", "hinge_trajectory", "base_trajectory", "path",
               "map", "markers")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")


def _ros_name(value: object, what: str, *, topic: bool) -> str:
    """A ROS name: a topic is absolute (``/a/b``); a frame or joint name has no slash prefix."""
    if not isinstance(value, str) or not value:
        raise TrajectoryError(f"{what} must be a non-empty string, got {value!r}")
    body = value[1:] if topic and value.startswith("/") else value
    if (topic and not value.startswith("/")) or not _NAME.match(body):
        kind = "an absolute topic name like /joint_states" if topic else \
            "a name of letters, digits and underscores (a frame id has no leading slash)"
        raise TrajectoryError(f"{what} must be {kind}, got {value!r}")
    return value


@dataclass(frozen=True)
class RosConfig:
    """Names and conventions of a ROS 2 export.

    ``hinge_joints``: joint names of h1, h2, h3 in ``/joint_states`` and the hinge trajectory;
    ``hinge_zero_rad``: the hinge angle each joint calls 0 (exported position = hinge angle -
    zero, so a controller whose zero is the straight chain gets its own values);
    ``map_frame`` / ``base_frame``: the fixed frame and the robot's (``/tf`` map -> base, at
    the pose point with the heading); ``base_joint``: the joint of the base trajectory;
    ``topics``: topic names by key (``joint_states, tf, cmd_vel, hinge_trajectory,
    base_trajectory, path, map, markers``); ``storage``: ``mcap`` or ``sqlite3``.
    """

    hinge_joints: tuple[str, str, str] = ("h1", "h2", "h3")
    hinge_zero_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    map_frame: str = "map"
    base_frame: str = "base_link"
    base_joint: str = "base"
    topics: dict = field(default_factory=lambda: {
        "joint_states": "/joint_states",
        "tf": "/tf",
        "cmd_vel": "/cmd_vel",
        "hinge_trajectory": "/htetran/hinge_trajectory",
        "base_trajectory": "/htetran/base_trajectory",
        "path": "/htetran/base_path",
        "map": "/map",
        "markers": "/htetran/markers",
    })
    storage: str = "mcap"

    def __post_init__(self) -> None:
        if not (isinstance(self.hinge_joints, tuple | list) and len(self.hinge_joints) == 3):
            raise TrajectoryError(f"ros hinge_joints must be 3 names, got {self.hinge_joints!r}")
        for i, n in enumerate(self.hinge_joints):
            _ros_name(n, f"ros hinge_joints[{i}]", topic=False)
        if len(set(self.hinge_joints)) != 3:
            raise TrajectoryError(f"ros hinge_joints must differ, got {list(self.hinge_joints)}")
        z = self.hinge_zero_rad
        if not (isinstance(z, tuple | list) and len(z) == 3 and all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in z)):
            raise TrajectoryError(f"ros hinge_zero_rad must be 3 finite angles, got {z!r}")
        for key in ("map_frame", "base_frame", "base_joint"):
            _ros_name(getattr(self, key), f"ros {key}", topic=False)
        if self.map_frame == self.base_frame:
            raise TrajectoryError(
                f"ros map_frame and base_frame must differ, both {self.map_frame!r}")
        unknown = sorted(set(self.topics) - set(_TOPIC_KEYS))
        if unknown:
            raise TrajectoryError(f"ros topics: unknown key(s) {', '.join(unknown)} "
                                  f"(expected {', '.join(_TOPIC_KEYS)})")
        missing = [k for k in _TOPIC_KEYS if k not in self.topics]
        if missing:
            raise TrajectoryError(f"ros topics: missing {', '.join(missing)}")
        for k in _TOPIC_KEYS:
            _ros_name(self.topics[k], f"ros topics.{k}", topic=True)
        names = [self.topics[k] for k in _TOPIC_KEYS]
        if len(set(names)) != len(names):
            raise TrajectoryError("ros topics must all differ")
        if self.storage not in STORAGES:
            raise TrajectoryError(f"bag storage must be one of {', '.join(STORAGES)}, "
                                  f"got {self.storage!r}")

    def with_storage(self, storage: str) -> RosConfig:
        from dataclasses import replace

        return replace(self, storage=storage)


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid: ``cells`` (height, width) int8 in -1 (unknown), 0..100 (occupied
    percent), row 0 at the bottom; ``resolution`` [m/cell]; ``origin`` (x, y) [m] of the
    lower-left corner of cell (0, 0) in the map frame; ``yaw`` [rad]: the grid's rotation about
    that corner."""

    cells: np.ndarray
    resolution: float
    origin: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        c = np.asarray(self.cells)
        if c.ndim != 2 or c.size == 0:
            raise TrajectoryError(f"grid map cells must be a non-empty 2-D array, got {c.shape}")
        if c.min() < -1 or c.max() > 100:
            raise TrajectoryError("grid map cells must be -1 (unknown) or 0..100")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise TrajectoryError(f"grid map resolution must be > 0, got {self.resolution!r}")


@dataclass(frozen=True, eq=False)
class Marker:
    """One RViz marker in the map frame.

    ``kind``: ``triangles`` (``points`` (3k, 2): filled triangles), ``lines`` (2k points:
    separate segments), ``line_strip`` (a polyline), ``arrows`` (2k points: tail, head of each
    arrow; written as one ARROW marker each, ids counting up from ``id``), ``text`` (``points``
    (1, 2), ``text``). ``rgba`` in 0..1; ``width`` [m]: line width, arrow shaft or text height;
    ``z`` [m]: height above the floor (draw order in RViz).
    """

    ns: str
    id: int
    kind: str
    points: np.ndarray
    rgba: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    width: float = 0.01
    z: float = 0.0
    text: str = ""
    colours: np.ndarray | None = None  # (k, 4) per point (triangles, lines), else None

    def __post_init__(self) -> None:
        if self.kind not in MARKER_KINDS:
            raise TrajectoryError(f"marker {self.ns}/{self.id}: kind must be one of "
                                  f"{', '.join(MARKER_KINDS)}, got {self.kind!r}")
        p = np.asarray(self.points)
        if p.ndim != 2 or p.shape[1] != 2:
            raise TrajectoryError(f"marker {self.ns}/{self.id}: points must be (k, 2)")
        step = {"triangles": 3, "lines": 2, "arrows": 2}.get(self.kind, 1)
        if len(p) % step:
            raise TrajectoryError(f"marker {self.ns}/{self.id}: {self.kind} needs a multiple of "
                                  f"{step} points, got {len(p)}")
        if self.colours is not None and np.shape(self.colours) != (len(p), 4):
            raise TrajectoryError(f"marker {self.ns}/{self.id}: colours must be ({len(p)}, 4)")


@dataclass(frozen=True, eq=False)
class Scene:
    """What the bag shows beside the motion, latched: the map and the markers."""

    grid: GridMap | None = None
    markers: tuple[Marker, ...] = ()
