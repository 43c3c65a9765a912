"""Energy model: hand-computed examples for every term and both profiles."""

import math

import numpy as np
import pytest

from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.energy import EnergyModel, wrap_angle
from htetran_opt.model.lattice import BASE_BLOCKS, MORPHOLOGIES, Placement, shape_class
from htetran_opt.model.morphology import kinematic_swings, servo_angles_rad, transformation_table
from htetran_opt.model.paper_tables import INCONSISTENT, LENGTH, RESOLVED, THETA_PI
from htetran_opt.tiling import Tiling
from htetran_opt.tiling.waypoints import tiles_from_tiling

SQ, TRI, RECT, CURVE, PARA = (MORPHOLOGIES.index(m) for m in
                              ("square", "triangle", "rectangle", "curve", "parallelogram"))


def tiles_of(robot, placements):
    """Tiles for hand-made placements on a big empty map (no tiler involved)."""
    ws = Workspace(np.ones((10, 10, 4), dtype=bool), robot.cell_size_m, (1.0, -2.0))
    nx = ws.shape[1]
    wedges = np.array([[(cy * nx + cx) * 4 + d for cx, cy, d in p.blocks] for p in placements])
    t = Tiling(ws, np.array([MORPHOLOGIES.index(p.morphology) for p in placements]),
               np.array([p.rotation for p in placements]),
               np.array([p.offset for p in placements]), wedges, np.zeros(0, int),
               np.ones(len(placements), int))
    return tiles_from_tiling(t)


@pytest.mark.parametrize("profile", ["paper", "kinematic"])
def test_pure_translation(robot, profile):
    tiles = tiles_of(robot, [Placement("square", 0, (3, 3)), Placement("square", 0, (4, 3))])
    e = EnergyModel.build(robot, profile).matrix(tiles)
    assert e[0, 1] == pytest.approx(sum(robot.blocks_kg) * robot.cell_size_m)
    assert e[1, 0] == pytest.approx(e[0, 1])
    assert e[0, 0] == 0


def test_turn_in_place_paper_profile(robot):
    # a square turned by 90° about its cell centre: every block centroid moves by a chord
    # of radius 1/3 cell, and B2 goes from W (3π/2) to S (0): |wrap| = π/2
    tiles = tiles_of(robot, [Placement("square", 0, (3, 3)), Placement("square", 1, (3, 3))])
    model = EnergyModel.build(robot, "paper")
    terms = model.terms(tiles, [0], [1])[:, 0]
    m = sum(robot.blocks_kg)
    assert terms[0] == pytest.approx(m * robot.cell_size_m * math.sqrt(2) / 3)
    assert terms[1] == 0
    assert terms[2] == pytest.approx(m * (robot.l1_m + robot.l2_m) * math.pi / 2)


def test_paper_transformation_square_to_rectangle(robot):
    # Table 1/2, square -> rectangle: B3 7π/4 with l1; B4 (-π, 7π/4) with (l1, l2)
    m1, m2, m3, m4 = robot.blocks_kg
    expected = m3 * 7 * math.pi / 4 * robot.l1_m + m4 * (
        math.pi * robot.l1_m + 7 * math.pi / 4 * robot.l2_m)
    assert transformation_table(robot, "paper-as-printed")[SQ, RECT] == pytest.approx(expected)
    # 7π/4 exceeds the servo limits: the paper profile takes the hinge model's swings
    assert ("square", "rectangle") in RESOLVED
    assert transformation_table(robot, "paper")[SQ, RECT] == pytest.approx(
        transformation_table(robot, "kinematic")[SQ, RECT])


def test_paper_profile_has_no_free_shape_change(robot):
    table = transformation_table(robot, "paper")
    assert np.allclose(np.diag(table), 0)
    assert (table[~np.eye(5, dtype=bool)] > 1e-6).all()
    # the literal reading has exactly the free triangle <-> parallelogram change
    printed = transformation_table(robot, "paper-as-printed")
    free = {(MORPHOLOGIES[i], MORPHOLOGIES[j]) for i, j in np.argwhere(printed == 0)
            if i != j}
    assert free == {("triangle", "parallelogram"), ("parallelogram", "triangle")}


