"""What a ROS 2 bag shows beside the motion: the planning map as an occupancy grid and the
tiles and the route as RViz markers, built from a plan document (plan.json as a dict).

The grid has ``PIXELS_PER_CELL`` pixels per lattice cell side (0.0495 m at the default
0.297 m cell): a pixel is occupied (100) when a blocked wedge contains its centre (boundary
included: a pixel on a diagonal between a free and a blocked wedge counts as occupied), free
(0) otherwise. Without the plan's free-space mask (``trajectory.free_mask_hex``) no grid is
written.
"""

from __future__ import annotations

import numpy as np

from trajectories.export.ros import GridMap, Marker, Scene

PIXELS_PER_CELL = 6
#: RGBA of each morphology (the plan.png colours).
SHAPE_RGBA = {
    "square": (0.31, 0.47, 0.65, 0.8),
    "triangle": (0.95, 0.56, 0.17, 0.8),
    "rectangle": (0.35, 0.63, 0.31, 0.8),
    "curve": (0.88, 0.34, 0.35, 0.8),
    "parallelogram": (0.69, 0.48, 0.63, 0.8),
}
MAX_LABELS = 400


def free_mask(doc: dict) -> np.ndarray | None:
    """(ny, nx, 4) free wedges of the plan document, or None when it holds no mask."""
    traj = doc.get("trajectory")
    rows = traj.get("free_mask_hex") if isinstance(traj, dict) else None
    grid = doc.get("grid_cells")
    if rows is None or not isinstance(grid, list) or len(grid) != 2:
        return None
    from htetran_opt.files.motion_doc import _free_mask_from_hex

    return _free_mask_from_hex(rows, int(grid[0]), int(grid[1]), "plan.json")


def occupancy(free: np.ndarray, cell_m: float, origin, sub: int = PIXELS_PER_CELL,
              yaw: float = 0.0) -> GridMap:
    """The occupancy grid of a free-wedge mask, ``sub`` pixels per cell side; ``yaw``: the
    lattice's rotation in the map frame about ``origin``."""
    ny, nx, _ = free.shape
    c = (np.arange(sub) + 0.5) / sub - 0.5  # pixel centres relative to the cell centre
    dx, dy = np.meshgrid(c, c)  # (sub, sub): row = y
    tol = 1e-12
    inside = np.stack([dy <= -np.abs(dx) + tol, dx >= np.abs(dy) - tol,
                       dy >= np.abs(dx) - tol, dx <= -np.abs(dy) + tol], axis=-1)  # S E N W
    blocked = ~np.asarray(free, dtype=bool)  # (ny, nx, 4)
    occ = (blocked[:, :, None, None, :] & inside[None, None]).any(axis=-1)  # (ny, nx, sub, sub)
    cells = occ.transpose(0, 2, 1, 3).reshape(ny * sub, nx * sub).astype(np.int8) * 100
    return GridMap(cells, cell_m / sub, (float(origin[0]), float(origin[1])), float(yaw))


def tile_triangles(doc: dict, map_frame: bool = False) -> np.ndarray:
    """(n, 4, 3, 2) vertices of every tile's blocks, in the lattice frame (``map_frame``: turned
    into the map frame, :mod:`htetran_opt.files.frames`)."""
    from htetran_opt.files.frames import frame_of_doc, points
    from htetran_opt.motion.footprint import wedge_vertices

    blocks = np.array([t["blocks"] for t in doc["tiles"]], dtype=np.int64).reshape(-1, 4, 3)
    tri = wedge_vertices(blocks, float(doc["cell_size_m"]), doc["origin"])
    return points(tri, frame_of_doc(doc)) if map_frame else tri


def scene(doc: dict, route_xy: np.ndarray | None = None, region_order=None) -> Scene:
    """The map (when the plan has its mask), every tile (filled, outlined, numbered in visiting
    order) and the route: ``route_xy`` (k, 2), the path driven (e.g. the trajectory's sampled
    x, y), with direction arrows; ``region_order``: the tour whose stops are numbered. All in
    the map frame (plan.json's waypoints are; the blocks and the grid are turned by the
    lattice's yaw)."""
    from htetran_opt.files.frames import frame_of_doc

    tiles = doc["tiles"]
    markers: list[Marker] = []
    if tiles and all("blocks" in t for t in tiles):
        tri = tile_triangles(doc, map_frame=True)
        rgba = np.array([SHAPE_RGBA[t["morphology"]] for t in tiles])
        markers.append(Marker("tiles", 0, "triangles", tri.reshape(-1, 2),
                              colours=np.repeat(rgba, 12, axis=0)))
        edges = tri[:, :, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        markers.append(Marker("tile_edges", 0, "lines", edges, rgba=(0.1, 0.1, 0.1, 1.0),
                              width=0.006, z=0.001))
    order = list(region_order) if region_order is not None else list(doc.get("order", []))
    if order and len(order) <= MAX_LABELS:
        for rank, i in enumerate(order):
            x, y = tiles[i]["waypoint"][:2]
            markers.append(Marker("order", rank, "text", np.array([[x, y]]), (1, 1, 1, 1),
                                  width=0.08, z=0.05, text=str(rank + 1)))
    if route_xy is not None and len(route_xy) > 1:
        xy = _thin(np.asarray(route_xy, dtype=float))
        markers.append(Marker("route", 0, "line_strip", xy, (0.0, 0.0, 0.0, 1.0), width=0.015,
                              z=0.01))
        arrows = _arrows(xy, spacing=float(doc["cell_size_m"]) * 2)
        if len(arrows):
            markers.append(Marker("route_arrows", 0, "arrows", arrows, (0.9, 0.1, 0.1, 1.0),
                                  width=0.012, z=0.02))
    free = free_mask(doc)
    grid = None if free is None else occupancy(free, float(doc["cell_size_m"]), doc["origin"],
                                               yaw=frame_of_doc(doc)[1])
    return Scene(grid, tuple(markers))


def _thin(xy: np.ndarray) -> np.ndarray:
    """Drop points that do not move (rests, turns in place) and collinear runs' interiors."""
    keep = np.r_[True, np.hypot(*np.diff(xy, axis=0).T) > 1e-6]
    xy = xy[keep]
    if len(xy) < 3:
        return xy
    d1, d2 = xy[1:-1] - xy[:-2], xy[2:] - xy[1:-1]
    cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    dot = (d1 * d2).sum(axis=1)
    bend = (cross > 1e-9 * np.hypot(*d1.T) * np.hypot(*d2.T)) | (dot < 0)
    return xy[np.r_[True, bend, True]]


def _arrows(xy: np.ndarray, spacing: float) -> np.ndarray:
    """(2k, 2) tail/head pairs along a polyline, one per leg at its middle and one every
    ``spacing`` metres on long legs, pointing the way it is driven."""
    out = []
    for a, b in zip(xy[:-1], xy[1:], strict=True):
        d = b - a
        n = float(np.hypot(*d))
        if n < 1e-6:
            continue
        u = d / n
        length = min(0.12, 0.5 * n)
        for s in np.linspace(0, n, max(1, int(n // spacing)) + 2)[1:-1]:
            mid = a + u * s
            out += [mid - u * length / 2, mid + u * length / 2]
    return np.array(out).reshape(-1, 2)
