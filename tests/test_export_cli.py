"""CLI: ``plan --export`` and ``export PLAN_JSON`` end to end, round trips, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

import trajectories as tj
from htetran_opt.cli import main
from htetran_opt.files.motion_doc import motion_from_doc

SMALL = "F....7\n......\n..#...\nL....J\n"


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """The default map, planned and exported in all three formats at 50 Hz."""
    out = tmp_path_factory.mktemp("plan")
    assert main(["plan", "--out", str(out), "--export", "csv,json,rosbag", "--rate", "50",
                 "--quiet"]) == 0
    return out


def test_plan_export_writes_and_round_trips(planned, robot, capsys):
    doc = json.loads((planned / "plan.json").read_text())
    t = doc["trajectory"]
    assert doc["map"] == "scenario1" and t["mode"] == "sequential"
    assert t["export"] == {"rate_hz": 50.0,
                           "files": ["trajectory.csv", "trajectory.json", "trajectory_bag",
                                     "mission.yaml"]}
    assert (planned / "trajectory_bag").is_dir()
    assert t["translation_J"] + t["transformation_J"] + t["orientation_J"] == pytest.approx(
        t["energy_J"])
    assert t["cost_weight"]["total"] == pytest.approx(doc["cost"]["total"])
    traj = motion_from_doc(doc, robot).tours[0].trajectory
    want = traj.sample(50.0)
    assert want.duration >= t["time_s"] - 1e-9
    from trajectories.export.rosbag import bag_samples

    for name in ("trajectory.csv", "trajectory.json", "trajectory_bag"):
        got, frame = tj.read(planned / name)
        if name == "trajectory_bag":  # the bag closes the grid at exactly the end
            want = bag_samples(traj, 50.0)
            assert want.duration == pytest.approx(t["time_s"], abs=1e-9)
        assert frame == "map"
        assert got.t == pytest.approx(want.t, abs=1e-9)
        for field in ("q", "qd", "qdd"):
            diff = getattr(got, field) - getattr(want, field)
            if field == "q" and name == "trajectory_bag":  # a quaternion holds no turn count
                diff[:, 2] = tj.wrap_angle(diff[:, 2])
            assert np.abs(diff).max() < 1e-9, (name, field)
    # the first and last samples rest on the first tile (closed tour)
    first = doc["tiles"][doc["order"][0]]["waypoint"]
    assert want.q[0, :2] == pytest.approx(first[:2]) and want.q[-1, :2] == pytest.approx(first[:2])


def test_export_rebuilds_the_same_trajectory_from_plan_json(planned, tmp_path, capsys):
    out = tmp_path / "again"
    assert main(["export", str(planned / "plan.json"), "--format", "csv,json", "--out", str(out),
                 "--rate", "50", "--quiet"]) == 0
    for name in ("trajectory.csv", "trajectory.json"):
        assert (out / name).read_bytes() == (planned / name).read_bytes()
    text = capsys.readouterr().out
    assert "trajectory (sequential" in text and "paper cost weight" in text


def test_export_defaults_to_the_plan_folder(planned, tmp_path):
    (tmp_path / "p.json").write_text((planned / "plan.json").read_text())
    assert main(["export", str(tmp_path / "p.json"), "--rate", "5", "--quiet"]) == 0
    got, _ = tj.read(tmp_path / "trajectory.csv")
    assert got.rate_hz == pytest.approx(5.0)


def test_blended_plan_and_export_agree(tmp_path, capsys):
    (tmp_path / "m.txt").write_text(SMALL)
    out = tmp_path / "o"
    assert main(["plan", str(tmp_path / "m.txt"), "--tiling", "backtrack", "--mode", "blended",
                 "--export", "csv", "--out", str(out), "--quiet"]) == 0
    assert "blended" in capsys.readouterr().out
    doc = json.loads((out / "plan.json").read_text())
    segs = doc["trajectory"]["segments"]
    assert doc["trajectory"]["segments_blended"] == sum(s["mode"] == "blended" for s in segs)
    assert all((s["mode"] == "blended") == (s["fallback_reason"] is None) for s in segs)
    again = tmp_path / "again"
    assert main(["export", str(out / "plan.json"), "--mode", "blended", "--out", str(again),
                 "--quiet"]) == 0
    assert (again / "trajectory.csv").read_bytes() == (out / "trajectory.csv").read_bytes()
    seq = json.loads((out / "plan.json").read_text())
    assert seq["trajectory"]["time_s"] > 0


def test_rerun_replaces_an_existing_bag(tmp_path):
    (tmp_path / "m.txt").write_text(SMALL)
    args = ["plan", str(tmp_path / "m.txt"), "--tiling", "backtrack", "--export", "rosbag",
            "--rate", "10", "--out", str(tmp_path / "o"), "--quiet"]
    assert main(args) == 0
    assert main(args + ["--mode", "blended"]) == 0
    s, _ = tj.read(tmp_path / "o" / "trajectory_bag")
    doc = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert s.duration == pytest.approx(doc["trajectory"]["time_s"], abs=1e-9)
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        "mission.yaml", "plan.json", "plan.png", "trajectory_bag"]


@pytest.fixture
def inputs(tmp_path, planned):
    (tmp_path / "m.txt").write_text(SMALL)
    (tmp_path / "zero.toml").write_text("[limits]\nplanar_v_mps = 0\n")
    (tmp_path / "neg.toml").write_text("[limits]\nhinge_a_radps2 = -3.0\n")
    (tmp_path / "bad.json").write_text("{\"tiles\": [")
    doc = json.loads((planned / "plan.json").read_text())
    doc["tiles"][2]["morphology"] = "star"
    (tmp_path / "shape.json").write_text(json.dumps(doc))
    doc = json.loads((planned / "plan.json").read_text())
    del doc["regions"]
    (tmp_path / "noregions.json").write_text(json.dumps(doc))
    doc = json.loads((planned / "plan.json").read_text())
    doc["tiles"][5]["waypoint"][1] += 0.05
    (tmp_path / "moved.json").write_text(json.dumps(doc))
    doc = json.loads((planned / "plan.json").read_text())
    doc["trajectory"]["free_mask_hex"][0] = "zz"
    (tmp_path / "mask.json").write_text(json.dumps(doc))
    (tmp_path / "plan.json").write_text((planned / "plan.json").read_text())
    return tmp_path


@pytest.mark.parametrize("argv, message", [
    (["plan", "MAP", "--export", "csv", "--rate", "0"], "--rate must be a sample rate > 0"),
    (["plan", "MAP", "--export", "csv", "--rate", "-5"], "--rate must be a sample rate > 0"),
    (["plan", "MAP", "--export", "csv,xml"], "unknown format 'xml'"),
    (["plan", "MAP", "--speed", "0"], "in [0.01, 1]"),
    (["plan", "MAP", "--robot", "D/zero.toml"], "planar_v_mps must be > 0"),
    (["export", "D/plan.json", "--rate", "0"], "--rate must be a sample rate > 0"),
    (["export", "D/plan.json", "--format", "png"], "unknown format 'png'"),
    (["export", "D/plan.json", "--robot", "D/neg.toml"], "hinge_a_radps2 must be > 0"),
    (["export", "D/bad.json"], "not valid JSON"),
    (["export", "D/missing.json"], "cannot read plan file"),
    (["export", "D/shape.json"], "tiles[2].morphology 'star' is not a shape"),
    (["export", "D/noregions.json"], "missing field 'regions'"),
    (["export", "D/moved.json"], "tiles[5]: waypoint"),
    (["export", "D/mask.json", "--mode", "blended"], "free_mask_hex[0]"),
])
def test_bad_input_exits_2_with_one_line(inputs, capsys, argv, message):
    out = inputs / "out"
    argv = [a.replace("MAP", str(inputs / "m.txt")).replace("D/", f"{inputs}/") for a in argv]
    assert main(argv + ["--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("htetran-opt: error:")
    assert message in err[0]
    assert not out.exists() or not any(out.iterdir())


def test_bad_input_has_no_traceback(inputs):
    proc = subprocess.run([sys.executable, "-m", "htetran_opt.cli", "export",
                           str(inputs / "shape.json"), "--out", str(inputs / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "is not a shape" in proc.stderr
