"""Bad input: one-line TrajectoryError messages naming the field or segment."""

import math

import pytest

import trajectories
from trajectories import AxisLimits, Limits, TrajectoryError, build_trajectory
from trajectories.profile import PhaseSpec, RuckigPlanner

WP = [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"velocity": 0.0, "acceleration": 1, "jerk": 1}, "limits.planar.velocity"),
        ({"velocity": 1, "acceleration": -2, "jerk": 1}, "limits.planar.acceleration"),
        ({"velocity": 1, "acceleration": 1, "jerk": math.nan}, "limits.planar.jerk"),
        ({"velocity": "fast", "acceleration": 1, "jerk": 1}, "limits.planar.velocity"),
    ],
)
def test_bad_limit_values(kwargs, field):
    with pytest.raises(TrajectoryError, match=field.replace(".", r"\.")) as e:
        AxisLimits(**kwargs, name="planar")
    assert "\n" not in str(e.value)


def test_missing_limits_fields():
    good = {"velocity": 1, "acceleration": 1, "jerk": 1}
    with pytest.raises(TrajectoryError, match=r"limits\.heading is missing"):
        Limits.from_mapping({"planar": good, "hinge": good})
    with pytest.raises(TrajectoryError, match=r"limits\.hinge\.h2\.jerk is missing"):
        Limits.from_mapping(
            {
                "planar": good,
                "heading": good,
                "hinge": [good, {"velocity": 1, "acceleration": 1}, good],
            }
        )
    lim = Limits.from_mapping({"planar": good, "heading": good, "hinge": good})
    assert lim.hinge[2].velocity == 1.0
    traj = build_trajectory(WP, {"planar": good, "heading": good, "hinge": good})
    assert traj.duration > 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"waypoints": [[0, 0, 0]]}, r"waypoints must have shape \(n, 6\)"),
        ({"waypoints": [[0] * 6, [1, 0, math.nan, 0, 0, 0]]}, r"waypoints\[1\]\.psi"),
        ({"waypoints": []}, "waypoints"),
        ({"mode": "fancy"}, "mode must be one of"),
        ({"speed": 0.0}, r"speed must be in \(0, 1\]"),
        ({"speed": 1.5}, r"speed must be in \(0, 1\]"),
        ({"blend_allowed": [True, False]}, "blend_allowed has 2 entries"),
        ({"method": "magic"}, "method must be one of"),
    ],
)
def test_bad_build_inputs(kwargs, match):
    args = {"waypoints": WP} | kwargs
    wp = args.pop("waypoints")
    with pytest.raises(TrajectoryError, match=match):
        build_trajectory(wp, **args)


@pytest.mark.parametrize("rate", [0, -10, math.inf, "x"])
def test_bad_sample_rate(rate):
    traj = build_trajectory(WP)
    with pytest.raises(TrajectoryError, match="rate_hz"):
        traj.sample(rate)


def test_ruckig_failure_names_segment():
    # Limits are validated up front, so provoke ruckig itself with an impossible axis.
    from trajectories.profile import AxisSpec

    spec = PhaseSpec("translation", None, None, (AxisSpec(0, 1.0, (1.0, 1.0, -1.0), ()),))
    with pytest.raises(TrajectoryError, match=r"segment 7 \(translation\): ruckig failed") as e:
        RuckigPlanner().plan(spec, where="segment 7 (translation): ")
    assert "\n" not in str(e.value)


def test_error_is_value_error_and_package_is_independent():
    assert issubclass(TrajectoryError, ValueError)
    import sys

    src = " ".join(
        open(m.__file__).read()
        for n, m in list(sys.modules.items())
        if n.startswith("trajectories") and getattr(m, "__file__", None)
    )
    assert "import htetran_opt" not in src and "from htetran_opt" not in src
    assert "from solvers" not in src and "import solvers" not in src
    assert trajectories.build_trajectory is build_trajectory
