"""The drive pace an objective chooses, and the searches at neighbouring weights: the pace
slows the drive exactly in time, the energy objective drives at the pace that minimises its
energy as driven, plan.json records the pace and rebuilds the same trajectory."""

import json
import subprocess
import sys

import numpy as np
import pytest

import trajectories as tj
from htetran_opt.errors import PlanFileError
from htetran_opt.files.motion_doc import motion_from_doc
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.maps.workspace import from_text
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.kinematics import poses, robot_limits
from htetran_opt.planning.objectives import search_objectives
from htetran_opt.planning.pace import PACES
from htetran_opt.planning.params import ParamsError, PlanParams
from htetran_opt.planning.pipeline import plan

ROOM = """\
........
........
...##...
........
"""


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def ws(robot):
    return from_text(ROOM, robot.cell_size_m, name="room")


@pytest.fixture(scope="module")
def energy_plan(ws, robot):
    return plan(ws, robot, PlanParams(objective="energy", solver="nearest+oropt", seed=0))


def test_pace_slows_the_drive_exactly_and_leaves_shape_changes(robot):
    # a straight drive of three cells, then a shape change in place
    morph = np.array([0, 0, 2])
    xy = np.array([[0.0, 0.0], [3 * robot.cell_size_m, 0.0], [3 * robot.cell_size_m, 0.0]])
    q = poses(morph, xy, np.zeros(3), robot)
    full = tj.build_trajectory(q, robot_limits(robot))
    half = tj.build_trajectory(q, robot_limits(robot, 0.5))
    drive = [s.duration for s in full.segments]
    slow = [s.duration for s in half.segments]
    assert slow[0] == pytest.approx(2 * drive[0], rel=1e-6)
    assert slow[1] == pytest.approx(drive[1], rel=1e-9)
    lim = robot_limits(robot, 0.5).planar
    assert lim.as_tuple() == pytest.approx((0.5 * robot.planar_v_mps,
                                            0.25 * robot.planar_a_mps2,
                                            0.125 * robot.planar_j_mps3))


def test_energy_objective_drives_at_the_pace_of_least_energy(energy_plan):
    pace = energy_plan.params.pace
    assert PACES[-1] <= pace < 1.0

    def energy(p):
        return plan_motion(energy_plan, pace=p).totals().motion_energy_J

    chosen = plan_motion(energy_plan).totals()
    assert chosen.motion_energy_J == pytest.approx(energy(pace), rel=1e-12)
    assert chosen.motion_energy_J < energy(1.0)
    for p in (max(pace - 0.05, PACES[-1]), min(pace + 0.05, 1.0)):
        assert chosen.motion_energy_J <= energy(p) * (1 + 1e-12)


def test_time_and_cost_weight_drive_at_full_pace_and_a_given_pace_is_kept(ws, robot):
    for obj in ("time", "cost-weight"):
        p = plan(ws, robot, PlanParams(objective=obj, solver="nearest+oropt", seed=0))
        assert p.params.pace == 1.0
    given = plan(ws, robot, PlanParams(objective="energy", solver="nearest+oropt", seed=0,
                                       pace=0.7, pose_choice=False))
    assert given.params.pace == 0.7
    assert plan_motion(given).pace == 0.7


def test_plan_json_records_the_pace_and_rebuilds_the_same_trajectory(energy_plan, robot):
    motion = plan_motion(energy_plan)
    doc = json.loads(json.dumps(plan_to_dict(energy_plan, motion)))
    assert doc["pace"] == energy_plan.params.pace == doc["trajectory"]["pace"]
    again = motion_from_doc(doc, robot)
    assert again.totals().report.time_s == pytest.approx(motion.totals().report.time_s,
                                                         rel=1e-9)
    old = dict(doc)
    del old["pace"]  # files written before the pace: full pace
    assert motion_from_doc(old, robot).pace == 1.0
    for bad in (0.0, 2.0, "fast", True):
        with pytest.raises(PlanFileError, match="pace must be a number"):
            motion_from_doc({**doc, "pace": bad}, robot)


def test_searches_run_the_neighbouring_weights_and_keep_one(energy_plan):
    assert search_objectives("energy") == ("energy", "weighted:0.25")
    assert search_objectives("weighted:0.5") == ("weighted:0.5", "weighted:0.25", "weighted:0.75")
    assert search_objectives("time") == ("time", "weighted:0.75")
    assert search_objectives("cost-weight") == ("cost-weight",)
    (rec,) = energy_plan.searches
    assert rec["searches"] == ["energy", "weighted:0.25"]
    assert rec["kept"] in rec["searches"]
    values = dict(zip(rec["searches"], rec["values"], strict=True))
    assert values[rec["kept"]] == min(values.values())
    # the kept tour's value is its motion energy driven at full pace, measured independently
    full = plan_motion(energy_plan, pace=1.0).totals().motion_energy_J
    assert values[rec["kept"]] == pytest.approx(full, rel=1e-9)


@pytest.mark.parametrize("value", [0, 1.5, float("nan"), True, "1"])
def test_bad_pace_values_name_the_field(value):
    with pytest.raises(ParamsError, match="pace"):
        PlanParams(pace=value)
    assert PlanParams.from_mapping({"pace": "auto"}).pace is None
    assert PlanParams.from_mapping({"pace": 0.5}).pace == 0.5


@pytest.mark.parametrize("pace", ["2", "fast"])
def test_cli_refuses_a_bad_pace_in_one_line(tmp_path, pace):
    (tmp_path / "m.txt").write_text("..\n..\n")
    proc = subprocess.run([sys.executable, "-m", "htetran_opt.cli", "plan", str(tmp_path / "m.txt"),
                           "--pace", pace, "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("htetran-opt: error: --pace")


def test_a_search_at_a_neighbouring_weight_without_a_tour_leaves_the_others(ws, robot,
                                                                           monkeypatch):
    import types

    import solvers
    from htetran_opt.planning import pipeline

    calls = []

    def solve(problem, *args, **kw):  # the pipeline's second tour search ends without a tour
        calls.append(problem)
        if len(calls) == 2:
            raise solvers.SolverFailedError("solver 'x' ended without a tour: test")
        return solvers.solve(problem, *args, **kw)

    proxy = types.SimpleNamespace(**{k: getattr(solvers, k) for k in dir(solvers)
                                     if not k.startswith("__")})
    proxy.solve = solve
    monkeypatch.setattr(pipeline, "solvers", proxy)
    p = plan(ws, robot, PlanParams(objective="energy", solver="nearest+oropt", seed=0))
    (rec,) = p.searches
    assert rec["searches"] == ["energy", "weighted:0.25"]
    assert rec["values"][1] is None and rec["kept"] == "energy"
    assert sorted(p.order) == list(range(len(p.tiles)))
    calls.clear()
    calls.append(None)  # the objective's own search failing: no plan, the solver's error
    with pytest.raises(solvers.SolverFailedError, match="without a tour"):
        plan(ws, robot, PlanParams(objective="energy", solver="nearest+oropt", seed=1))
