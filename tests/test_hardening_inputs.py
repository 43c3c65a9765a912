"""Fuzz battery (issue 13), inputs: maps (pixel depths, sizes, non-finite values), robot
files, text encodings, extreme values and seeds; every input is generated here.

Each test names the defect class it covers. A user's mistake must end in one line naming the
file and place, exit code 2 and no traceback; interrupts stop quickly, exit 130/143 and leave
earlier outputs exactly as they were. Shared helpers: ``tests/hardening.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import write_pgm, write_ros_yaml
from hardening import SMALL_MAP, assert_one_line_error, cli

from htetran_opt.errors import MapError, RobotConfigError
from htetran_opt.maps.ros import read_ros_map

CELL = 0.3


# --- class 1: pixel depth, 1-bit, alpha -------------------------------------------------------

def _banded(value_free, value_unknown, size=40):
    """A size x size image, free but for an 'unknown' band over the top half."""
    img = np.full((size, size), value_free)
    img[: size // 2] = value_unknown
    return img


def _write_png(path, arr, mode=None):
    from PIL import Image

    Image.fromarray(arr, mode=mode).save(path) if mode else Image.fromarray(arr).save(path)


def _read(tmp_path, image, **yaml):
    write_ros_yaml(tmp_path / "m.yaml", image, resolution=0.05, **yaml)
    return read_ros_map(tmp_path / "m.yaml", CELL)


def test_16bit_pgm_and_png_read_like_8bit(tmp_path):
    eight = _banded(254, 205)
    write_pgm(tmp_path / "a.pgm", eight)
    ref = _read(tmp_path, "a.pgm").free
    assert 0 < ref.sum() < ref.size  # the unknown band is blocked
    sixteen = (eight.astype(np.uint32) * 257).astype(">u2")
    h, w = sixteen.shape
    (tmp_path / "b.pgm").write_bytes(f"P5\n{w} {h}\n65535\n".encode() + sixteen.tobytes())
    assert np.array_equal(_read(tmp_path, "b.pgm").free, ref)
    _write_png(tmp_path / "c.png", (eight.astype(np.uint32) * 257).astype(np.uint16))
    assert np.array_equal(_read(tmp_path, "c.png").free, ref)


def test_pgm_of_another_maxval_is_scaled(tmp_path):
    img = _banded(1000, 804)  # 804/1000 ~ 205/255: unknown
    h, w = img.shape
    data = img.astype(">u2").tobytes()
    (tmp_path / "m.pgm").write_bytes(f"P5\n{w} {h}\n1000\n".encode() + data)
    free = _read(tmp_path, "m.pgm").free
    assert not free[free.shape[0] // 2 + 1:].any()  # top half unknown
    assert free[: free.shape[0] // 2 - 1].all()


def test_1bit_maps_are_not_fully_occupied(tmp_path):
    bits = _banded(True, False).astype(bool)  # True = white = free
    _write_png(tmp_path / "m.png", bits)
    free = _read(tmp_path, "m.png").free
    assert free[:2].all() and not free[-2:].any()
    # PBM: bit 1 is black
    packed = np.packbits(~bits, axis=1)
    (tmp_path / "m.pbm").write_bytes(b"P4\n40 40\n" + packed.tobytes())
    assert np.array_equal(_read(tmp_path, "m.pbm").free, free)


def test_transparent_pixels_are_unknown(tmp_path):
    rgba = np.full((40, 40, 4), 254, dtype=np.uint8)
    rgba[..., 3] = 255
    rgba[:20, :, 3] = 0  # transparent top half
    _write_png(tmp_path / "m.png", rgba)
    free = _read(tmp_path, "m.png").free
    assert free[:2].all() and not free[-2:].any()
    rgba[..., 3] = 255
    _write_png(tmp_path / "m.png", rgba)
    assert _read(tmp_path, "m.png").free.all()


# --- class 5 (maps) and 7: absurd sizes and non-finite values ---------------------------------

def test_huge_image_header_is_refused_before_decoding(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"P5\n100000 100000\n255\n\x00")
    with pytest.raises(MapError, match=r"m.pgm: image size is above the limit"):
        _read(tmp_path, "m.pgm")
    (tmp_path / "m.pgm").write_bytes(b"P5\n10000 5000\n255\n\x00")
    with pytest.raises(MapError, match=r"10000 x 5000 pixels.*above the limit"):
        _read(tmp_path, "m.pgm")


@pytest.mark.parametrize("resolution", ["1.0e+6", "1.0e+300"])
def test_huge_resolution_is_refused(tmp_path, resolution):
    write_pgm(tmp_path / "m.pgm", np.full((4, 4), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=resolution)
    with pytest.raises(MapError, match="above the limit"):
        read_ros_map(tmp_path / "m.yaml", CELL)


@pytest.mark.parametrize("resolution, origin", [
    (".inf", (0, 0, 0)), (".nan", (0, 0, 0)),
    (0.05, (".nan", 0, 0)), (0.05, (0, "-.inf", 0)), (0.05, (0, 0, ".nan")),
])
def test_non_finite_ros_values_are_refused(tmp_path, resolution, origin):
    write_pgm(tmp_path / "m.pgm", np.full((12, 12), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=resolution, origin=origin)
    with pytest.raises(MapError, match="m.yaml: (resolution|origin)"):
        read_ros_map(tmp_path / "m.yaml", CELL)


# --- class 5 (maps): workspaces beyond the size limits -----------------------------------------

def test_oversized_text_and_array_maps_are_refused(tmp_path, robot):
    from htetran_opt.maps.builtin import load_map

    (tmp_path / "wide.txt").write_text(("." * 2100 + "\n") * 2000)
    with pytest.raises(MapError, match=r"wide.txt: text map of 2100 x 2000 cells is 4,200,000"):
        load_map(tmp_path / "wide.txt", robot.cell_size_m)
    (tmp_path / "open.txt").write_text(("." * 200 + "\n") * 130)  # 104,000 free wedges
    with pytest.raises(MapError, match=r"free space is 104,000 wedges, above the limit"):
        load_map(tmp_path / "open.txt", robot.cell_size_m)
    big = np.lib.format.open_memmap(tmp_path / "big.npy", mode="w+", dtype=np.uint8,
                                    shape=(4100, 4000))
    del big
    with pytest.raises(MapError, match=r"big.npy: array of shape \(4100, 4000\)"):
        load_map(tmp_path / "big.npy", robot.cell_size_m)


# --- class 5: bounded memory -------------------------------------------------------------------

def test_energy_integration_in_chunks_equals_all_at_once(monkeypatch):
    import importlib

    from trajectories import Limits, Loads, PowerModel, build_trajectory
    from trajectories import energy as energy_of

    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0.3, 1.0, 0.8, 0.4, 0.0], [0.9, 0.3, 0.0, 0.0, 0.4, 0.0]]
    traj = build_trajectory(wp, Limits.default())
    whole = energy_of(traj, Loads.example(), PowerModel())
    te = importlib.import_module("trajectories.energy")  # the package exports a function so named
    monkeypatch.setattr(te, "_CHUNK", 7)  # many chunks, one ending inside every phase
    chunked = energy_of(traj, Loads.example(), PowerModel())
    assert chunked.energy_J == pytest.approx(whole.energy_J, rel=1e-12)
    assert np.allclose(chunked.segment_energy_J, whole.segment_energy_J, rtol=1e-12)


@pytest.mark.parametrize("table, key", [
    ("[limits]\nplanar_a_mps2 = 1e-12\n", "planar_a_mps2"),
    ("[limits]\nhinge_j_radps3 = 1e300\n", "hinge_j_radps3"),
    ("[geometry]\nleg_m = 1e200\n", "leg_m"),
    ("[mass]\nblocks_kg = [0.8, 1e9, 0.8, 0.8]\n", "blocks_kg"),
])
def test_robot_values_outside_their_range_are_refused(tmp_path, table, key):
    from htetran_opt.model.robot import load_robot

    (tmp_path / "r.toml").write_text(table)
    with pytest.raises(RobotConfigError, match=rf"r.toml: {key} = .* outside the supported"):
        load_robot(tmp_path / "r.toml")


def test_trajectory_samples_are_bounded_before_writing(tmp_path):
    (tmp_path / "small.txt").write_text(SMALL_MAP)
    rc, _, err = cli("plan", tmp_path / "small.txt", "--tiling", "backtrack", "--export", "csv",
                     "--rate", "1e9", "--out", tmp_path / "out", "--quiet")
    assert_one_line_error(rc, err, "samples", "above the limit of 5,000,000 samples")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# --- class 12: extreme values ------------------------------------------------------------------

@pytest.mark.parametrize("flag, value, needle", [
    ("--speed", "1e-9", "[0.01, 1]"),
    ("--time-limit", "1e308", "above the limit of 1e+06 s"),
])
def test_extreme_plan_values_are_one_line(tmp_path, flag, value, needle):
    (tmp_path / "small.txt").write_text(SMALL_MAP)
    rc, _, err = cli("plan", tmp_path / "small.txt", flag, value, "--out", tmp_path / "out")
    assert_one_line_error(rc, err, flag, needle)


# --- class 6: files that are not UTF-8 ---------------------------------------------------------

def test_non_utf8_robot_file(tmp_path):
    from htetran_opt.model.robot import load_robot

    (tmp_path / "r.toml").write_bytes(b"[geometry]\n# caf\xe9\nleg_m = 0.21\n")
    with pytest.raises(RobotConfigError, match=r"r.toml: not UTF-8 text \(byte 0xe9"):
        load_robot(tmp_path / "r.toml")


def test_non_utf8_ros_yaml(tmp_path):
    write_pgm(tmp_path / "m.pgm", np.full((12, 12), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm")
    (tmp_path / "m.yaml").write_bytes((tmp_path / "m.yaml").read_bytes() + b"# \xff\xfe\n")
    with pytest.raises(MapError, match=r"m.yaml: not UTF-8 text \(byte 0xff"):
        read_ros_map(tmp_path / "m.yaml", CELL)


def test_non_utf8_plan_json(tmp_path):
    (tmp_path / "plan.json").write_bytes(b'{"schema": "htetran-opt/plan/1", "map": "caf\xe9"}')
    rc, _, err = cli("export", tmp_path / "plan.json", "--out", tmp_path / "x")
    assert_one_line_error(rc, err, "plan.json: not UTF-8 text (byte 0xe9")


# --- class 11: pose choice on a map where no tile fits ----------------------------------------

def test_poses_on_a_map_with_no_tiles(tmp_path):
    (tmp_path / "half.txt").write_text("L\n")  # two free wedges: no tile fits
    rc, _, err = cli("plan", tmp_path / "half.txt", "--poses", "--out", tmp_path / "out",
                     "--quiet")
    assert rc == 0, err
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["tiles"] == [] and doc["free_wedges"] == 2


# --- class 4: seeds beyond 31 bits -------------------------------------------------------------

def test_seed32_is_deterministic_and_in_range():
    from htetran_opt.limits import seed32

    seeds = [0, 5, 2**31 - 1, 2**31, 2**63, 2**64 + 5, 10**40, -1]
    mapped = [seed32(s) for s in seeds]
    assert mapped[:3] == [0, 5, 2**31 - 1]  # seeds in range are kept
    assert all(0 <= m < 2**31 for m in mapped)
    assert mapped == [seed32(s) for s in seeds]
    assert len(set(mapped[3:])) == len(mapped[3:])


@pytest.mark.parametrize("tiling", ["cpsat", "coverage"])
def test_huge_seeds_plan_deterministically(tmp_path, tiling):
    (tmp_path / "room.txt").write_text("......\n......\n..#...\n......\n")  # 23 cells
    docs = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        rc, _, err = cli("plan", tmp_path / "room.txt", "--tiling", tiling, "--seed",
                         2**64 + 5, "--out", out, "--quiet")
        assert rc == 0, err
        doc = json.loads((out / "plan.json").read_text())
        docs.append((doc["tiles"], doc["order"]))
    assert docs[0] == docs[1]
