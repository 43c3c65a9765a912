"""What the policy sees of a tile: the 4-D waypoint (x, y, shape, heading), encoded.

Per node: x, y normalised to the unit box (the longer side of the bounding box becomes 1,
aspect kept), the shape index one-hot (5), sin and cos of the heading, and a flag that is 1
for a closed tour and 0 for an open path: ``IN_DIM = 10`` columns. Features with only x, y
(a TSPLIB file) leave shape and heading at zero.

The LSTM encoder reads the nodes in sequence, so the nodes are put in a canonical order
first: rows of (normalised, quantised) y from the bottom, each row by x. ``encode`` returns
that order so tours can be mapped back to the problem's indices.

``rotate`` turns a tileset by quarter turns about its bounding-box centre, positions and
headings together (headings are counter-clockwise angles, as the lattice's wedges S, E, N, W
are 0, π/2, π, 3π/2). Reflections are never used: two morphologies are chiral, so a mirrored
tileset is not a tileset of the robot.
"""

from __future__ import annotations

import numpy as np

from ..errors import ProblemError

N_SHAPES = 5
IN_DIM = 2 + N_SHAPES + 2 + 1
_ROW_BINS = 64  # y quantisation of the canonical order (1/64 of the box side)


def rotate(features: np.ndarray, quarter_turns: int) -> np.ndarray:
    """The features turned by ``quarter_turns`` x 90° counter-clockwise (heading included)."""
    k = int(quarter_turns) % 4
    f = np.array(features, dtype=float, copy=True)
    if k == 0:
        return f
    xy = f[:, :2]
    centre = (xy.min(0) + xy.max(0)) / 2
    d = xy - centre
    for _ in range(k):
        d = np.column_stack([-d[:, 1], d[:, 0]])
    f[:, :2] = d + centre
    if f.shape[1] >= 4:
        f[:, 3] = np.mod(f[:, 3] + k * np.pi / 2, 2 * np.pi)
    return f


def shape_column(features: np.ndarray) -> np.ndarray | None:
    """The shape indices (n,) as integers, None without a shape column; bad values raise."""
    if features.shape[1] < 3:
        return None
    s = features[:, 2]
    r = np.rint(s)
    bad = (np.abs(s - r) > 1e-6) | (r < 0) | (r >= N_SHAPES)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ProblemError(f"features: column 2 must hold shape indices 0..{N_SHAPES - 1}; "
                           f"node {i} has {s[i]!r}")
    return r.astype(np.int64)


def encode(features: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """(n, IN_DIM) float32 inputs in canonical order and that order (canonical -> node)."""
    f = np.asarray(features, dtype=float)
    n = f.shape[0]
    xy = f[:, :2]
    lo = xy.min(0)
    span = float(np.ptp(xy, axis=0).max())
    u = (xy - lo) / (span if span > 0 else 1.0)
    order = np.lexsort((u[:, 0], np.rint(u[:, 1] * _ROW_BINS)))
    out = np.zeros((n, IN_DIM), dtype=np.float32)
    out[:, :2] = u
    shapes = shape_column(f)
    if shapes is not None:
        out[np.arange(n), 2 + shapes] = 1.0
    if f.shape[1] >= 4:
        out[:, 7] = np.sin(f[:, 3])
        out[:, 8] = np.cos(f[:, 3])
    out[:, 9] = 1.0 if closed else 0.0
    return out[order], order


def normalise_cost(cost: np.ndarray) -> np.ndarray:
    """float32 costs divided by the mean nearest-neighbour arc (the policy's cost input)."""
    c = np.asarray(cost, dtype=float)
    n = len(c)
    if n < 2:
        return c.astype(np.float32)
    off = c + np.diag(np.full(n, np.inf))
    scale = float(off.min(1).mean())
    if not scale > 0:
        scale = float(c.sum() / (n * (n - 1)))
    return (c / (scale if scale > 0 else 1.0)).astype(np.float32)
