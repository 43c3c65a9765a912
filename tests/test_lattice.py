"""Geometry: the DESIGN §3 table rebuilt from the hinge rule, placements, waypoints."""

import itertools
import math

import numpy as np
import pytest

from htetran_opt.model.lattice import (
    BASE_BLOCKS,
    CHIRAL,
    MORPHOLOGIES,
    Placement,
    canonical_footprint,
    hinge_angles_deg,
    hinges_ok,
    placement_table,
    rotate_wedge,
    shape_class,
    vertex,
    wedge_centroid,
)

DESIGN_TABLE = {  # DESIGN §3, typed in by hand: B1..B4 and h1, h2, h3
    "square": ("S(0,0) W(0,0) N(0,0) E(0,0)", (270, 270, 270)),
    "triangle": ("S(0,0) W(0,0) E(-1,0) S(-1,0)", (270, 180, 270)),
    "rectangle": ("S(0,0) W(0,0) E(-1,0) N(0,-1)", (270, 180, 90)),
    "curve": ("S(0,0) W(0,0) N(0,0) S(0,1)", (270, 270, 180)),
    "parallelogram": ("S(0,0) E(0,0) W(1,0) N(1,0)", (90, 180, 270)),
}


def _parse(text):
    out = []
    for tok in text.split():
        d = "SENW".index(tok[0])
        cx, cy = (int(v) for v in tok[2:-1].split(","))
        out.append((cx, cy, d))
    return tuple(out)


def _edge_adjacent(a, b):
    va = {tuple(round(c, 9) for c in vertex(a, n)) for n in "RPQ"}
    vb = {tuple(round(c, 9) for c in vertex(b, n)) for n in "RPQ"}
    return len(va & vb) >= 2


def _connected(blocks):
    seen, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for j in range(len(blocks)):
            if j not in seen and _edge_adjacent(blocks[i], blocks[j]):
                seen.add(j)
                todo.append(j)
    return len(seen) == len(blocks)


def _chains_from_hinge_rule():
    """Every chain B1..B4 with B1 on S(0,0) whose hinges meet as the rule says."""
    near = [(x, y, d) for x in range(-3, 4) for y in range(-3, 4) for d in range(4)]
    b1 = (0, 0, 0)
    chains = []
    for b2, b3, b4 in itertools.product(near, repeat=3):
        blocks = (b1, b2, b3, b4)
        if len(set(blocks)) == 4 and hinges_ok(blocks) and _connected(blocks):
            chains.append(blocks)
    return chains


def test_design_table_is_rebuilt_from_the_hinge_rule():
    chains = _chains_from_hinge_rule()
    found = {}
    for chain in chains:
        cls = shape_class(chain)
        found.setdefault(cls, []).append(chain)
    # the five paper morphologies plus the 3-armed star, which is no paper shape
    assert len(found) == 6
    for shape, (blocks_text, angles) in DESIGN_TABLE.items():
        blocks = _parse(blocks_text)
        assert BASE_BLOCKS[shape] == blocks
        # exactly one configuration per placement of B1, and it is the table's
        assert found[shape_class(blocks)] == [blocks]
        assert hinge_angles_deg(blocks) == angles
    star = [c for cls, cs in found.items() for c in cs
            if cls not in {shape_class(BASE_BLOCKS[m]) for m in MORPHOLOGIES}]
    assert len(star) == 1 and hinge_angles_deg(star[0]) == (180, 270, 180)


def test_wedge_vertices_and_centroids():
    assert vertex((0, 0, 0), "R") == (0.5, 0.5)
    assert vertex((0, 0, 0), "P") == (0.0, 0.0)
    assert vertex((0, 0, 0), "Q") == (1.0, 0.0)
    assert vertex((0, 0, 1), "P") == pytest.approx((1.0, 0.0))
    expected = {0: (0.5, 1 / 6), 1: (5 / 6, 0.5), 2: (0.5, 5 / 6), 3: (1 / 6, 0.5)}
    for d, c in expected.items():
        assert wedge_centroid((2, 3, d)) == pytest.approx((2 + c[0], 3 + c[1]))


@pytest.mark.parametrize("shape", MORPHOLOGIES)
def test_rotations_keep_hinges_and_chirality(shape):
    base = BASE_BLOCKS[shape]
    for k in range(4):
        blocks = tuple(rotate_wedge(w, k) for w in base)
        assert hinges_ok(blocks)
        assert hinge_angles_deg(blocks) == hinge_angles_deg(base)
    mirrored = tuple((-x, y, {0: 0, 1: 3, 2: 2, 3: 1}[d]) for x, y, d in base)
    mirror_cls = shape_class(mirrored)
    if shape in CHIRAL:
        assert mirror_cls != shape_class(base)
        assert all(mirror_cls != shape_class(BASE_BLOCKS[m]) for m in MORPHOLOGIES)
    else:
        assert mirror_cls == shape_class(base)


def test_placement_table_matches_placements():
    table = placement_table()
    assert table.shape == (20, 4, 3)
    for m, shape in enumerate(MORPHOLOGIES):
        for r in range(4):
            assert tuple(map(tuple, table[4 * m + r])) == Placement(shape, r, (0, 0)).blocks


def test_placements_are_distinct_footprints_except_symmetric_shapes():
    # square: 4 rotations, one footprint; parallelogram: 180° symmetric about a cell centre,
    # 2 footprints; the rectangle's centre of symmetry (1/4, 1/4) is no lattice symmetry
    # point, so its 4 rotations are 4 different footprints.
    counts = {shape: len({canonical_footprint(Placement(shape, r, (0, 0)).blocks)
                          for r in range(4)}) for shape in MORPHOLOGIES}
    assert counts == {"square": 1, "triangle": 4, "rectangle": 4, "curve": 4,
                      "parallelogram": 2}


def test_waypoint_is_b2_centroid_and_heading_is_b2_direction():
    p = Placement("square", 1, (3, 2))
    b2 = p.blocks[1]
    assert p.waypoint == pytest.approx(wedge_centroid(b2))
    assert p.heading_rad == pytest.approx(math.pi / 2 * b2[2])
    assert Placement("square", 0, (0, 0)).heading_rad == pytest.approx(3 * math.pi / 2)
    assert np.isclose(Placement("parallelogram", 0, (0, 0)).heading_rad, math.pi / 2)
