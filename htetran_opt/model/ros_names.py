"""The ``[ros]`` section of the robot description: what the ROS 2 export calls things.

Joint names of the hinges, the hinge angle each joint calls zero, the fixed and the robot's
frame, the base joint, topic names (``[ros.topics]``) and the bag storage. Checked here, with
the file named in every error; :meth:`RosNames.config` gives the
:class:`trajectories.export.ros.RosConfig` the bag writer takes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from htetran_opt.errors import RobotConfigError

_KEYS = ("hinge_joints", "hinge_zero_deg", "map_frame", "base_frame", "base_joint",
         "bag_storage", "topics")


def _default_topics() -> tuple[tuple[str, str], ...]:
    from trajectories.export.ros import RosConfig

    return tuple(RosConfig().topics.items())


@dataclass(frozen=True)
class RosNames:
    """Names and conventions of the ROS 2 export (hashable: the robot is a cache key)."""

    hinge_joints: tuple[str, str, str] = ("h1", "h2", "h3")
    hinge_zero_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    map_frame: str = "map"
    base_frame: str = "base_link"
    base_joint: str = "base"
    bag_storage: str = "mcap"
    topics: tuple[tuple[str, str], ...] = field(default_factory=_default_topics)

    @property
    def hinge_zero_rad(self) -> tuple[float, float, float]:
        return tuple(math.radians(v) for v in self.hinge_zero_deg)  # type: ignore[return-value]

    def config(self, storage: str | None = None):
        """The :class:`trajectories.export.ros.RosConfig` of these names."""
        from trajectories.export.ros import RosConfig

        return RosConfig(hinge_joints=self.hinge_joints, hinge_zero_rad=self.hinge_zero_rad,
                         map_frame=self.map_frame, base_frame=self.base_frame,
                         base_joint=self.base_joint, topics=dict(self.topics),
                         storage=storage or self.bag_storage)


def ros_names(where: str, defaults: dict | None, user: object) -> RosNames:
    """Merge the user's ``[ros]`` table over the defaults' and check it."""
    from trajectories.errors import TrajectoryError

    merged = dict(defaults or {})
    merged["topics"] = dict(merged.get("topics") or {})
    if user is not None:
        if not isinstance(user, dict):
            raise RobotConfigError(f"{where}: [ros] must be a table")
        for key, value in user.items():
            if key not in _KEYS:
                raise RobotConfigError(f"{where}: unknown key ros.{key} "
                                       f"(expected one of {', '.join(_KEYS)})")
            if key == "topics":
                if not isinstance(value, dict):
                    raise RobotConfigError(f"{where}: [ros.topics] must be a table")
                merged["topics"].update(value)
            else:
                merged[key] = value
    for key in ("hinge_joints", "hinge_zero_deg"):
        v = merged.get(key, getattr(RosNames, key, None))
        if not isinstance(v, list | tuple) or len(v) != 3:
            raise RobotConfigError(f"{where}: ros.{key} must be a list of 3 values, got {v!r}")
        merged[key] = tuple(v)
    if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
               for v in merged["hinge_zero_deg"]):
        raise RobotConfigError(f"{where}: ros.hinge_zero_deg must be 3 finite angles [deg], "
                               f"got {list(merged['hinge_zero_deg'])}")
    merged["hinge_zero_deg"] = tuple(float(v) for v in merged["hinge_zero_deg"])
    topics = merged.pop("topics")
    base = dict(_default_topics())
    base.update(topics)
    try:
        names = RosNames(**merged, topics=tuple(base.items()))
        names.config()  # every name and the storage checked by the writer's own rules
    except TrajectoryError as exc:
        raise RobotConfigError(f"{where}: [ros] {exc}") from None
    except TypeError as exc:  # pragma: no cover - keys are checked above
        raise RobotConfigError(f"{where}: [ros] {exc}") from None
    return names
