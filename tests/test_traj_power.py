"""Power model: idle-only energy, hand-computed terms, the split into the paper's columns."""

import numpy as np
import pytest

from trajectories import Limits, Loads, PowerModel, Samples, TrajectoryError, build_trajectory
from trajectories import energy as energy_of

LIM = Limits.default()
MODEL = PowerModel()


def test_no_motion_energy_is_idle_times_time():
    n = 301
    t = np.linspace(0.0, 3.0, n)
    q = np.tile([1.0, 2.0, 0.3, 0.1, 0.2, 0.3], (n, 1))
    z = np.zeros((n, 6))
    s = Samples(t, q, z, z, z, np.zeros(n, int), np.zeros(n, int), ("translation",), 100.0)
    r = energy_of(s, Loads.example(), MODEL)
    assert r.energy_J == pytest.approx(MODEL.idle_power_W * 3.0, rel=1e-12)
    assert r.translation_J == pytest.approx(r.energy_J) and r.motion_J == 0.0
    # a planned segment that does not move: zero time, zero energy
    traj = build_trajectory([q[0], q[0]], LIM)
    rt = energy_of(traj, Loads.example(), MODEL)
    assert rt.time_s == 0.0 and rt.energy_J == 0.0
    # a moving trajectory with massless loads costs exactly idle * duration
    traj = build_trajectory([q[0], [2.0, 2.5, 1.0, 0.5, 0.2, 0.3]], LIM)
    r0 = energy_of(traj, Loads(), MODEL)
    assert r0.energy_J == pytest.approx(MODEL.idle_power_W * traj.duration, rel=1e-12)


def test_translation_terms_by_hand():
    m, L = 4.0, 1.2
    loads = Loads(planar=[(m, 1.0)])
    traj = build_trajectory([[0, 0, 0, 0, 0, 0], [L * 0.6, L * 0.8, 0, 0, 0, 0]], LIM)
    r = energy_of(traj, loads, MODEL, rate_hz=2000)
    eta, mu, g = MODEL.drive_efficiency, MODEL.rolling_coefficient, MODEL.gravity
    assert r.rolling_J == pytest.approx(mu * m * g * L / eta, rel=1e-6)
    # positive inertial power only while speeding up: 1/2 m v_peak^2 (cruise at v_max here)
    assert r.inertial_J == pytest.approx(0.5 * m * LIM.planar.velocity**2 / eta, rel=1e-4)
    s = traj.evaluate(np.linspace(0, traj.duration, 200001))
    speed = np.hypot(s.qd[:, 0], s.qd[:, 1])
    along = np.einsum("ij,ij->i", s.qd[:, :2], s.qdd[:, :2]) / np.maximum(speed, 1e-300)
    force = m * along + mu * m * g * (speed > 0)  # traction: inertia plus rolling resistance
    copper = MODEL.copper_coefficient_W_per_N2 * np.trapezoid(force**2, s.t)
    assert r.copper_J == pytest.approx(copper, rel=1e-4)
    assert r.servo_J == 0.0 and r.drive_J == pytest.approx(r.motion_J)
    assert r.idle_J == pytest.approx(MODEL.idle_power_W * traj.duration)
    assert r.translation_J == pytest.approx(r.energy_J)
    assert r.orientation_J == 0.0 and r.transformation_J == 0.0


def test_levers_scale_rotational_loads():
    wp = [[0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]]
    traj = build_trajectory(wp, LIM)
    # without rolling resistance the copper loss is that of the inertial force alone
    model = PowerModel(idle_power_W=0.0, drive_efficiency=1.0)
    bare = PowerModel(idle_power_W=0.0, drive_efficiency=1.0, rolling_coefficient=0.0,
                      turn_friction_coefficient=0.0)
    one = energy_of(traj, Loads(heading=[(1.0, 0.1)]), model, rate_hz=2000)
    two = energy_of(traj, Loads(heading=[(1.0, 0.2)]), model, rate_hz=2000)
    assert one.rolling_J == pytest.approx(0.03 * 9.81 * 0.1 * 1.0, rel=1e-6)
    assert two.rolling_J == pytest.approx(2 * one.rolling_J, rel=1e-9)
    assert two.inertial_J == pytest.approx(4 * one.inertial_J, rel=1e-9)
    c1 = energy_of(traj, Loads(heading=[(1.0, 0.1)]), bare, rate_hz=2000).copper_J
    c2 = energy_of(traj, Loads(heading=[(1.0, 0.2)]), bare, rate_hz=2000).copper_J
    assert c2 == pytest.approx(4 * c1, rel=1e-9) and one.copper_J > c1
    assert one.orientation_J == pytest.approx(one.energy_J)


