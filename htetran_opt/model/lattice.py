"""The polyabolo (tetrakis square) lattice, the hinge rule and the five morphologies.

A workspace cell ``(cx, cy)`` of side ``a`` is cut by both diagonals into four wedges,
``d = 0 S, 1 E, 2 N, 3 W``. A wedge is ``(cx, cy, d)``. Coordinates in this module are in
*cell units* (multiply by the cell size and add the map origin for metres).

Every wedge carries a block frame with vertices ``R`` (right angle, the cell centre), ``P``
and ``Q`` (counter-clockwise). The robot's blocks B1..B4 are chained by hinges that join
fixed vertices (DESIGN §3): h1 joins B1.R–B2.R, h2 joins B2.P–B3.Q, h3 joins B3.P–B4.Q.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

S, E, N, W = 0, 1, 2, 3
WEDGE_NAMES = ("S", "E", "N", "W")

#: (hinge, vertex on block i, vertex on block i+1) for hinges h1, h2, h3.
HINGE_RULE = (("R", "R"), ("P", "Q"), ("P", "Q"))
#: B2 (index 1) carries the battery and holds still while the robot changes shape.
BASE_BLOCK = 1
VERTEX_NAMES = ("R", "P", "Q")


def _hinge_chain() -> tuple[tuple[tuple[int, str], ...], tuple[tuple[int, ...], ...]]:
    """From the hinge rule: per hinge, the (block, vertex) it turns about with B2 held still
    (the vertex on B2's side) and the blocks it swings (those on the far side)."""
    pivots, swung = [], []
    for h, (va, vb) in enumerate(HINGE_RULE):  # hinge h joins block h (va) to block h+1 (vb)
        if h < BASE_BLOCK:
            pivots.append((h + 1, vb))
            swung.append(tuple(range(h + 1)))
        else:
            pivots.append((h, va))
            swung.append(tuple(range(h + 1, 4)))
    return tuple(pivots), tuple(swung)


#: Per hinge h1..h3: the (block index, vertex name) it turns about with B2 still, and the
#: block indices it swings (h1 = B2.R swings B1, h2 = B2.P swings B3 and B4, h3 = B3.P swings B4).
HINGE_PIVOTS, SWUNG = _hinge_chain()

MORPHOLOGIES = ("square", "triangle", "rectangle", "curve", "parallelogram")
CHIRAL = {"curve", "parallelogram"}

#: Rotation-0 placement with B1 on S(0, 0): B1..B4 wedges (DESIGN §3 table).
BASE_BLOCKS: dict[str, tuple[tuple[int, int, int], ...]] = {
    "square": ((0, 0, S), (0, 0, W), (0, 0, N), (0, 0, E)),
    "triangle": ((0, 0, S), (0, 0, W), (-1, 0, E), (-1, 0, S)),
    "rectangle": ((0, 0, S), (0, 0, W), (-1, 0, E), (0, -1, N)),
    "curve": ((0, 0, S), (0, 0, W), (0, 0, N), (0, 1, S)),
    "parallelogram": ((0, 0, S), (0, 0, E), (1, 0, W), (1, 0, N)),
}

# Vertices of the S wedge of cell (0, 0); the others are S turned about the cell centre.
_S_VERTS = {"R": (0.5, 0.5), "P": (0.0, 0.0), "Q": (1.0, 0.0)}
_S_CENTROID = (0.5, 1.0 / 6.0)


def _rot90(x: float, y: float, k: int, cx: float = 0.5, cy: float = 0.5) -> tuple[float, float]:
    """Turn point (x, y) by k·90° counter-clockwise about (cx, cy)."""
    dx, dy = x - cx, y - cy
    for _ in range(k % 4):
        dx, dy = -dy, dx
    return cx + dx, cy + dy


def vertex(wedge: tuple[int, int, int], name: str) -> tuple[float, float]:
    """Vertex ``R``, ``P`` or ``Q`` of a wedge, in cell units."""
    cx, cy, d = wedge
    x, y = _rot90(*_S_VERTS[name], d)
    return cx + x, cy + y


def wedge_centroid(wedge: tuple[int, int, int]) -> tuple[float, float]:
    cx, cy, d = wedge
    x, y = _rot90(*_S_CENTROID, d)
    return cx + x, cy + y


#: Centroid offset of each wedge direction inside its cell (cell units), indexed by d.
CENTROID_OFFSETS = np.array([_rot90(*_S_CENTROID, d) for d in range(4)])


def rotate_wedge(wedge: tuple[int, int, int], k: int) -> tuple[int, int, int]:
    """Turn a wedge by k·90° counter-clockwise about the centre of cell (0, 0)."""
    cx, cy, d = wedge
    for _ in range(k % 4):
        cx, cy = -cy, cx
    return cx, cy, (d + k) % 4


def hinge_angles_deg(blocks: tuple[tuple[int, int, int], ...]) -> tuple[int, int, int]:
    """Hinge angles: rotation of B(i+1)'s frame relative to B(i)'s, CCW, in [0, 360)."""
    return tuple((90 * (blocks[i + 1][2] - blocks[i][2])) % 360 for i in range(3))


def hinges_ok(blocks: tuple[tuple[int, int, int], ...]) -> bool:
    """True when consecutive blocks meet at the vertices the hinge rule names."""
    for i, (va, vb) in enumerate(HINGE_RULE):
        pa, pb = vertex(blocks[i], va), vertex(blocks[i + 1], vb)
        if abs(pa[0] - pb[0]) > 1e-9 or abs(pa[1] - pb[1]) > 1e-9:
            return False
    return True


@dataclass(frozen=True)
class Placement:
    """A morphology turned by ``rotation``·90° and shifted by ``offset`` cells."""

    morphology: str
    rotation: int
    offset: tuple[int, int]

    @property
    def blocks(self) -> tuple[tuple[int, int, int], ...]:
        ox, oy = self.offset
        out = []
        for w in BASE_BLOCKS[self.morphology]:
            cx, cy, d = rotate_wedge(w, self.rotation)
            out.append((cx + ox, cy + oy, d))
        return tuple(out)

    @property
    def heading_rad(self) -> float:
        """Direction of the anchor block B2: 90° × its wedge index (S = 0)."""
        return float(np.pi / 2 * self.blocks[1][2])

    @property
    def waypoint(self) -> tuple[float, float]:
        """Centroid of block B2, in cell units."""
        return wedge_centroid(self.blocks[1])


@cache
def placement_table() -> np.ndarray:
    """Relative wedges of all 20 (morphology, rotation) placements anchored at cell (0, 0).

    Returns an int array (20, 4, 3) of (dcx, dcy, d) for B1..B4; row ``4 * m + r`` is
    morphology index ``m`` (order of ``MORPHOLOGIES``) at rotation ``r``.
    """
    rows = []
    for m in MORPHOLOGIES:
        for r in range(4):
            rows.append(Placement(m, r, (0, 0)).blocks)
    return np.array(rows, dtype=np.int64)


def canonical_footprint(wedges) -> tuple:
    """Footprint normalised for translation only (sorted, shifted to min cell)."""
    ws = list(wedges)
    mx = min(w[0] for w in ws)
    my = min(w[1] for w in ws)
    return tuple(sorted((w[0] - mx, w[1] - my, w[2]) for w in ws))


def shape_class(wedges) -> tuple:
    """Footprint normalised for translation and the four rotations (not reflections)."""
    return min(canonical_footprint(rotate_wedge(w, k) for w in wedges) for k in range(4))
