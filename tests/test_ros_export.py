"""The ROS 2 bag as a ROS 2 tool sees it: every topic read back with rosbags' AnyReader, in
both storages; stamps along the timeline, the bag as long as the trajectory, latched QoS,
body-frame twists, configurable names and hinge zero offsets."""

import math

import numpy as np
import pytest

from trajectories import Limits, TrajectoryError, build_trajectory, export, read
from trajectories.export.ros import GridMap, Marker, RosConfig, Scene
from trajectories.export.rosbag import bag_samples

WP = [[0, 0, 0.3, 1.0, 2.0, 3.0], [0.5, 0.2, 1.9, 1.5, 2.5, 2.0], [0.1, 0.6, -2.0, 1.0, 2.0, 3.0]]
ZERO = (0.5, -0.25, 1.0)


@pytest.fixture(scope="module")
def traj():
    return build_trajectory(WP, Limits.default())


@pytest.fixture(scope="module")
def samples(traj):
    return bag_samples(traj, 50.0)


def _scene():
    cells = np.zeros((4, 6), dtype=np.int8)
    cells[0, :] = 100
    cells[3, 5] = -1
    tri = Marker("tiles", 0, "triangles", np.array([[0, 0], [1, 0], [0, 1.0]]),
                 colours=np.tile([0.2, 0.4, 0.6, 1.0], (3, 1)))
    route = Marker("route", 0, "line_strip", np.array([[0, 0], [0.5, 0.2], [0.1, 0.6]]))
    arrows = Marker("arrows", 0, "arrows", np.array([[0, 0], [0.2, 0.1], [0.5, 0.2], [0.3, .4]]))
    label = Marker("labels", 0, "text", np.array([[0.5, 0.2]]), text="2")
    return Scene(GridMap(cells, 0.05, (-1.0, -2.0)), (tri, route, arrows, label))