def test_hinge_servo_terms_by_hand():
    # one hinge swings a 1 kg block at 0.1 m: friction torque mu_s m g r, inertia m r^2
    m, r, dh = 1.0, 0.1, 1.2
    traj = build_trajectory([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, dh, 0]], LIM)
    rep = energy_of(traj, Loads(h2=[(m, r)]), MODEL, rate_hz=4000)
    eta, mu, g = MODEL.servo_efficiency, MODEL.servo_friction_coefficient, MODEL.gravity
    tau_f, inertia = mu * m * g * r, m * r * r
    assert rep.rolling_J == pytest.approx(tau_f * dh / eta, rel=1e-6)
    w_peak = traj.evaluate(np.linspace(0, traj.duration, 20001)).qd[:, 4].max()
    assert rep.inertial_J == pytest.approx(0.5 * inertia * w_peak**2 / eta, rel=1e-4)
    assert rep.hold_J == pytest.approx(MODEL.servo_hold_W * traj.duration, rel=1e-12)
    s = traj.evaluate(np.linspace(0, traj.duration, 200001))
    tau = inertia * s.qdd[:, 4] + tau_f * (s.qd[:, 4] > 0)
    assert rep.copper_J == pytest.approx(MODEL.servo_copper_W_per_Nm2 * np.trapezoid(tau**2, s.t),
                                         rel=1e-3)
    assert rep.drive_J == 0.0 and rep.servo_J == pytest.approx(rep.motion_J)
    assert rep.transformation_J == pytest.approx(rep.energy_J)


def test_sequential_split_by_phase():
    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0.0, 1.0, 0.8, 0.0, 0.0]]
    traj = build_trajectory(wp, LIM)
    r = energy_of(traj, Loads.example(), MODEL)
    tf, ori, tr = traj.segments[0].phases
    P = MODEL.idle_power_W
    assert r.transformation_J > P * tf.duration
    assert r.orientation_J > P * ori.duration
    assert r.translation_J > P * tr.duration
    assert r.translation_J + r.transformation_J + r.orientation_J == pytest.approx(r.energy_J)
    assert r.energy_J == pytest.approx(r.idle_J + r.motion_J)
    assert r.segment_energy_J.sum() == pytest.approx(r.energy_J)
    assert r.segment_time_s.sum() == pytest.approx(traj.duration)


def test_blended_split_sums_and_is_cheaper():
    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0.3, 1.0, 0.8, 0.4, 0.0], [0.9, 0.3, 0.0, 0.0, 0.4, 0.0]]
    seq = energy_of(build_trajectory(wp, LIM), Loads.example(), MODEL)
    bl = energy_of(build_trajectory(wp, LIM, mode="blended"), Loads.example(), MODEL)
    assert bl.time_s < seq.time_s and bl.energy_J < seq.energy_J
    assert bl.translation_J + bl.transformation_J + bl.orientation_J == pytest.approx(bl.energy_J)
    assert min(bl.translation_J, bl.transformation_J, bl.orientation_J) > 0.0
    # same motion work either way (rolling is path-bound), the difference is mostly idle
    assert bl.rolling_J == pytest.approx(seq.rolling_J, rel=1e-3)


def test_samples_and_trajectory_integration_agree():
    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0.3, 1.0, 0.8, 0.4, 0.0], [0.9, 0.3, 0.0, 0.0, 0.4, 0.0]]
    traj = build_trajectory(wp, LIM)
    a = energy_of(traj, Loads.example(), MODEL)
    b = energy_of(traj.sample(100), Loads.example(), MODEL)
    assert b.energy_J == pytest.approx(a.energy_J, rel=0.01)
    assert b.motion_J == pytest.approx(a.motion_J, rel=0.01)
    per_seg = [Loads.example(), Loads()]
    c = energy_of(traj, per_seg, MODEL)
    assert c.segment_energy_J[1] == pytest.approx(MODEL.idle_power_W * traj.segments[1].duration)


def test_power_inputs_validated():
    traj = build_trajectory([[0] * 6, [1, 0, 0, 0, 0, 0]], LIM)
    with pytest.raises(TrajectoryError, match="loads.planar"):
        Loads(planar=[(-1.0, 1.0)])
    with pytest.raises(TrajectoryError, match="loads.h2"):
        Loads(h2=[(1.0, 2.0, 3.0)])
    with pytest.raises(TrajectoryError, match="power_model.idle_power_W"):
        PowerModel(idle_power_W=float("nan"))
    with pytest.raises(TrajectoryError, match="power_model.servo_hold_W"):
        PowerModel(servo_hold_W=-1.0)
    with pytest.raises(TrajectoryError, match=r"power_model.drive_efficiency must be in \(0, 1\]"):
        PowerModel(drive_efficiency=1.5)
    with pytest.raises(TrajectoryError, match="loads has 2 entries"):
        energy_of(traj, [Loads(), Loads()], MODEL)
    with pytest.raises(TrajectoryError, match="loads is missing"):
        energy_of(traj, None, MODEL)
    with pytest.raises(TrajectoryError, match="rate_hz"):
        energy_of(traj, Loads(), MODEL, rate_hz=0)
