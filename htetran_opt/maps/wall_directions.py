"""The dominant wall directions of an occupancy image, as candidate lattice yaws.

Peaks of a gradient-magnitude-weighted histogram of edge orientations modulo 90° over the
blurred image (a staircase edge reads as its true direction), refined by the weighted circular
mean near each peak.
"""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.maps.pixel_wedges import FloorImage


def _gradients(img: FloorImage, border: int = 3):
    """Magnitudes and directions of the blurred image's gradients, ``border`` pixels off its
    edge (a window's edge is not a wall)."""
    f = _blur(img.pad.astype(np.float32), 2)  # a staircase edge reads as its true direction
    gx = (f[:-2, 2:] + 2 * f[1:-1, 2:] + f[2:, 2:]) - (f[:-2, :-2] + 2 * f[1:-1, :-2] + f[2:, :-2])
    gy = (f[2:, :-2] + 2 * f[2:, 1:-1] + f[2:, 2:]) - (f[:-2, :-2] + 2 * f[:-2, 1:-1] + f[:-2, 2:])
    m = np.hypot(gx, gy)
    if border:
        m[:border], m[-border:], m[:, :border], m[:, -border:] = 0, 0, 0, 0
    sel = m > 0
    return m[sel].astype(np.float64), np.arctan2(gy[sel], gx[sel]).astype(np.float64)


def dominant_yaws(img, k: int = 2, min_share: float = 0.1) -> list[float]:
    """Up to ``k`` dominant wall directions [rad, in [-π/4, π/4)] of the image (or of a list
    of windows of it): peaks of the gradient-magnitude-weighted histogram of edge orientations
    modulo 90° (1° bins, smoothed), refined by the weighted circular mean near each peak."""
    parts = [_gradients(i) for i in (img if isinstance(img, list | tuple) else [img])]
    w = np.concatenate([p[0] for p in parts])
    phi = np.concatenate([p[1] for p in parts])
    if len(w) == 0:
        return []
    folded = np.mod(phi, math.pi / 2)  # [0, 90°)
    bins = np.floor(np.degrees(folded)).astype(np.int64) % 90
    hist = np.bincount(bins, weights=w, minlength=90)
    smooth = sum(np.roll(hist, s) * wt for s, wt in ((-2, 1), (-1, 2), (0, 3), (1, 2), (2, 1)))
    total = smooth.sum()
    out: list[float] = []
    for b in np.argsort(-smooth, kind="stable"):
        if len(out) >= k or smooth[b] < min_share * total:
            break
        centre = math.radians(b + 0.5)
        if any(angle_gap(centre, y) < math.radians(6) for y in out):
            continue
        near = np.abs(_wrap90(folded - centre)) < math.radians(5)
        z = np.sum(w[near] * np.exp(4j * folded[near]))
        out.append(float(_wrap90(np.angle(z) / 4)))
    return out


def _blur(f: np.ndarray, r: int) -> np.ndarray:
    """Two passes of a (2r+1)² box filter (edges clamped), via cumulative sums."""
    for _ in range(2):
        for axis in (0, 1):
            g = np.pad(f, [(r + 1, r) if a == axis else (0, 0) for a in (0, 1)], mode="edge")
            c = np.cumsum(g, axis=axis, dtype=np.float64)
            n = f.shape[axis]
            hi = np.take(c, np.arange(2 * r + 1, 2 * r + 1 + n), axis=axis)
            lo = np.take(c, np.arange(0, n), axis=axis)
            f = ((hi - lo) / (2 * r + 1)).astype(np.float32)
    return f


def _wrap90(a):
    """Angle(s) modulo 90°, into [-45°, 45°)."""
    q = math.pi / 2
    return np.mod(np.asarray(a) + q / 2, q) - q / 2


def angle_gap(a: float, b: float) -> float:
    """|a - b| modulo 90° [rad]."""
    return abs(float(_wrap90(a - b)))