def _read_all(path):
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        msgs: dict[str, list] = {}
        for c, stamp, raw in reader.messages():
            msgs.setdefault(c.topic, []).append((stamp, reader.deserialize(raw, c.msgtype)))
        return reader.duration, reader.start_time, conns, msgs


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_every_topic_reads_back(samples, traj, tmp_path, storage):
    cfg = RosConfig(hinge_joints=("j_a", "j_b", "j_c"), hinge_zero_rad=ZERO, map_frame="world",
                    base_frame="htetran_base", storage=storage)
    start = 1_700_000_000_123_456_789
    p = export(samples, tmp_path / "trajectory_bag", "rosbag", ros=cfg, scene=_scene(),
               start_ns=start)
    meta = (p / "metadata.yaml").read_text()
    assert f"storage_identifier: {storage}" in meta
    duration, t0, conns, msgs = _read_all(p)
    assert t0 == start
    # rosbags reports end - start + 1 ns; the bag spans exactly the trajectory
    assert duration - 1 == round(traj.duration * 1e9)
    assert set(msgs) == {"/joint_states", "/tf", "/cmd_vel", "/htetran/hinge_trajectory",
                         "/htetran/base_trajectory", "/htetran/base_path", "/map",
                         "/htetran/markers"}

    js = msgs["/joint_states"]
    assert len(js) == len(samples)
    stamps = np.array([s for s, _ in js])
    assert np.array_equal(stamps, np.array([_ns(m.header.stamp) for _, m in js]))
    assert stamps[0] == start and stamps[-1] == start + round(traj.duration * 1e9)
    gaps = np.diff(stamps) * 1e-9
    assert gaps.max() <= 1 / 50 + 1e-9 and gaps.min() > 0  # >= 50 Hz over the whole mission
    assert all(list(m.name) == ["j_a", "j_b", "j_c"] for _, m in js)
    pos = np.array([m.position for _, m in js])
    vel = np.array([m.velocity for _, m in js])
    assert np.allclose(pos, samples.q[:, 3:] - np.array(ZERO), atol=1e-12)
    assert np.allclose(vel, samples.qd[:, 3:], atol=1e-12)

    tf = msgs["/tf"]
    assert len(tf) == len(samples)
    first = tf[0][1].transforms[0]
    assert first.header.frame_id == "world" and first.child_frame_id == "htetran_base"
    xy = np.array([[m.transforms[0].transform.translation.x,
                    m.transforms[0].transform.translation.y] for _, m in tf])
    yaw = np.array([2 * math.atan2(m.transforms[0].transform.rotation.z,
                                   m.transforms[0].transform.rotation.w) for _, m in tf])
    assert np.allclose(xy, samples.q[:, :2], atol=1e-12)
    assert np.allclose(np.angle(np.exp(1j * (yaw - samples.q[:, 2]))), 0, atol=1e-9)

    tw = msgs["/cmd_vel"]
    assert tw[0][1].header.frame_id == "htetran_base"
    body = np.array([[m.twist.linear.x, m.twist.linear.y, m.twist.angular.z] for _, m in tw])
    psi = samples.q[:, 2]
    # turned back into the map frame, the body twist is the planar velocity
    vx = np.cos(psi) * body[:, 0] - np.sin(psi) * body[:, 1]
    vy = np.sin(psi) * body[:, 0] + np.cos(psi) * body[:, 1]
    assert np.allclose(np.column_stack([vx, vy, body[:, 2]]), samples.qd[:, :3], atol=1e-12)
    moving = np.hypot(samples.qd[:, 0], samples.qd[:, 1]) > 1e-3
    assert moving.any()
    # a translation in sequential mode is straight ahead or sideways in the body, never both
    # changing with the map-frame direction: check one sample explicitly
    k = int(np.flatnonzero(moving)[0])
    c, s = math.cos(psi[k]), math.sin(psi[k])
    assert body[k, 0] == pytest.approx(c * samples.qd[k, 0] + s * samples.qd[k, 1])

    # latched, stamped at the start, transient local
    for topic in ("/map", "/htetran/markers", "/htetran/hinge_trajectory",
                  "/htetran/base_trajectory", "/htetran/base_path"):
        assert len(msgs[topic]) == 1 and msgs[topic][0][0] == start
        qos = conns[topic].ext.offered_qos_profiles
        assert len(qos) == 1 and qos[0].durability.name == "TRANSIENT_LOCAL", topic
    assert conns["/joint_states"].ext.offered_qos_profiles[0].durability.name == "VOLATILE"
    grid = msgs["/map"][0][1]
    assert (grid.info.width, grid.info.height) == (6, 4)
    assert grid.info.resolution == pytest.approx(0.05) and grid.header.frame_id == "world"
    assert grid.info.origin.position.x == -1.0 and grid.info.origin.position.y == -2.0
    data = np.asarray(grid.data).reshape(4, 6)
    assert (data[0] == 100).all() and data[3, 5] == -1 and (data[1:3] == 0).all()
    markers = msgs["/htetran/markers"][0][1].markers
    M = type(markers[0])
    kinds = [(m.ns, m.type) for m in markers]
    assert kinds == [("tiles", M.TRIANGLE_LIST), ("route", M.LINE_STRIP), ("arrows", M.ARROW),
                     ("arrows", M.ARROW), ("labels", M.TEXT_VIEW_FACING)]
    assert [m.id for m in markers if m.ns == "arrows"] == [0, 1]
    assert len(markers[0].points) == 3 and len(markers[0].colors) == 3
    assert markers[-1].text == "2"

    jt = msgs["/htetran/hinge_trajectory"][0][1]
    assert list(jt.joint_names) == ["j_a", "j_b", "j_c"]
    end = jt.points[-1].time_from_start
    assert _ns(end) == round(traj.duration * 1e9)

    back, frame = read(p, ros=cfg)
    assert frame == "world"
    assert np.allclose(back.q[:, 3:], samples.q[:, 3:], atol=1e-12)
    assert back.rate_hz == pytest.approx(50.0)


def test_bag_samples_end_exactly(traj):
    s = bag_samples(traj, 100.0)
    assert s.t[-1] == traj.duration and np.all(np.diff(s.t) <= 0.01 + 1e-12)
    assert np.allclose(s.q[-1], traj.evaluate([traj.duration]).q[0])


def test_bad_names_and_paths(samples, tmp_path):
    with pytest.raises(TrajectoryError, match=r"must not end in \.bag"):
        export(samples, tmp_path / "trajectory.bag", "rosbag")
    with pytest.raises(TrajectoryError, match="bag storage must be one of mcap, sqlite3"):
        export(samples, tmp_path / "b", "rosbag", storage="zip")
    with pytest.raises(TrajectoryError, match="topics.cmd_vel must be an absolute topic"):
        RosConfig(topics={**RosConfig().topics, "cmd_vel": "cmd_vel"})
    with pytest.raises(TrajectoryError, match="hinge_joints must differ"):
        RosConfig(hinge_joints=("a", "a", "b"))
    with pytest.raises(TrajectoryError, match="base_frame must differ"):
        RosConfig(base_frame="map")
    with pytest.raises(TrajectoryError, match="triangles needs a multiple of 3"):
        Marker("m", 0, "triangles", np.zeros((4, 2)))
    with pytest.raises(TrajectoryError, match="not a readable ROS 2 bag"):
        (tmp_path / "empty").mkdir()
        read(tmp_path / "empty", "rosbag")
