"""Exact energy integration (``energy(trajectory, rate_hz=None)``): piece integrals against
dense quadrature, and the report against ever finer sampling of the same trajectory."""

import numpy as np
import pytest

from trajectories import Loads, PowerModel, build_trajectory, energy
from trajectories.integrals import piece_features


def test_piece_integrals_match_dense_quadrature():
    rng = np.random.default_rng(0)
    m = 400
    v, a, j = rng.normal(size=(3, m)) * np.array([[0.5], [1.0], [5.0]])
    h = rng.uniform(0.01, 1.5, m)
    v[:50] = 0.0  # pieces that start at rest, as ruckig's do
    got = piece_features(v, a, j, h)
    t = np.linspace(0.0, 1.0, 200_001)[None, :] * h[:, None]
    w = v[:, None] + t * (a[:, None] + 0.5 * j[:, None] * t)
    al = a[:, None] + j[:, None] * t
    want = np.stack([np.trapezoid(f, t, axis=1) for f in
                     (np.abs(w), np.maximum(al * w, 0.0), al * al)], axis=1)
    np.testing.assert_allclose(got[:, :3], want, rtol=1e-6, atol=1e-7)
    # al sgn(w) is d|w|/dt: its integral is |w| at the end less |w| at the start
    np.testing.assert_allclose(got[:, 3], np.abs(w[:, -1]) - np.abs(w[:, 0]), atol=1e-12)
    # some pieces do change sign inside (the split path is exercised)
    roots = (np.sign(w[:, 0]) != np.sign(w[:, -1])) | (np.sign(al[:, 0]) != np.sign(al[:, -1]))
    assert roots.sum() > 50


@pytest.mark.parametrize("mode", ["sequential", "blended"])
def test_exact_report_is_the_limit_of_sampling(mode):
    rng = np.random.default_rng(1)
    wp = np.zeros((41, 6))
    wp[:, :2] = np.cumsum(rng.choice([0.0, 0.297], size=(41, 2)), axis=0)
    wp[:, 2] = (np.pi / 2) * rng.integers(-2, 2, 41)
    wp[:, 3:] = np.radians(rng.choice([90.0, 180.0, 270.0], size=(41, 3)))
    traj = build_trajectory(wp, mode=mode, pass_through=[True] * 39)
    model = PowerModel()
    exact = energy(traj, Loads.example(), model, rate_hz=None)
    coarse = energy(traj, Loads.example(), model, rate_hz=100)
    fine = energy(traj, Loads.example(), model, rate_hz=4000)
    for f in ("energy_J", "rolling_J", "inertial_J", "copper_J", "translation_J",
              "transformation_J", "orientation_J", "drive_J", "servo_J"):
        e, c, s = getattr(exact, f), getattr(coarse, f), getattr(fine, f)
        assert abs(s - e) <= abs(c - e) + 1e-9  # finer sampling comes closer
        assert s == pytest.approx(e, rel=1e-6)
    np.testing.assert_allclose(exact.segment_motion_J, fine.segment_motion_J, rtol=1e-5,
                               atol=1e-9)
    assert exact.time_s == coarse.time_s and exact.idle_J == coarse.idle_J
