"""ROS ``map_server`` maps (YAML + PGM/PNG) resampled onto the robot's lattice.

Rule: a wedge is free only if every pixel it overlaps (with positive area, not merely by
pixel centre) is free and known; unknown pixels count as blocked, and so does any part of a
wedge that falls outside the image. Pixel classes follow map_server: in ``trinary`` and
``scale`` modes the occupancy is p = (255 - v) / 255 (or v / 255 with ``negate: 1``),
free when p < free_thresh; in ``raw`` mode the pixel value v is the occupancy in percent,
free when v <= 100 * free_thresh.

Pixel values are read at the image's own depth: v is scaled to 0..255 from the image's maximum
(1 for 1-bit PBM/PNG, 255 for 8-bit, 65535 for 16-bit PGM/PNG; Pillow already rescales a PGM
of any other maxval to one of these), except in ``raw`` mode, where v is taken as stored.
Colour images use the mean of their colour channels (as map_server does). An alpha channel
marks transparency: a pixel that is not fully opaque is unknown, so blocked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from htetran_opt.errors import MapError
from htetran_opt.limits import MAX_GRID_CELLS, MAX_IMAGE_PIXELS, check_size
from htetran_opt.maps.workspace import Workspace, _require_free

# Overlaps thinner than this (cell units) are rounding, not area: pixel and cell edges that
# coincide in exact arithmetic differ by ~1e-16 in floating point.
_EPS = 1e-9
REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh")


def read_ros_map(yaml_path: str | Path, cell_size_m: float, lattice="origin") -> Workspace:
    """The workspace of a map_server map. ``lattice``: ``origin`` puts lattice point (0, 0) on
    the map's origin with the lattice along the image; ``auto`` searches the offset and
    rotation that keep the most floor (:mod:`htetran_opt.maps.placement`); ``(x, y, yaw)``
    (map frame, metres and radians) or ``"X,Y,YAW"`` (degrees) places it there. A non-zero
    origin yaw turns the image (and the lattice with it) in the map frame."""
    path = Path(yaml_path)
    try:
        meta = yaml.safe_load(_utf8(path, path.read_bytes()))
    except OSError as exc:
        raise MapError(f"{path}: cannot read map file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise MapError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(meta, dict):
        raise MapError(f"{path}: expected a YAML mapping with keys {', '.join(REQUIRED)}")
    for key in REQUIRED:
        if key not in meta:
            raise MapError(f"{path}: missing key '{key}'")
    res = _positive(path, "resolution", meta["resolution"])
    if not math.isfinite(res):
        raise MapError(f"{path}: resolution must be a finite number of metres, got {res!r}")
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3 or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        for v in origin
    ):
        raise MapError(f"{path}: origin must be [x, y, yaw] of finite numbers, got {origin!r}")
    occ = _fraction(path, "occupied_thresh", meta["occupied_thresh"])
    free_t = _fraction(path, "free_thresh", meta["free_thresh"])
    if free_t > occ:
        raise MapError(f"{path}: free_thresh {free_t} is above occupied_thresh {occ}")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"{path}: negate must be 0 or 1, got {negate!r}")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapError(f"{path}: mode must be trinary, scale or raw, got {mode!r}")
    image_path = (path.parent / str(meta["image"])).resolve()
    pixels, opaque = _load_image(image_path, raw=mode == "raw")
    ok = free_pixels(pixels, negate=bool(negate), free_thresh=free_t, mode=mode) & opaque
    from htetran_opt.maps.placement import parse_lattice, place

    lattice = parse_lattice(lattice)
    meta = {"source": str(path), "resolution_m": res, "image_shape": list(pixels.shape),
            "free_pixels": int(ok.sum()), "free_floor_m2": float(ok.sum()) * res * res}
    if lattice == "origin":
        free = resample(ok, res, cell_size_m, where=str(path))
        xy, yaw = (float(origin[0]), float(origin[1])), float(origin[2])
        meta["lattice"] = {"mode": "origin", "origin": list(xy), "yaw_rad": yaw,
                           "yaw_deg": math.degrees(yaw)}
    else:
        free, xy, yaw, meta["lattice"] = place(ok, res, cell_size_m, origin, lattice, str(path))
    ws = Workspace(free, cell_size_m, xy, path.stem, meta, yaw)
    return _require_free(ws, str(path))


def _positive(path, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise MapError(f"{path}: {key} must be a positive number, got {value!r}")
    return float(value)


def _fraction(path, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value <= 1:
        raise MapError(f"{path}: {key} must be a number in [0, 1], got {value!r}")
    return float(value)


def _utf8(path: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MapError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                       f"{exc.start})") from None


#: the largest value of a grey channel, by Pillow image mode
_MAXVAL = {"1": 1, "L": 255, "LA": 255, "La": 255, "P": 255, "PA": 255, "RGB": 255,
           "RGBA": 255, "RGBa": 255, "RGBX": 255, "I;16": 65535, "I;16B": 65535,
           "I;16L": 65535, "I;16N": 65535}


def _load_image(image_path: Path, raw: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(grey values scaled to 0..255 — as stored when ``raw`` —, fully-opaque mask)."""
    from PIL import Image, UnidentifiedImageError

    if not image_path.is_file():
        raise MapError(f"{image_path}: map image not found")
    try:
        with Image.open(image_path) as img:
            w, h = img.size
            check_size(f"image of {w} x {h} pixels", w * h, MAX_IMAGE_PIXELS,
                       where=str(image_path), unit="pixels", error=MapError)
            img.load()
            grey, opaque, maxval = _channels(img, image_path)
    except Image.DecompressionBombError:
        raise MapError(f"{image_path}: image size is above the limit of "
                       f"{MAX_IMAGE_PIXELS:,} pixels") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise MapError(f"{image_path}: corrupt or unreadable image ({exc})") from None
    if grey.ndim != 2 or grey.size == 0:
        raise MapError(f"{image_path}: expected a non-empty grey image, got shape {grey.shape}")
    if not raw and maxval != 255:
        grey = grey * (255.0 / maxval)
    return grey, opaque


