"""``plan/export --export rosbag``: the bag folder and mission.yaml a ROS 2 robot runs, read
back as ROS 2 tools would (rosbags' AnyReader), in both storages."""

import json
import math

import numpy as np
import pytest
import yaml

from htetran_opt.cli import main
from htetran_opt.files.ros_scene import PIXELS_PER_CELL
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.model.robot import load_robot

SMALL = "F....7\n......\n..#...\nL....J\n"
ROBOT = """\
[ros]
hinge_joints = ["hinge_1", "hinge_2", "hinge_3"]
hinge_zero_deg = [180.0, 180.0, 90.0]
base_frame = "htetran"
[ros.topics]
cmd_vel = "/htetran/cmd_vel"
"""


def _read(path):
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        msgs: dict[str, list] = {}
        for c, stamp, raw in reader.messages():
            msgs.setdefault(c.topic, []).append((stamp, reader.deserialize(raw, c.msgtype)))
        qos = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in reader.connections}
        return reader.duration - 1, msgs, qos


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def planned(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"ros_{request.param}")
    (tmp / "m.txt").write_text(SMALL)
    (tmp / "r.toml").write_text(ROBOT)
    out = tmp / "o"
    assert main(["plan", str(tmp / "m.txt"), "--tiling", "backtrack", "--robot",
                 str(tmp / "r.toml"), "--export", "rosbag", "--rate", "50", "--bag-storage",
                 request.param, "--out", str(out), "--quiet"]) == 0
    return request.param, out, json.loads((out / "plan.json").read_text())


def test_bag_as_ros_reads_it(planned):
    storage, out, doc = planned
    bag = out / "trajectory_bag"
    assert f"storage_identifier: {storage}" in (bag / "metadata.yaml").read_text()
    duration_ns, msgs, qos = _read(bag)
    time_s = doc["trajectory"]["regions"][0]["time_s"]
    assert duration_ns == round(time_s * 1e9)  # the bag lasts as long as the trajectory
    assert set(msgs) == {"/joint_states", "/tf", "/htetran/cmd_vel", "/map", "/htetran/markers",
                         "/htetran/hinge_trajectory", "/htetran/base_trajectory",
                         "/htetran/base_path"}
    stamps = np.array([s for s, _ in msgs["/joint_states"]])
    assert np.diff(stamps).max() <= 1e9 / 50 + 1  # >= 50 Hz over the whole mission
    assert stamps[-1] - stamps[0] == duration_ns
    js = msgs["/joint_states"][0][1]
    assert list(js.name) == ["hinge_1", "hinge_2", "hinge_3"]
    first = doc["tiles"][doc["order"][0]]
    # the start tile's hinge angles less the zero offsets
    servo = np.array(msgs["/htetran/hinge_trajectory"][0][1].points[0].positions)
    assert np.allclose(js.position, servo)
    tf = msgs["/tf"][0][1].transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("map", "htetran")
    assert [tf.transform.translation.x, tf.transform.translation.y] == pytest.approx(
        first["waypoint"][:2])
    assert msgs["/htetran/cmd_vel"][0][1].header.frame_id == "htetran"
    for topic in ("/map", "/htetran/markers"):
        assert len(msgs[topic]) == 1 and qos[topic] == "TRANSIENT_LOCAL"
    grid = msgs["/map"][0][1]
    nx, ny = doc["grid_cells"]
    assert (grid.info.width, grid.info.height) == (nx * PIXELS_PER_CELL, ny * PIXELS_PER_CELL)
    assert grid.info.resolution == pytest.approx(doc["cell_size_m"] / PIXELS_PER_CELL)
    data = np.asarray(grid.data).reshape(grid.info.height, grid.info.width)
    # the one blocked cell ('#', third row from the top: cy = 1, cx = 2) is occupied through
    k = PIXELS_PER_CELL
    assert (data[1 * k + 1:2 * k - 1, 2 * k + 1:3 * k - 1] == 100).all()
    assert (data[0:k - 1, k:2 * k] == 0).all()  # a free cell of the bottom row
    markers = msgs["/htetran/markers"][0][1].markers
    tiles = next(m for m in markers if m.ns == "tiles")
    assert len(tiles.points) == 12 * len(doc["tiles"])
    assert sum(m.ns == "order" for m in markers) == len(doc["tiles"])
    assert any(m.ns == "route" for m in markers) and any(m.ns == "route_arrows" for m in markers)


