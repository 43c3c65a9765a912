"""Map readers: text maps, ROS map_server maps, numpy arrays; good and bad files."""

import numpy as np
import pytest
from conftest import write_pgm, write_ros_yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from htetran_opt.errors import MapError
from htetran_opt.maps import DEFAULT_MAPS, load_map
from htetran_opt.maps.ros import _square_hits_wedge, read_ros_map, resample
from htetran_opt.maps.workspace import from_array, from_text, to_text

CELL = 0.3


def test_text_map_rows_and_half_cells():
    ws = from_text("L.\n#7\n", CELL)
    # first line is the top row (cy = 1)
    assert ws.free[1, 0].tolist() == [False, True, True, False]  # L: S, W blocked
    assert ws.free[1, 1].all()
    assert not ws.free[0, 0].any()
    assert ws.free[0, 1].tolist() == [True, False, False, True]  # 7: N, E blocked
    assert from_text("J", CELL).free[0, 0].tolist() == [False, False, True, True]
    assert from_text("F", CELL).free[0, 0].tolist() == [True, True, False, False]
    assert to_text(ws) == "L.\n#7\n"


@pytest.mark.parametrize("text, message", [
    ("..\n.x\n", "<text>:2:2: unknown map character 'x'"),
    ("...\n..\n", "<text>:2: ragged row of 2 cells, expected 3"),
    ("##\n##\n", "no free space"),
    ("\n\n", "empty map"),
])
def test_text_map_errors(text, message):
    with pytest.raises(MapError, match=message.replace("(", r"\(")):
        from_text(text, CELL)


def test_array_maps():
    ws = from_array(np.array([[1, 0], [1, 1]]), CELL)  # row 0 is the bottom
    assert not ws.free[0, 1].any()
    assert ws.free[1, 1].all() and ws.free[0, 0].all()
    assert ws.n_free == 12
    with pytest.raises(MapError, match="shape"):
        from_array(np.ones((2, 2, 3)), CELL)
    with pytest.raises(MapError, match="0 or 1"):
        from_array(np.array([[2, 1]]), CELL)
    with pytest.raises(MapError, match="0 or 1"):
        from_array(np.array([[0.5, np.nan]]), CELL)
    with pytest.raises(MapError, match="dtype"):
        from_array(np.array([["a"]]), CELL)


def test_regions_are_edge_connected():
    ws = from_text("..#..\n..#..\n", CELL)
    labels, k = ws.regions()
    assert k == 2
    assert len(np.unique(labels[ws.free])) == 2
    # two half cells touching only at a corner are two regions
    ws = from_text("J#\n#F\n", CELL)
    assert ws.regions()[1] == 2
    # a half cell joins its neighbour only through a free wedge on their shared edge
    assert from_text("F.\n", CELL).regions()[1] == 1  # F keeps S, E: E meets the next W
    assert from_text("J.\n", CELL).regions()[1] == 2  # J keeps N, W: no free shared edge


@pytest.mark.parametrize("name", sorted(DEFAULT_MAPS))
def test_default_maps_load(name, robot):
    ws = load_map(name, robot.cell_size_m)
    assert ws.n_free % 4 == 0 and ws.n_free > 0
    assert ws.regions()[1] == 1


def _brute_hits(u0, v0, s, d, k=24):
    """Sample the open pixel square finely; any sample strictly inside wedge d?"""
    t = (np.arange(k) + 0.5) / k * s
    uu, vv = np.meshgrid(u0 + t, v0 + t)
    # turn the points into the S frame: rotate by -d·90° about (0.5, 0.5)
    for _ in range(d):
        uu, vv = vv, 1 - uu
    inside = (vv > 0) & (vv < uu) & (vv < 1 - uu)
    return bool(inside.any())


@settings(max_examples=150, deadline=None)
@given(st.integers(-8, 8), st.integers(-8, 8), st.integers(0, 3))
def test_square_wedge_overlap_matches_sampling(i, j, d):
    s = 1 / 6  # pixels aligned with the cell: 6 pixels per cell side
    u0, v0 = i * s, j * s
    assert bool(_square_hits_wedge(np.array([u0]), np.array([v0]), s, d)[0]) == _brute_hits(
        u0, v0, s, d)


