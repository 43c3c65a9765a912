"""Occupancy grids (``nav_msgs/OccupancyGrid`` values: -1 unknown, 0..100 % occupied) onto the
robot's lattice, by the same rule as ROS map files (:mod:`htetran_opt.maps.ros`): a wedge is
free only if every grid cell it overlaps is free and known.

Row 0 of the grid is the bottom (the message's ``data`` is row-major from the origin).
"""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.errors import MapError
from htetran_opt.maps.ros import free_pixels, resample
from htetran_opt.maps.workspace import Workspace, _require_free

#: map_server's default: occupancy below 19.6 % is free.
FREE_THRESH = 0.196


def from_occupancy(grid, resolution_m: float, cell_size_m: float, *, origin=(0.0, 0.0),
                   free_thresh: float = FREE_THRESH, name: str = "<occupancy grid>"
                   ) -> Workspace:
    """A workspace from an occupancy grid of ``resolution_m`` metres per grid cell."""
    arr = np.asarray(grid)
    if arr.ndim != 2 or arr.size == 0 or arr.dtype.kind not in "iuf":
        raise MapError(f"{name}: expected a non-empty 2-D array of occupancy values -1..100, "
                       f"got shape {arr.shape} of {arr.dtype}")
    if not (np.isfinite(arr).all() and ((arr == -1) | ((arr >= 0) & (arr <= 100))).all()):
        raise MapError(f"{name}: occupancy values must be -1 (unknown) or 0..100")
    if isinstance(resolution_m, bool) or not isinstance(resolution_m, int | float) or not (
            math.isfinite(resolution_m) and resolution_m > 0):
        raise MapError(f"{name}: resolution must be a positive number of metres, "
                       f"got {resolution_m!r}")
    ox, oy = (float(v) for v in origin)
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise MapError(f"{name}: origin must be finite, got {origin!r}")
    ok = free_pixels(arr.astype(np.float64), negate=False, free_thresh=free_thresh, mode="raw")
    free = resample(ok[::-1], float(resolution_m), cell_size_m, name)  # resample: row 0 on top
    meta = {"source": name, "resolution_m": float(resolution_m), "image_shape": list(arr.shape)}
    return _require_free(Workspace(free, cell_size_m, (ox, oy), name, meta), name)


def from_message(msg, cell_size_m: float, *, name: str = "<OccupancyGrid>") -> Workspace:
    """A workspace from a ``nav_msgs/OccupancyGrid``-like object (``info.width``,
    ``info.height``, ``info.resolution``, ``info.origin.position``, ``data``)."""
    try:
        info = msg.info
        w, h = int(info.width), int(info.height)
        data = np.asarray(msg.data)
        pos = info.origin.position
        origin = (float(pos.x), float(pos.y))
        res = float(info.resolution)
    except (AttributeError, TypeError, ValueError) as exc:
        raise MapError(f"{name}: not an OccupancyGrid-like message ({exc})") from None
    if data.size != w * h:
        raise MapError(f"{name}: data has {data.size} values, expected width x height = "
                       f"{w} x {h}")
    return from_occupancy(data.reshape(h, w), res, cell_size_m, origin=origin, name=name)
