"""Ruckig profiles: limits, rest at the poses, heading wrap, blending, exact evaluation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruckig import InputParameter, Ruckig, Synchronization
from ruckig import Trajectory as RTraj

from trajectories import AxisLimits, Limits, build_trajectory, wrap_angle
from trajectories.dofs import PSI

LIM = Limits(
    planar=AxisLimits(0.3, 0.5, 2.0),
    heading=AxisLimits(1.0, 2.0, 8.0),
    hinge=(AxisLimits(1.0, 2.0, 10.0), AxisLimits(0.8, 1.5, 6.0), AxisLimits(1.2, 3.0, 12.0)),
)
VAJ = LIM.dof_limits()
TOL = 1e-6

pose = st.tuples(
    st.floats(-2, 2),
    st.floats(-2, 2),
    st.floats(-math.pi, math.pi),
    st.floats(0, 1.5 * math.pi),
    st.floats(0, 1.5 * math.pi),
    st.floats(0, 1.5 * math.pi),
)


def _check_limits(s, vaj=VAJ, rel=TOL):
    planar_v = np.hypot(s.qd[:, 0], s.qd[:, 1])
    planar_a = np.hypot(s.qdd[:, 0], s.qdd[:, 1])
    planar_j = np.hypot(s.jerk[:, 0], s.jerk[:, 1])
    assert planar_v.max() <= vaj[0, 0] * (1 + rel)
    assert planar_a.max() <= vaj[0, 1] * (1 + rel)
    assert planar_j.max() <= vaj[0, 2] * (1 + rel)
    for d in range(2, 6):
        assert np.abs(s.qd[:, d]).max() <= vaj[d, 0] * (1 + rel)
        assert np.abs(s.qdd[:, d]).max() <= vaj[d, 1] * (1 + rel)
        assert np.abs(s.jerk[:, d]).max() <= vaj[d, 2] * (1 + rel)


def _check_rest_at_poses(traj, waypoints):
    for seg in traj.segments:
        s = traj.evaluate([seg.t_start, seg.t_end])
        for i, wp in ((0, waypoints[seg.index]), (1, waypoints[seg.index + 1])):
            d = s.q[i] - np.asarray(wp)
            d[PSI] = wrap_angle(d[PSI])
            assert np.abs(d).max() < 1e-9
            assert np.abs(s.qd[i]).max() < 1e-9
            assert np.abs(s.qdd[i]).max() < 1e-9


@settings(max_examples=25, deadline=None)
@given(st.lists(pose, min_size=2, max_size=4), st.sampled_from(["sequential", "blended"]))
def test_limits_and_rest_random(waypoints, mode):
    traj = build_trajectory(waypoints, LIM, mode=mode)
    s = traj.sample(200.0)
    _check_limits(s)
    _check_rest_at_poses(traj, waypoints)
    # dense check too: 200 Hz may miss a peak, evaluate at every piece boundary +- tiny
    dense = traj.evaluate(np.linspace(0.0, traj.duration, 4001))
    _check_limits(dense)


def test_planar_speed_on_diagonal_not_sqrt2():
    wp = [[0, 0, 0, 0, 0, 0], [3.0, 3.0, 0, 0, 0, 0]]
    s = build_trajectory(wp, LIM).sample(500)
    v = np.hypot(s.qd[:, 0], s.qd[:, 1])
    assert v.max() == pytest.approx(0.3, rel=1e-6)  # reaches the limit, not sqrt(2) * 0.3
    assert np.abs(s.qd[:, 0]).max() == pytest.approx(0.3 / math.sqrt(2), rel=1e-6)
    # straight line: y == x throughout
    assert np.abs(s.q[:, 0] - s.q[:, 1]).max() < 1e-12


def test_heading_short_way_across_pi():
    wp = [[0, 0, 3.0, 0, 0, 0], [0, 0, -3.0, 0, 0, 0]]
    traj = build_trajectory(wp, LIM)
    s = traj.sample(100)
    assert np.all(np.diff(s.q[:, PSI]) >= -1e-12)  # turns counter-clockwise through +pi
    assert s.q[-1, PSI] == pytest.approx(-3.0 + 2 * math.pi)
    assert traj.segments[0].phases[1].kind == "orientation"
    # ruckig's own time for the 0.283 rad turn, not the 6 rad one
    r, inp, tr = Ruckig(1), InputParameter(1), RTraj(1)
    inp.current_position, inp.target_position = [0.0], [2 * math.pi - 6.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0], [2.0], [8.0]
    r.calculate(inp, tr)
    assert traj.duration == pytest.approx(tr.duration, rel=1e-12)


def test_heading_continuous_over_many_turns():
    psis = [0.0, 2.0, -2.5, 2.9, -2.9, 1.0]
    wp = [[0, 0, p, 0, 0, 0] for p in psis]
    s = build_trajectory(wp, LIM).sample(100)
    assert np.abs(np.diff(s.q[:, PSI])).max() < 0.05  # no wrap jumps
    assert wrap_angle(s.q[-1, PSI] - 1.0) == pytest.approx(0.0, abs=1e-12)


def test_sequential_phase_order_and_kinds():
    wp = [[0, 0, 0, 0, 0, 0], [1, 0.5, 1.0, 1.0, 0.5, 0.2]]
    traj = build_trajectory(wp, LIM)
    seg = traj.segments[0]
    assert [p.kind for p in seg.phases] == ["transformation", "orientation", "translation"]
    assert [p.dofs for p in seg.phases] == [(3, 4, 5), (2,), (0, 1)]
    # each phase moves only its own DoFs
    for p in seg.phases:
        s = traj.evaluate(np.linspace(p.t_start, p.t_end, 200))
        still = [d for d in range(6) if d not in p.dofs]
        assert np.abs(s.qd[:, still]).max() == 0.0
    assert seg.duration == pytest.approx(sum(p.duration for p in seg.phases))


def test_blended_faster_and_fallback_recorded():
    wp = [[0, 0, 0, 0, 0, 0], [1, 0.5, 1.0, 1.0, 0.5, 0.2], [2, 0.5, 0.0, 0.0, 0.5, 0.2]]
    seq = build_trajectory(wp, LIM)
    bl = build_trajectory(wp, LIM, mode="blended")
    assert bl.duration < seq.duration
    assert all(s.mode == "blended" and s.fallback_reason is None for s in bl.segments)
    assert bl.segments[0].phases[0].kind == "blended"
    part = build_trajectory(wp, LIM, mode="blended", blend_allowed=[False, True])
    s0, s1 = part.segments
    assert s0.mode == "sequential" and s0.requested_mode == "blended"
    assert "blend_allowed[0]" in s0.fallback_reason
    assert s1.mode == "blended" and s1.fallback_reason is None
    assert s0.duration == pytest.approx(seq.segments[0].duration)
    # blended duration is the slowest DoF's own minimum time (time-synchronised)
    assert bl.segments[0].duration == pytest.approx(max(p.duration for p in seq.segments[0].phases))


def test_piecewise_evaluation_matches_ruckig_at_time():
    r, inp, tr = Ruckig(3), InputParameter(3), RTraj(3)
    inp.current_position = [0.0, 0.0, 0.0]
    inp.target_position = [1.3, -0.4, 0.7]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0, 0.8, 1.2], [2, 1.5, 3], [10, 6, 12]
    inp.synchronization = Synchronization.Phase  # as trajectories plans every phase
    r.calculate(inp, tr)
    wp = [[0, 0, 0, 0, 0, 0], [0, 0, 0, 1.3, -0.4, 0.7]]
    traj = build_trajectory(wp, LIM)
    ph = traj.segments[0].phases[0]
    assert ph.duration == pytest.approx(tr.duration, rel=1e-12)
    ts = np.random.default_rng(1).uniform(0, tr.duration, 300)
    s = traj.evaluate(ts)
    for i, t in enumerate(ts):
        p, v, a = tr.at_time(t)
        assert np.allclose(s.q[i, 3:], p, atol=1e-12)
        assert np.allclose(s.qd[i, 3:], v, atol=1e-12)
        assert np.allclose(s.qdd[i, 3:], a, atol=1e-12)


def test_sampling_grid_and_rest_after_end():
    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0, 0, 0, 0, 0]]
    traj = build_trajectory(wp, LIM)
    s = traj.sample(100)
    assert s.t[0] == 0.0 and s.t[-1] >= traj.duration > s.t[-2]
    assert np.allclose(np.diff(s.t), 0.01)
    assert np.allclose(s.q[-1], wp[-1]) and not s.qd[-1].any()
    assert s.rate_hz == 100.0
    assert (s.segment == 0).all()


def test_no_motion_segment_and_single_pose():
    wp = [[1, 2, 0.5, 0.1, 0.2, 0.3]] * 3
    traj = build_trajectory(wp, LIM, mode="blended")
    assert traj.duration == 0.0 and len(traj.segments) == 2
    s = traj.sample(100)
    assert len(s) == 1 and np.allclose(s.q[0], wp[0])
    one = build_trajectory([wp[0]], LIM)
    assert one.duration == 0.0 and one.segments == ()
    assert np.allclose(one.sample(50).q, [wp[0]])


def test_speed_stretches_and_keeps_rest():
    wp = [[0, 0, 0, 0, 0, 0], [0.6, 0.2, 1.0, 0.5, 0, 0]]
    fast = build_trajectory(wp, LIM)
    slow = build_trajectory(wp, LIM, speed=0.5)
    assert slow.duration == pytest.approx(2 * fast.duration, rel=1e-9)
    assert slow.segments[0].min_duration == pytest.approx(fast.duration)
    _check_limits(slow.sample(200))
    _check_rest_at_poses(slow, wp)