def test_paper_profile_resolves_every_inconsistent_entry(robot):
    paper = transformation_table(robot, "paper")
    printed = transformation_table(robot, "paper-as-printed")
    kin = transformation_table(robot, "kinematic")
    assert set(INCONSISTENT) <= set(RESOLVED)
    b2 = [pair for pair, why in RESOLVED.items() if any("B2" in w for w in why)]
    assert len(b2) == 10  # B2 turns in 10 entries of Table 1
    for src in MORPHOLOGIES:
        for dst in MORPHOLOGIES:
            i, j = MORPHOLOGIES.index(src), MORPHOLOGIES.index(dst)
            theta = THETA_PI[src][dst]
            flat = [abs(a) for v in theta for a in (v if isinstance(v, tuple) else (v,))]
            if (src, dst) in RESOLVED:
                assert paper[i, j] == pytest.approx(kin[i, j]), (src, dst)
            else:  # used as printed: B2 still, every angle within the servo limits
                assert paper[i, j] == pytest.approx(printed[i, j]), (src, dst)
                assert theta[1] == 0 and max(flat) <= 1.5


def test_paper_as_printed_flagged_entries_use_printed_lengths(robot):
    m = robot.blocks_kg
    table = transformation_table(robot, "paper-as-printed")
    # rectangle -> curve: θ on B1 B2 B3, lengths on B1 B2 B4 -> B1 and B2 count only
    expected = m[0] * math.pi / 2 * robot.l2_m + m[1] * 7 * math.pi / 4 * robot.l1_m
    assert table[RECT, CURVE] == pytest.approx(expected)
    # triangle -> parallelogram: θ only on B4, length only on B1 -> nothing
    assert table[TRI, PARA] == 0
    assert set(INCONSISTENT) <= {(s, d) for s in THETA_PI for d in THETA_PI[s]}
    for src in THETA_PI:
        assert set(THETA_PI[src]) == set(LENGTH[src]) == set(MORPHOLOGIES)


def test_kinematic_square_to_curve_swings_b4_about_h3(robot):
    # h3 goes 270° -> 180°: B4 turns π/2 about B3.P, its lever leg·√5/3
    expected = robot.blocks_kg[3] * math.pi / 2 * robot.leg_m * math.sqrt(5) / 3
    assert transformation_table(robot, "kinematic")[SQ, CURVE] == pytest.approx(expected)
    swings, _ = kinematic_swings(robot, "square", "curve")
    assert [(b, round(t, 6)) for b, t, _ in swings] == [(3, round(math.pi / 2, 6))]


def test_kinematic_hinge_moves_end_in_the_destination_shape(robot):
    for src in MORPHOLOGIES:
        for dst in MORPHOLOGIES:
            _, verts = kinematic_swings(robot, src, dst)
            # snap the final vertices back to lattice wedges and compare footprints
            centroids = verts.mean(axis=1) / robot.cell_size_m
            wedges = []
            for c in centroids:
                cx, cy = math.floor(c[0] + 1e-9), math.floor(c[1] + 1e-9)
                local = np.array(c) - (cx, cy)
                offsets = {0: (0.5, 1 / 6), 1: (5 / 6, 0.5), 2: (0.5, 5 / 6), 3: (1 / 6, 0.5)}
                d = min(offsets, key=lambda k: np.hypot(*(local - offsets[k])))
                wedges.append((cx, cy, d))
            assert shape_class(wedges) == shape_class(BASE_BLOCKS[dst]), (src, dst)


def test_kinematic_table_is_zero_on_diagonal_and_positive_elsewhere(robot):
    t = transformation_table(robot, "kinematic")
    assert np.allclose(np.diag(t), 0)
    assert (t[~np.eye(5, dtype=bool)] > 0).all()


def test_servo_angles_inside_ranges(robot):
    angles = np.degrees(servo_angles_rad(robot))
    for i, (lo, hi) in enumerate(robot.hinge_ranges_deg):
        assert ((angles[:, i] >= lo) & (angles[:, i] <= hi)).all()


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert abs(wrap_angle(-3 * math.pi / 2)) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("profile", ["paper", "kinematic"])
def test_matrix_matches_terms_and_breakdown(robot, profile):
    rng = np.random.default_rng(1)
    placements = [Placement(MORPHOLOGIES[rng.integers(5)], int(rng.integers(4)),
                            (int(rng.integers(2, 8)), int(rng.integers(2, 8)))) for _ in range(12)]
    tiles = tiles_of(robot, placements)
    model = EnergyModel.build(robot, profile)
    e = model.matrix(tiles, chunk=5)
    i, j = np.meshgrid(np.arange(12), np.arange(12), indexing="ij")
    assert np.allclose(e, model.terms(tiles, i.ravel(), j.ravel()).sum(0).reshape(12, 12))
    order = rng.permutation(12)
    b = model.breakdown(tiles, order, closed=True)
    tour = sum(e[order[k], order[(k + 1) % 12]] for k in range(12))
    assert b.total == pytest.approx(tour)
    assert b.translation + b.transformation + b.orientation == pytest.approx(tour)
    open_b = model.breakdown(tiles, order, closed=False)
    assert open_b.total == pytest.approx(tour - e[order[-1], order[0]])
