"""Export sampled trajectories to files and read them back.

Formats: ``csv`` (one header comment line with units and frame, then a column header),
``json`` and ``rosbag`` (a ROS 2 bag directory written with ``rosbags``; no ROS install).
"""

from __future__ import annotations

from pathlib import Path

from trajectories.errors import TrajectoryError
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
    samples: Samples, path: str | Path, format: str = "csv", *, frame_id: str = "map"
) -> Path:
    """Write ``samples`` to ``path`` in ``format``; returns the path written."""
    fmt = _check(samples, format)
    p = Path(path)
    if fmt == "csv":
        from trajectories.export.csv import write_csv

        write_csv(samples, p, frame_id=frame_id)
    elif fmt == "json":
        from trajectories.export.json import write_json

        write_json(samples, p, frame_id=frame_id)
    else:
        from trajectories.export.rosbag import write_rosbag

        write_rosbag(samples, p, frame_id=frame_id)
    return p


def read(path: str | Path, format: str | None = None) -> tuple[Samples, str]:
    """Read a file written by :func:`export`; returns (samples, frame_id). ``format`` defaults
    from the path (``.csv``, ``.json``, else a bag directory)."""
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

    return read_rosbag(p)


__all__ = ["FORMATS", "export", "read"]