def test_resample_blocks_exactly_the_wedges_a_pixel_overlaps():
    ok = np.ones((6, 6), dtype=bool)  # one cell of 6 x 6 pixels at 0.05 m, cell 0.3 m
    ok[5, 0] = False  # bottom-left pixel (image row 5 is the bottom)
    free = resample(ok, 0.05, 0.3)
    assert free.shape == (1, 1, 4)
    assert free[0, 0].tolist() == [False, True, True, False]  # S and W touch that corner
    ok[:] = True
    ok[2, 2] = False  # a pixel touching the centre from the upper-left... centre at (2.5, 3.5)
    free = resample(ok, 0.05, 0.3)
    assert free[0, 0].tolist() == [True, True, False, False]


def test_ros_map_reads_pgm_and_marks_unknown_blocked(tmp_path):
    img = np.full((12, 18), 254, dtype=np.uint8)  # 18 x 12 px at 0.05 m: 3 x 2 cells
    img[0:6, 0:6] = 205  # unknown: top-left cell
    img[6:12, 12:18] = 0  # occupied: bottom-right cell
    write_pgm(tmp_path / "m.pgm", img)
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", origin=(-1.0, 2.0, 0.0))
    ws = read_ros_map(tmp_path / "m.yaml", 0.3)
    assert ws.shape == (2, 3)
    assert ws.origin == (-1.0, 2.0)
    assert not ws.free[1, 0].any()  # unknown top-left
    assert not ws.free[0, 2].any()  # occupied bottom-right
    assert ws.free[0, 0].all() and ws.free[1, 2].all()


def test_ros_map_negate_and_png(tmp_path):
    from PIL import Image

    img = np.zeros((6, 6), dtype=np.uint8)  # negate: 0 = free
    Image.fromarray(img).save(tmp_path / "m.png")
    write_ros_yaml(tmp_path / "m.yaml", "m.png")
    text = (tmp_path / "m.yaml").read_text().replace("negate: 0", "negate: 1")
    (tmp_path / "m.yaml").write_text(text)
    assert read_ros_map(tmp_path / "m.yaml", 0.3).free.all()


@pytest.mark.parametrize("mutate, message", [
    (lambda y: y.replace("resolution: 0.05\n", ""), "missing key 'resolution'"),
    (lambda y: y.replace("image: m.pgm", "image: nope.pgm"), "map image not found"),
    (lambda y: y.replace("resolution: 0.05", "resolution: -1"), "resolution must be"),
    (lambda y: y.replace("mode: trinary", "mode: fancy"), "mode must be"),
    (lambda y: y + "  : [\n", "not valid YAML"),
    (lambda y: y.replace("origin: [0.0, 0.0, 0.0]", "origin: [0, 0, .nan]"), "finite"),
])
def test_ros_map_errors(tmp_path, mutate, message):
    write_pgm(tmp_path / "m.pgm", np.full((6, 6), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", mode="trinary")
    (tmp_path / "m.yaml").write_text(mutate((tmp_path / "m.yaml").read_text()))
    with pytest.raises(MapError, match=message):
        read_ros_map(tmp_path / "m.yaml", 0.3)


def test_ros_map_corrupt_image_and_no_free_space(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"P5\n10 10\n255\n\x00\x01")
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm")
    with pytest.raises(MapError, match="corrupt or unreadable image"):
        read_ros_map(tmp_path / "m.yaml", 0.3)
    write_pgm(tmp_path / "m.pgm", np.zeros((6, 6)))
    with pytest.raises(MapError, match="no free space"):
        read_ros_map(tmp_path / "m.yaml", 0.3)


def test_load_map_dispatch(tmp_path, robot):
    np.save(tmp_path / "a.npy", np.ones((2, 2), dtype=bool))
    assert load_map(tmp_path / "a.npy", robot.cell_size_m).n_free == 16
    (tmp_path / "t.txt").write_text("..\n..\n")
    assert load_map(str(tmp_path / "t.txt"), robot.cell_size_m).n_free == 16
    with pytest.raises(MapError, match="no such map file"):
        load_map(tmp_path / "missing.txt", robot.cell_size_m)
    (tmp_path / "bad.npy").write_bytes(b"garbage")
    with pytest.raises(MapError, match="not a readable .npy"):
        load_map(tmp_path / "bad.npy", robot.cell_size_m)
