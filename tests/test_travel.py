"""Obstacle-aware moves: no move of a plan crosses an obstacle."""

import numpy as np
import pytest

from htetran_opt import load_robot, plan
from htetran_opt.travel import points_clear, polyline_length, segments_clear, string_pull
from htetran_opt.workspace import from_text

TWO_ROOMS = """\
....#.....
....#.....
....#.....
....#.....
....#.....
..........
"""


def _brute_segment_clear(ws, a, b, k=4000):
    t = np.linspace(0, 1, k)[:, None]
    return bool(points_clear(ws, a + (b - a) * t).all())


def test_points_on_wedge_boundaries_need_every_touching_wedge_free():
    ws = from_text("J.\n", 1.0)  # cell 0 keeps N and W only
    assert points_clear(ws, np.array([[0.2, 0.5]]))[0]  # inside W
    assert not points_clear(ws, np.array([[0.8, 0.5]]))[0]  # inside E (blocked)
    assert not points_clear(ws, np.array([[0.5, 0.5]]))[0]  # the centre touches all four
    assert not points_clear(ws, np.array([[1.0, 0.5]]))[0]  # cell edge next to blocked E
    assert not points_clear(ws, np.array([[-0.01, 0.5]]))[0]  # off the map


def test_segments_clear_matches_dense_sampling():
    ws = from_text(TWO_ROOMS, 1.0)
    rng = np.random.default_rng(0)
    a = rng.uniform([0, 0], [10, 6], size=(60, 2))
    b = rng.uniform([0, 0], [10, 6], size=(60, 2))
    fast = segments_clear(ws, a, b)
    slow = [_brute_segment_clear(ws, p, q) for p, q in zip(a, b, strict=True)]
    assert fast.tolist() == slow
    assert 0 < fast.sum() < len(fast)


def test_string_pulled_path_is_clear_and_no_longer():
    ws = from_text(TWO_ROOMS, 1.0)
    poly = np.array([[1.5, 3.0], [2.5, 0.5], [4.5, 0.5], [6.5, 0.5], [8.5, 3.0]])
    assert all(segments_clear(ws, poly[:-1], poly[1:]))
    pulled = string_pull(ws, poly)
    assert all(segments_clear(ws, pulled[:-1], pulled[1:]))
    assert polyline_length(pulled) <= polyline_length(poly) + 1e-12
    assert (pulled[0] == poly[0]).all() and (pulled[-1] == poly[-1]).all()


@pytest.mark.parametrize("solver", ["nearest", "nearest+oropt"])
def test_no_move_of_a_plan_crosses_an_obstacle(tmp_path, solver):
    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    p = plan(ws, robot, solver=solver, tiling_method="cpsat", travel="geodesic")
    for m in p.moves:
        pts = (np.array([p.tiles.xy[m.src], p.tiles.xy[m.dst]]) if m.path is None
               else m.path)
        assert np.allclose(pts[0], p.tiles.xy[m.src]) and np.allclose(pts[-1], p.tiles.xy[m.dst])
        assert all(_brute_segment_clear(ws, a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
        assert m.length_m >= m.straight_m - 1e-9
    # the straight-line plan of the same tiling drives through the wall somewhere
    s = plan(ws, robot, solver=solver, tiling_method="cpsat", travel="straight")
    crossing = [m for m in s.moves if not _brute_segment_clear(
        ws, s.tiles.xy[m.src], s.tiles.xy[m.dst])]
    assert all(m.path is None for m in s.moves)
    assert crossing


def test_reported_cost_uses_driven_lengths():
    robot = load_robot()
    ws = from_text(TWO_ROOMS, robot.cell_size_m)
    p = plan(ws, robot, tiling_method="cpsat")
    from htetran_opt.energy import EnergyModel

    model = EnergyModel.build(robot, "paper")
    order = list(p.order)
    straight = model.breakdown(p.tiles, order, True)["translation"]
    factors = [m.length_m / m.straight_m for m in p.moves]
    driven = model.breakdown(p.tiles, order, True, factors)["translation"]
    assert p.cost["translation"] == pytest.approx(driven)
    assert driven > straight
