"""Generated occupancy images of offices (walls off the lattice, rooms, doors, furniture), as
ROS ``map_server`` maps: test and benchmark floors for the lattice placement.

The plan is drawn in metres and rasterised by pixel centre (254 free, 0 occupied, 205
unknown outside the building); ``rotate_deg`` turns the whole building in the image, so its
walls no longer run along the pixel axes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

FREE, OCCUPIED, UNKNOWN = 254, 0, 205


def office_rects(seed: int, size_m=(9.0, 6.0), wall_m: float = 0.15, furniture: bool = False):
    """The building box and its occupied rectangles [x0, y0, x1, y1] (metres, building frame).

    A corridor across the middle, rooms above and below it behind walls at random (off-lattice)
    positions, one door per room, a pillar in the corridor; with ``furniture`` also a cabinet
    against the outer wall of most rooms."""
    rng = np.random.default_rng(seed)
    w, h = size_m
    m = 0.25  # the building stands this far inside the image
    box = (m, m, w - m, h - m)
    x0, y0, x1, y1 = box
    t = wall_m
    rects = [(x0, y0, x1, y0 + t), (x0, y1 - t, x1, y1), (x0, y0, x0 + t, y1), (x1 - t, y0, x1, y1)]
    yc = y0 + rng.uniform(0.38, 0.5) * (y1 - y0)
    corridor = rng.uniform(1.2, 1.5)
    bands = ((y0 + t, yc), (yc + corridor, y1 - t))
    door = 0.9
    for lo, hi in bands:
        wall_y = hi if lo == y0 + t else lo  # the wall that faces the corridor
        xs = [x0 + t]
        while x1 - t - xs[-1] > 4.8:  # rooms 2.6-4.2 m wide, the last one at least 2.2 m
            xs.append(xs[-1] + rng.uniform(2.6, min(4.2, x1 - t - xs[-1] - 2.2)))
        xs.append(x1 - t)
        for xa in xs[1:-1]:  # partitions between rooms
            rects.append((xa, lo, xa + t, hi))
        for xa, xb in zip(xs[:-1], xs[1:], strict=True):  # corridor wall with a door
            dx = rng.uniform(xa + 0.3, xb - 0.3 - door)
            ya, yb = (wall_y - t, wall_y) if wall_y == hi else (wall_y, wall_y + t)
            rects += [(xa, ya, dx, yb), (dx + door, ya, xb + t, yb)]
            cabinet = rng.random() < 0.7  # drawn either way: the same seed, the same walls
            cw, cd = rng.uniform(0.5, 1.1), rng.uniform(0.35, 0.55)
            cx = rng.uniform(xa + t + 0.1, xb - cw - 0.1)
            if furniture and cabinet:  # a cabinet against the outer wall
                cy = lo if wall_y == hi else hi - cd
                rects.append((cx, cy, cx + cw, cy + cd))
    px = rng.uniform(x0 + 1.5, x1 - 1.5)  # a pillar in the corridor
    rects.append((px, yc + 0.45, px + 0.3, yc + 0.75))
    return box, rects


def office_image(seed: int = 0, size_m=(9.0, 6.0), res_m: float = 0.05,
                 rotate_deg: float = 0.0, furniture: bool = False) -> np.ndarray:
    """uint8 occupancy image (row 0 = top) of a generated office, optionally turned in the image."""
    box, rects = office_rects(seed, size_m, furniture=furniture)
    w, h = size_m
    th = math.radians(rotate_deg)
    c, s = math.cos(th), math.sin(th)
    if rotate_deg:  # the image grows to hold the turned building
        corners = np.array([[0, 0], [w, 0], [0, h], [w, h]]) - [w / 2, h / 2]
        turned = corners @ np.array([[c, s], [-s, c]])
        iw, ih = turned.max(axis=0) - turned.min(axis=0)
    else:
        iw, ih = w, h
    cols, rows = int(round(iw / res_m)), int(round(ih / res_m))
    xs = (np.arange(cols) + 0.5) * res_m - cols * res_m / 2
    ys = (np.arange(rows)[::-1] + 0.5) * res_m - rows * res_m / 2  # row 0 = top
    gx, gy = np.meshgrid(xs, ys)
    bx = c * gx + s * gy + w / 2  # image point -> building frame (turn back by -rotate_deg)
    by = -s * gx + c * gy + h / 2
    img = np.full((rows, cols), UNKNOWN, dtype=np.uint8)
    inside = (bx >= box[0]) & (bx < box[2]) & (by >= box[1]) & (by < box[3])
    img[inside] = FREE
    for x0, y0, x1, y1 in rects:
        img[(bx >= x0) & (bx < x1) & (by >= y0) & (by < y1)] = OCCUPIED
    return img


def write_ros_map(folder: str | Path, name: str, pixels: np.ndarray, res_m: float,
                  origin=(0.0, 0.0, 0.0)) -> Path:
    """Write ``name.pgm`` and ``name.yaml`` (trinary, map_server thresholds); returns the YAML."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pixels = np.asarray(pixels, dtype=np.uint8)
    h, w = pixels.shape
    (folder / f"{name}.pgm").write_bytes(f"P5\n{w} {h}\n255\n".encode() + pixels.tobytes())
    yaml_path = folder / f"{name}.yaml"
    yaml_path.write_text(
        f"image: {name}.pgm\nresolution: {res_m}\n"
        f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    return yaml_path
