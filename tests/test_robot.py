import pytest

from htetran_opt.errors import RobotConfigError
from htetran_opt.model.robot import load_robot


def test_empty_file_equals_defaults(tmp_path, robot):
    (tmp_path / "r.toml").write_text("")
    assert load_robot(tmp_path / "r.toml") == robot
    assert robot.cell_size_m == pytest.approx(0.297, abs=1e-3)


def test_override_one_key(tmp_path, robot):
    (tmp_path / "r.toml").write_text("[limits]\nplanar_v_mps = 0.5\n")
    r = load_robot(tmp_path / "r.toml")
    assert r.planar_v_mps == 0.5 and r.leg_m == robot.leg_m


@pytest.mark.parametrize("text, message", [
    ("[limits]\nplanar_v_mps = -1\n", "planar_v_mps must be > 0"),
    ("[mass]\nblocks_kg = [1, 2]\n", "list of 4 masses"),
    ("[mass]\nblocks_kg = [1, 2, 0, 1]\n", r"blocks_kg\[2\] must be > 0"),
    ("[limits]\nspeed = 1\n", "unknown key limits.speed"),
    ("[wheels]\n", r"unknown section \[wheels\]"),
    ("[hinges]\nh1_range_deg = [100, 260]\n", "cannot reach 270 deg, which the square needs"),
    ("[hinges]\nh2_range_deg = [200, 100]\n", "low < high"),
    ("[geometry]\nleg_m = 'long'\n", "leg_m must be a finite number"),
    ("[geometry\n", "not valid TOML"),
])
def test_bad_robot_files(tmp_path, text, message):
    (tmp_path / "r.toml").write_text(text)
    with pytest.raises(RobotConfigError, match=message):
        load_robot(tmp_path / "r.toml")


def test_missing_file(tmp_path):
    with pytest.raises(RobotConfigError, match="cannot read robot file"):
        load_robot(tmp_path / "nope.toml")
