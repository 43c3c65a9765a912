"""Export sampled trajectories to files and read them back.

Formats: ``csv`` (one header comment line with units and frame, then a column header),
``json`` and ``rosbag`` (a ROS 2 bag directory written with ``rosbags``; no ROS install:
``/joint_states``, ``/tf`` and body-frame twist streams, the whole trajectory, and optionally a
latched map and markers; names from a :class:`RosConfig`, mcap or sqlite3 storage).
"""

from __future__ import annotations

from pathlib import Path

from trajectories.errors import TrajectoryError
from trajectories.export.ros import STORAGES, GridMap, Marker, RosConfig, Scene
from trajectories.sample import Samples

FORMATS: tuple[str, ...] = ("csv", "json", "rosbag")


def _check(samples: object, fmt: object) -> str:
    if not isinstance(samples, Samples):
        raise TrajectoryError(f"export needs Samples, got {type(samples).__name__}")
    if len(samples) == 0:
        raise TrajectoryError("samples are empty; nothing to export")
    if fmt not in FORMATS:
        raise TrajectoryError(f"format must be one of {', '.join(FORMATS)}; got {fmt!r}")
    return str(fmt)


def export(
    samples: Samples, path: str | Path, format: str = "csv", *, frame_id: str | None = None,
    ros: RosConfig | None = None, scene: Scene | None = None, storage: str | None = None,
    start_ns: int = 0,
) -> Path:
    """Write ``samples`` to ``path`` in ``format``; returns the path written.

    ``frame_id``: the fixed frame (default ``ros.map_frame``, "map"). For ``rosbag`` only:
    ``ros`` names, ``scene`` (latched map and markers), ``storage`` (``mcap`` or ``sqlite3``,
    default ``ros.storage``) and ``start_ns``, the stamp of t = 0."""
    fmt = _check(samples, format)
    p = Path(path)
    if frame_id is None:
        frame_id = ros.map_frame if ros is not None else "map"
    if fmt == "csv":
        from trajectories.export.csv import write_csv

        write_csv(samples, p, frame_id=frame_id)
    elif fmt == "json":
        from trajectories.export.json import write_json

        write_json(samples, p, frame_id=frame_id)
    else:
        from trajectories.export.rosbag import write_rosbag

        write_rosbag(samples, p, frame_id=frame_id, config=ros, scene=scene, storage=storage,
                     start_ns=start_ns)
    return p


def read(path: str | Path, format: str | None = None, *,
         ros: RosConfig | None = None) -> tuple[Samples, str]:
    """Read a file written by :func:`export`; returns (samples, frame_id). ``format`` defaults
    from the path (``.csv``, ``.json``, else a bag directory); ``ros``: the names a bag was
    written with (adds the hinge zero offsets back; default: found by message type)."""
    p = Path(path)
    fmt = format
    if fmt is None:
        fmt = {".csv": "csv", ".json": "json"}.get(p.suffix.lower(), "rosbag")
    if fmt not in FORMATS:
        raise TrajectoryError(f"format must be one of {', '.join(FORMATS)}; got {fmt!r}")
    if not p.exists():
        raise TrajectoryError(f"{p}: no such file or directory")
    if fmt == "csv":
        from trajectories.export.csv import read_csv

        return read_csv(p)
    if fmt == "json":
        from trajectories.export.json import read_json

        return read_json(p)
    from trajectories.export.rosbag import read_rosbag

    return read_rosbag(p, ros)


__all__ = ["FORMATS", "STORAGES", "GridMap", "Marker", "RosConfig", "Scene", "export", "read"]
