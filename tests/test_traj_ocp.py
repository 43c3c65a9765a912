"""casadi optimal control: agreement with ruckig, the time-energy curve, the speed setting."""

import numpy as np
import pytest

from trajectories import Limits, Loads, PowerModel, TrajectoryError, build_trajectory, energy
from trajectories.ocp import solve_segment, tradeoff_curve

LIM = Limits.default()
LOADS = Loads.example()
START = [0.0, 0.0, 3.0, 0.0, 0.0, 0.0]
GOALS = [
    [0.6, 0.0, 3.0, 0.0, 0.0, 0.0],  # translation only
    [0.0, 0.0, -2.0, 0.0, 0.0, 0.0],  # heading only, across +-pi
    [0.0, 0.0, 3.0, 1.5, -0.7, 0.3],  # hinges only
    [0.4, 0.3, -3.0, 1.0, 0.5, -0.2],  # everything
]


@pytest.mark.parametrize("mode", ["sequential", "blended"])
@pytest.mark.parametrize("goal", GOALS)
def test_min_time_agrees_with_ruckig(goal, mode):
    r = solve_segment(START, goal, LIM, mode=mode, objective="time")
    ruckig_T = build_trajectory([START, goal], LIM, mode=mode).duration
    assert r.ruckig_duration == pytest.approx(ruckig_T, rel=1e-12)
    assert r.status == "Solve_Succeeded"
    # a grid can only be slower than the exact optimum, and by less than 1 %
    assert ruckig_T * (1 - 1e-6) <= r.duration <= 1.01 * ruckig_T


def test_tradeoff_monotone_without_idle():
    # Without time-bound terms (idle, servo hold, copper loss of the friction forces) the
    # friction work is fixed by the distance and the inertial and copper terms fall as the
    # motion slows down: energy must not increase with T.
    model = PowerModel(idle_power_W=0.0, servo_hold_W=0.0, rolling_coefficient=0.0,
                       turn_friction_coefficient=0.0, servo_friction_coefficient=0.0)
    c = tradeoff_curve(START, GOALS[3], LOADS, LIM, power_model=model, mode="blended")
    assert np.all(np.diff(c.durations_s) > 0)
    assert np.all(np.diff(c.energies_J) <= 1e-6 * c.energies_J[0])
    assert c.energies_J[-1] < 0.9 * c.energies_J[0]
    assert c.ocp_min_duration_s <= 1.01 * c.ruckig_min_duration_s


def test_tradeoff_with_idle_has_motion_part_monotone_and_budget_monotone():
    model = PowerModel(idle_power_W=0.05, servo_hold_W=0.0, rolling_coefficient=0.0,
                       turn_friction_coefficient=0.0, servo_friction_coefficient=0.0)
    c = tradeoff_curve(
        START,
        GOALS[3],
        LOADS,
        LIM,
        power_model=model,
        mode="sequential",
        factors=(1.0, 1.25, 1.6, 2.2, 3.0),
    )
    assert np.all(np.diff(c.motion_J) <= 1e-6 * c.motion_J[0])
    # total energy at fixed T is not monotone (idle grows); its minimum lies inside
    i = int(np.argmin(c.energies_J))
    assert 0 < i < len(c.energies_J) - 1
    # epsilon-constraint (T <= budget): non-increasing in the budget, plateau at the minimum
    budgets = c.durations_s[[0, 1, 2, 4]]
    e = [
        solve_segment(
            START, GOALS[3], LIM, objective="energy", budget=b, loads=LOADS, power_model=model
        ).energy_J
        for b in budgets
    ]
    assert np.all(np.diff(e) <= 1e-6 * e[0])
    # the budget form finds the minimum between the curve's sampled durations: no worse
    # than the best sampled point, and close to it
    assert c.energies_J.min() * 0.95 <= e[-1] <= c.energies_J.min() * (1 + 1e-6)


def test_default_model_time_optimal_is_energy_optimal_at_budget():
    # 5 W idle dominates: under any budget the minimum-energy motion is (nearly) time-optimal.
    r = solve_segment(
        START, GOALS[3], LIM, mode="blended", objective="energy", budget=3.0 * 2.52, loads=LOADS
    )
    assert r.duration <= 1.05 * r.ruckig_duration


def test_speed_with_ocp_method_walks_front():
    model = PowerModel(idle_power_W=0.2)
    wp = [START, GOALS[3], [0.8, 0.3, -3.0, 1.0, 0.5, -0.2]]
    out = []
    for speed in (1.0, 0.8, 0.4):
        tr = build_trajectory(
            wp, LIM, mode="blended", speed=speed, method="ocp", loads=LOADS, power_model=model
        )
        out.append((tr.duration, energy(tr, LOADS, model).energy_J, tr))
    (t1, e1, _), (t2, e2, tr2), (t3, e3, tr3) = out
    assert t1 < t2 <= t3 + 1e-6 and e1 > e2 >= e3 - 1e-6
    s = tr3.sample(500)
    vaj = LIM.dof_limits()
    assert np.hypot(s.qd[:, 0], s.qd[:, 1]).max() <= vaj[0, 0] * (1 + 1e-6)
    assert (np.abs(s.qd[:, 2:]).max(axis=0) <= vaj[2:, 0] * (1 + 1e-6)).all()
    assert (np.abs(s.qdd[:, 2:]).max(axis=0) <= vaj[2:, 1] * (1 + 1e-6)).all()
    assert (np.abs(s.jerk[:, 2:]).max(axis=0) <= vaj[2:, 2] * (1 + 1e-6)).all()
    end = tr3.evaluate([tr3.segments[0].t_end, tr3.duration])
    assert np.abs(end.q[1, :2] - wp[2][:2]).max() < 1e-6 and np.abs(end.qd).max() < 1e-6


def test_ocp_bad_inputs():
    with pytest.raises(TrajectoryError, match="below the minimum time"):
        solve_segment(START, GOALS[0], LIM, objective="energy", duration=0.5, loads=LOADS)
    with pytest.raises(TrajectoryError, match="loads"):
        solve_segment(START, GOALS[0], LIM, objective="energy", duration=5.0)
    with pytest.raises(TrajectoryError, match="nodes"):
        solve_segment(START, GOALS[0], LIM, nodes=1)
    with pytest.raises(TrajectoryError, match="loads"):
        build_trajectory([START, GOALS[0]], LIM, speed=0.5, method="ocp")
