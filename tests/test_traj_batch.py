"""The batch path of build_trajectory (profiles of all phases at once) gives the trajectory the
per-segment path (one ruckig call per phase) gives."""

import math

import numpy as np
import pytest

from trajectories import AxisLimits, Limits, build_trajectory
from trajectories.batch import plan_phases
from trajectories.profile import AxisSpec, PhaseSpec, RuckigPlanner

LIMS = {
    "shared hinge limits": Limits.default(),
    "per-hinge limits": Limits(
        planar=AxisLimits(0.3, 0.5, 2.0),
        heading=AxisLimits(1.0, 2.0, 8.0),
        hinge=(AxisLimits(1.0, 2.0, 10.0), AxisLimits(0.8, 1.5, 6.0), AxisLimits(1.2, 3.0, 12.0)),
    ),
}
SHAPES = np.radians([[270, 270, 270], [270, 180, 270], [270, 180, 90], [90, 180, 270]])


def _plan(n: int, seed: int) -> np.ndarray:
    """A tour-like walk on a 0.297 m grid: straight stretches of one shape and heading (runs
    the robot may pass without stopping), turns, shape changes, diagonals, repeats."""
    rng = np.random.default_rng(seed)
    steps = np.array([[1, 0], [0, 1], [-1, 0], [1, 1], [2, 0], [0, 0]])
    out = np.zeros((n + 1, 6))
    p, psi, shape, step = np.zeros(2), 0.0, SHAPES[0], steps[0]
    for i in range(n + 1):
        out[i, :2], out[i, 2], out[i, 3:] = p, psi, shape
        if rng.random() < 0.35:  # otherwise keep going straight on
            step = steps[rng.integers(len(steps))]
            psi = (math.pi / 2) * rng.integers(-2, 2)
            shape = SHAPES[rng.integers(len(SHAPES))]
        p = p + 0.297 * step
    return out


def _same(a, b, tol=1e-12):
    assert len(a.segments) == len(b.segments)
    assert a.runs == b.runs
    for sa, sb in zip(a.segments, b.segments, strict=True):
        assert (sa.mode, sa.requested_mode, sa.fallback_reason) == (
            sb.mode, sb.requested_mode, sb.fallback_reason)
        np.testing.assert_array_equal(sa.q_start, sb.q_start)
        np.testing.assert_array_equal(sa.q_goal, sb.q_goal)
        assert sa.t_start == pytest.approx(sb.t_start, abs=tol * max(1.0, sb.t_start))
        assert sa.duration == pytest.approx(sb.duration, abs=tol)
        assert sa.min_duration == pytest.approx(sb.min_duration, abs=tol)
        for pa, pb in zip(sa.phases, sb.phases, strict=True):
            assert (pa.kind, pa.segment, pa.dofs, pa.method) == (pb.kind, pb.segment, pb.dofs,
                                                                 pb.method)
            np.testing.assert_allclose(pa.q_from, pb.q_from, atol=tol)
            np.testing.assert_allclose(pa.q_to, pb.q_to, atol=tol)
            assert pa.duration == pytest.approx(pb.duration, abs=tol)
            for d in pa.pieces:
                ca, cb = pa.pieces[d], pb.pieces[d]
                assert ca.shape == cb.shape, (sa.index, pa.kind, d)
                np.testing.assert_allclose(ca, cb, atol=tol * 10)
    t = np.linspace(0.0, b.duration, 20_000)
    ea, eb = a.evaluate(t), b.evaluate(t)
    for f in ("q", "qd", "qdd", "jerk"):
        np.testing.assert_allclose(getattr(ea, f), getattr(eb, f), atol=1e-9)
    np.testing.assert_array_equal(ea.phase, eb.phase)


@pytest.mark.parametrize("lim", list(LIMS.values()), ids=list(LIMS))
@pytest.mark.parametrize("mode", ["sequential", "blended"])
def test_batch_equals_per_segment(lim, mode):
    wp = _plan(400, seed=3)
    rng = np.random.default_rng(4)
    allowed = (rng.random(400) < 0.8).tolist()
    passing = (rng.random(399) < 0.9).tolist()
    a = build_trajectory(wp, lim, mode=mode, blend_allowed=allowed, pass_through=passing)
    b = build_trajectory(wp, lim, mode=mode, blend_allowed=allowed, pass_through=passing,
                         batch=False)
    assert len(a.runs) >= 10  # the non-stop runs are compared too, in either mode
    assert any(s.fallback_reason for s in a.segments) == (mode == "blended")
    _same(a, b)


def test_batch_without_runs_and_edge_cases():
    wp = _plan(200, seed=5)
    _same(build_trajectory(wp), build_trajectory(wp, batch=False))
    # one pose, a standing still segment, a heading across +-pi
    still = [[0, 0, 3.1, 1, 1, 1], [0, 0, 3.1, 1, 1, 1], [0.5, 0, -3.1, 1, 2, 1]]
    _same(build_trajectory(still), build_trajectory(still, batch=False))
    assert build_trajectory([[0] * 6]).segments == ()


def test_plan_phases_matches_ruckig_and_flags_time_synchronised():
    lim = np.array([[0.3, 0.5, 2.0], [1.0, 2.0, 8.0], [1.0, 2.0, 10.0], [0.8, 1.5, 6.0],
                    [1.2, 3.0, 12.0]])
    rng = np.random.default_rng(0)
    d = rng.normal(size=(600, 5)) * rng.choice([1e-3, 0.05, 0.3, 1.0, 3.0], size=(600, 5))
    d[rng.random((600, 5)) < 0.3] = 0.0
    d[:, 0] = np.abs(d[:, 0])
    got = plan_phases(d, lim)
    planner = RuckigPlanner()
    flagged = 0
    for i in range(d.shape[0]):
        axes = tuple(AxisSpec(g, d[i, g], tuple(lim[g]), ((g, 1.0),)) for g in range(5)
                     if d[i, g] != 0.0)
        if not axes:
            continue
        dur, pieces = planner.plan(PhaseSpec("test", np.zeros(6), np.zeros(6), axes))
        assert got["duration"][i] == pytest.approx(dur, abs=1e-12)
        n = got["n_pieces"][i]
        scaled = []
        for ax in axes:
            mine = got["pieces"][i, :, : n + 1].copy()
            mine[1:] *= got["scale"][i, ax.group]
            mine[1, -1] = ax.delta
            scaled.append(mine)
        same = all(m.shape == p.shape and np.allclose(m, p, atol=1e-12)
                   for m, p in zip(scaled, pieces, strict=True))
        # exact phases are ruckig's profiles; flagged ones ruckig synchronised in time
        assert same == bool(got["exact"][i]), i
        flagged += not got["exact"][i]
    assert flagged > 0


@pytest.mark.parametrize("batch", [True, False])
def test_one_fallback_rule_for_both_paths(batch):
    wp = _plan(12, seed=7)
    allowed = [k % 3 != 1 for k in range(12)]
    blended = build_trajectory(wp, mode="blended", blend_allowed=allowed, batch=batch)
    for k, s in enumerate(blended.segments):
        assert s.requested_mode == "blended"
        if allowed[k]:
            assert (s.mode, s.fallback_reason) == ("blended", None)
        else:
            assert s.mode == "sequential" and s.fallback_reason.startswith(
                f"blend_allowed[{k}] is False")
    seq = build_trajectory(wp, mode="sequential", blend_allowed=allowed, batch=batch)
    assert all((s.mode, s.requested_mode, s.fallback_reason) == ("sequential", "sequential",
                                                                 None) for s in seq.segments)
