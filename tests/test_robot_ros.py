"""The [ros] section of the robot description: defaults, overrides, one-line errors."""

import math

import pytest

from htetran_opt.errors import RobotConfigError
from htetran_opt.model.robot import load_robot


def test_defaults_are_the_writer_defaults():
    from trajectories.export.ros import RosConfig

    assert load_robot().ros.config() == RosConfig()


def test_user_file_overrides_names_and_offsets(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text('[ros]\nhinge_joints = ["a", "b", "c"]\nhinge_zero_deg = [180, 90.5, 0]\n'
                 'base_frame = "body"\nbag_storage = "sqlite3"\n'
                 '[ros.topics]\ncmd_vel = "/htetran/cmd_vel"\n')
    r = load_robot(f)
    cfg = r.ros.config()
    assert cfg.hinge_joints == ("a", "b", "c") and cfg.base_frame == "body"
    assert cfg.hinge_zero_rad == pytest.approx((math.pi, math.radians(90.5), 0.0))
    assert cfg.storage == "sqlite3" and r.ros.config("mcap").storage == "mcap"
    assert cfg.topics["cmd_vel"] == "/htetran/cmd_vel" and cfg.topics["tf"] == "/tf"
    hash(r)  # the robot stays a cache key


@pytest.mark.parametrize("text, message", [
    ('[ros]\nframes = 1\n', "unknown key ros.frames"),
    ('[ros]\nhinge_joints = ["a", "b"]\n', "ros.hinge_joints must be a list of 3"),
    ('[ros]\nhinge_zero_deg = [0, 0, "x"]\n', "hinge_zero_deg must be 3 finite angles"),
    ('[ros]\nbase_frame = "/base"\n', r"\[ros\] ros base_frame must be a name"),
    ('[ros.topics]\ntf = "tf"\n', "topics.tf must be an absolute topic name"),
    ('[ros.topics]\nodom = "/odom"\n', "unknown key.*odom"),
    ('[ros]\nbag_storage = "bag"\n', "bag storage must be one of mcap, sqlite3"),
])
def test_bad_ros_section(tmp_path, text, message):
    f = tmp_path / "r.toml"
    f.write_text(text)
    with pytest.raises(RobotConfigError, match=message) as err:
        load_robot(f)
    assert str(err.value).startswith(str(f)) and "\n" not in str(err.value)