def test_mission_steps_through_every_tile(planned):
    _, out, doc = planned
    text = (out / "mission.yaml").read_text()
    m = yaml.safe_load(text)
    assert m["schema"] == "htetran-opt/mission/1" and m["frame_id"] == "map"
    assert m["joint_names"] == ["hinge_1", "hinge_2", "hinge_3"]
    (region,) = m["regions"]
    steps = region["steps"]
    order = doc["regions"][0]["order"]
    assert [s["tile"] for s in steps] == order + [order[0]]  # closed: back to the start
    assert steps[0]["kind"] == "start" and steps[-1]["kind"] == "return"
    zero = np.radians([180.0, 180.0, 90.0])
    servo = servo_angles_rad(load_robot())
    t = 0.0
    for s in steps:
        tile = doc["tiles"][s["tile"]]
        assert tile["morphology"] == s["shape"]
        hinge = servo[MORPHOLOGIES.index(tile["morphology"])] - zero  # the robot file's zeros
        assert [s["joints"][n] for n in m["joint_names"]] == pytest.approx(hinge, abs=1e-6)
        x, y, h = tile["waypoint"]
        assert (s["pose"]["x"], s["pose"]["y"]) == pytest.approx((x, y), abs=1e-6)
        assert math.cos(s["pose"]["yaw"] - h) == pytest.approx(1.0)
        if s["kind"] == "start":
            continue
        move = s["move"]
        assert move["t_start_s"] == pytest.approx(t, abs=1e-5)
        acts = move["actions"]
        assert acts, "every move does something"
        # actions follow one another without a gap, and the last one ends on the tile
        for a, b in zip(acts[:-1], acts[1:], strict=True):
            assert b["t_start_s"] == pytest.approx(a["t_start_s"] + a["duration_s"], abs=1e-5)
        t = move["t_start_s"] + move["duration_s"]
        assert acts[-1]["t_start_s"] + acts[-1]["duration_s"] == pytest.approx(t, abs=1e-5)
        assert all(a["action"] in ("reconfigure", "rotate", "drive", "blended") for a in acts)
        joints = [a["joints"] for a in acts if "joints" in a]
        if joints:
            last = np.array([joints[-1][n] for n in m["joint_names"]])
            assert np.allclose(last, np.array([s["joints"][n] for n in m["joint_names"]]))
    assert t == pytest.approx(region["duration_s"], abs=1e-4)
    # the plan's per-move motion records ride along, where the plan has them
    records = {(r["from"], r["to"]): r for r in doc.get("moves", [])}
    for st in steps[1:]:
        key = (st["move"]["from_tile"], st["tile"])
        assert st["move"].get("motion_record") == records.get(key)


def test_export_rewrites_the_bag_in_the_other_storage(planned, tmp_path):
    storage, out, doc = planned
    other = "sqlite3" if storage == "mcap" else "mcap"
    r = tmp_path / "r.toml"
    r.write_text(ROBOT)
    assert main(["export", str(out / "plan.json"), "--format", "rosbag", "--bag-storage", other,
                 "--robot", str(r), "--rate", "50", "--out", str(tmp_path / "e"),
                 "--quiet"]) == 0
    assert f"storage_identifier: {other}" in (
        tmp_path / "e" / "trajectory_bag" / "metadata.yaml").read_text()
    a, b = _read(out / "trajectory_bag"), _read(tmp_path / "e" / "trajectory_bag")
    assert a[0] == b[0] and {k: len(v) for k, v in a[1].items()} == {
        k: len(v) for k, v in b[1].items()}
    assert (tmp_path / "e" / "mission.yaml").read_text() == (out / "mission.yaml").read_text()


def test_bad_storage_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["plan", "--export", "rosbag", "--bag-storage", "bag", "--out", str(tmp_path)])
    assert err.value.code == 2 and "invalid choice: 'bag'" in capsys.readouterr().err
