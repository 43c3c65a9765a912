"""CSV / JSON / ROS 2 bag round trips and malformed files."""

import json

import numpy as np
import pytest

from trajectories import Limits, TrajectoryError, build_trajectory, export, read, wrap_angle

WP = [[0, 0, 3.0, 0, 0, 0], [0.4, 0.3, -3.0, 1.0, 0.5, -0.2], [0.8, 0.1, 1.0, 0.0, 0.5, 0.2]]


@pytest.fixture(scope="module")
def samples():
    return build_trajectory(
        WP, Limits.default(), mode="blended", blend_allowed=[True, False]
    ).sample(50)


def _same(a, b, *, wrap_psi=False, atol=0.0):
    assert np.allclose(a.t, b.t, rtol=0, atol=max(atol, 1e-9))
    for f in ("q", "qd", "qdd"):
        x, y = getattr(a, f), getattr(b, f)
        if f == "q" and wrap_psi:
            x, y = x.copy(), y.copy()
            x[:, 2] = wrap_angle(x[:, 2] - y[:, 2])
            y[:, 2] = 0.0
        assert np.allclose(x, y, rtol=0, atol=atol), f


def test_csv_round_trip(samples, tmp_path):
    p = export(samples, tmp_path / "plan.csv", "csv", frame_id="odom")
    lines = p.read_text().splitlines()
    assert lines[0].startswith("# htetran-opt trajectory v1; frame_id=odom; rate_hz=50;")
    assert "[m]" in lines[0] and "[rad]" in lines[0]
    assert lines[1].startswith("t,x,y,psi,h1,h2,h3,x_dot,y_dot,psi_dot,h1_dot,h2_dot,h3_dot")
    back, frame = read(p)
    assert frame == "odom" and back.rate_hz == 50.0
    _same(back, samples)
    assert (back.segment == samples.segment).all() and (back.phase == samples.phase).all()
    assert back.phase_kinds == samples.phase_kinds


def test_json_round_trip(samples, tmp_path):
    p = export(samples, tmp_path / "plan.json", "json")
    back, frame = read(p)
    assert frame == "map"
    _same(back, samples)
    assert np.array_equal(back.jerk, samples.jerk)
    assert back.phase_kinds == ("blended", "transformation", "orientation", "translation")


def test_rosbag_round_trip(samples, tmp_path):
    from rosbags.highlevel import AnyReader

    p = export(samples, tmp_path / "bag", "rosbag", frame_id="map")
    back, frame = read(p)
    assert frame == "map"
    _same(back, samples, wrap_psi=True, atol=1e-9)
    assert back.rate_hz == pytest.approx(50.0)
    # read it with rosbags directly, as a ROS 2 tool would
    with AnyReader([p]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        msgs = {c.topic: reader.deserialize(raw, c.msgtype)
                for c, _, raw in reader.messages()
                if c.topic.startswith("/htetran/")}
    assert types == {
        "/htetran/hinge_trajectory": "trajectory_msgs/msg/JointTrajectory",
        "/htetran/base_trajectory": "trajectory_msgs/msg/MultiDOFJointTrajectory",
        "/htetran/base_path": "nav_msgs/msg/Path",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/cmd_vel": "geometry_msgs/msg/TwistStamped",
    }
    jt = msgs["/htetran/hinge_trajectory"]
    assert list(jt.joint_names) == ["h1", "h2", "h3"]
    pos = np.array([pt.positions for pt in jt.points])
    acc = np.array([pt.accelerations for pt in jt.points])
    assert np.allclose(pos, samples.q[:, 3:]) and np.allclose(acc, samples.qdd[:, 3:])
    path = msgs["/htetran/base_path"]
    xy = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in path.poses])
    assert path.header.frame_id == "map" and np.allclose(xy, samples.q[:, :2])
    with pytest.raises(TrajectoryError, match="already exists"):
        export(samples, p, "rosbag")


def test_malformed_files(samples, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n1,2\n3,4\n")
    with pytest.raises(TrajectoryError, match=r"bad.csv:1: expected the header"):
        read(bad)
    p = export(samples, tmp_path / "ok.csv", "csv")
    lines = p.read_text().splitlines()
    lines[5] = lines[5].replace(",", ",oops,", 1)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryError, match=r"ok.csv:6: malformed row"):
        read(p)
    lines = p.read_text().splitlines()
    lines[1] = lines[1].replace("psi_dot", "w")
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryError, match="missing column.*psi_dot"):
        read(p)
    j = export(samples, tmp_path / "ok.json", "json")
    doc = json.loads(j.read_text())
    doc["qd"] = doc["qd"][:-1]
    j.write_text(json.dumps(doc))
    with pytest.raises(TrajectoryError, match="field 'qd' must have shape"):
        read(j)
    j.write_text("{not json")
    with pytest.raises(TrajectoryError, match="not valid JSON"):
        read(j)
    (tmp_path / "notabag").mkdir()
    with pytest.raises(TrajectoryError, match="not a readable ROS 2 bag"):
        read(tmp_path / "notabag")
    with pytest.raises(TrajectoryError, match="format must be one of"):
        export(samples, tmp_path / "x.yaml", "yaml")
    with pytest.raises(TrajectoryError, match="no such file"):
        read(tmp_path / "missing.csv")
