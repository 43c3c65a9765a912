"""Fuzz battery for bad and extreme inputs (issue 13): every input is generated here.

Each test names the defect class it covers. A user's mistake must end in one line naming the
file and place, exit code 2 and no traceback; interrupts stop quickly, exit 130/143 and leave
earlier outputs exactly as they were.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import write_pgm, write_ros_yaml

from htetran_opt.errors import MapError
from htetran_opt.maps.ros import read_ros_map

CELL = 0.3
ROOT = Path(__file__).resolve().parents[1]


def cli(*argv, cwd=None, timeout=120):
    """Run the CLI in a subprocess: (exit code, stdout, stderr)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.run([sys.executable, "-m", "htetran_opt.cli", *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)
    return proc.returncode, proc.stdout, proc.stderr


def assert_one_line_error(rc, err, *needles):
    assert rc == 2, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("htetran-opt: error:"), err
    for n in needles:
        assert n in last, last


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