def _channels(img, image_path: Path) -> tuple[np.ndarray, np.ndarray, int]:
    mode = img.mode
    if mode in ("P", "PA"):
        img = img.convert("RGBA")
        mode = "RGBA"
    if mode == "I" and img.format in ("PPM", "PNG"):  # 16-bit PGM / PNG in some Pillow versions
        maxval = 65535
    elif mode in _MAXVAL:
        maxval = _MAXVAL[mode]
    else:
        raise MapError(f"{image_path}: unsupported pixel format {mode} (use 1-bit, 8-bit or "
                       "16-bit grey, RGB or RGBA)")
    arr = np.asarray(img)
    if arr.ndim == 3:
        bands = img.getbands()
        alpha = [i for i, b in enumerate(bands) if b in ("A", "a")]
        colour = [i for i, b in enumerate(bands) if b not in ("A", "a", "X")]
        opaque = (arr[..., alpha[0]] >= maxval if alpha
                  else np.ones(arr.shape[:2], dtype=bool))
        grey = arr[..., colour].astype(np.float64).mean(axis=2)
    else:
        opaque = np.ones(arr.shape, dtype=bool)
        grey = arr.astype(np.float64)
        if grey.size and grey.max() > maxval:
            raise MapError(f"{image_path}: pixel value {grey.max():g} above the image's "
                           f"maximum {maxval}")
    return grey, opaque, maxval


def free_pixels(pixels: np.ndarray, *, negate: bool, free_thresh: float, mode: str) -> np.ndarray:
    """Bool image (row 0 = top) of pixels that are free and known."""
    if mode == "raw":
        return (pixels >= 0) & (pixels <= 100 * free_thresh)
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    return p < free_thresh


def resample(ok: np.ndarray, res_m: float, cell_m: float, where: str = "map") -> np.ndarray:
    """Free wedges (ny, nx, 4) from a free-pixel image (row 0 = top) of pixel size res_m."""
    rows, cols = ok.shape
    fx, fy = cols * res_m / cell_m, rows * res_m / cell_m
    if not (math.isfinite(fx) and math.isfinite(fy)):
        raise MapError(f"{where}: resolution {res_m} makes an infinite lattice")
    check_size(f"lattice of {fx:.0f} x {fy:.0f} cells", fx * fy, MAX_GRID_CELLS,
               where=where, unit="cells", error=MapError)
    nx = int(math.floor(fx + 1e-9))
    ny = int(math.floor(fy + 1e-9))
    free = np.ones((max(ny, 0), max(nx, 0), 4), dtype=bool)
    if nx == 0 or ny == 0:
        return free
    bad_r, bad_c = np.nonzero(~ok)
    if len(bad_r) == 0:
        return free
    s = res_m / cell_m  # pixel side in cell units
    x0 = bad_c * s
    y0 = (rows - 1 - bad_r) * s  # bottom edge of the pixel, image row 0 is the top
    span = int(math.ceil(s)) + 1
    for dx in range(span):
        for dy in range(span):
            cx = np.floor(x0).astype(np.int64) + dx
            cy = np.floor(y0).astype(np.int64) + dy
            inside = (cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)
            u0, v0 = x0 - cx, y0 - cy  # pixel square in the cell's local frame
            for d in range(4):
                hit = inside & _square_hits_wedge(u0, v0, s, d)
                free[cy[hit], cx[hit], d] = False
    return free


def _square_hits_wedge(u0, v0, s, d):
    """Does the square [u0, u0+s] x [v0, v0+s] overlap wedge d of the unit cell (area > 0)?

    Turn the square by -d·90° about the cell centre so the wedge becomes S, then apply the
    separating-axis test on the axes x, y, x - y and x + y with strict inequalities.
    """
    u1, v1 = u0 + s, v0 + s
    for _ in range(d):  # rotate -90°: (x, y) -> (y, 1 - x) about (0.5, 0.5)
        u0, v0, u1, v1 = v0, 1 - u1, v1, 1 - u0
    e = _EPS
    return (
        (u1 > e) & (u0 < 1 - e) & (v1 > e) & (v0 < 0.5 - e)
        & (u1 - v0 > e) & (u0 - v1 < 1 - e) & (u1 + v1 > e) & (u0 + v0 < 1 - e)
    )
