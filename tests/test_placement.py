"""Lattice placement on ROS maps (maps/placement.py), turned maps and the map frame of outputs.

The safety check is independent of the placement code: every block triangle of a plan is
rebuilt from its map-frame waypoint (kinematics), taken into the image by the YAML's origin,
and clipped against every pixel it might touch; each pixel it overlaps must be free and known.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from htetran_opt.errors import MapError
from htetran_opt.maps.floorplans import office_image, write_ros_map
from htetran_opt.maps.pixel_wedges import FloorImage, Placement, free_wedges
from htetran_opt.maps.placement import _refine, parse_lattice, search
from htetran_opt.maps.ros import free_pixels, read_ros_map, resample
from htetran_opt.maps.wall_directions import dominant_yaws

CELL = 0.21 * math.sqrt(2)


def _clip_area(poly, x0, y0, x1, y1) -> float:
    """Area of a convex polygon clipped to the box [x0, x1] x [y0, y1] (Sutherland-Hodgman)."""
    pts = [tuple(p) for p in poly]
    for axis, bound, keep_above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):
        out = []
        for i, p in enumerate(pts):
            q = pts[(i + 1) % len(pts)]
            pin = (p[axis] >= bound) if keep_above else (p[axis] <= bound)
            qin = (q[axis] >= bound) if keep_above else (q[axis] <= bound)
            if pin:
                out.append(p)
            if pin != qin:
                t = (bound - p[axis]) / (q[axis] - p[axis])
                out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        pts = out
        if not pts:
            return 0.0
    return 0.5 * abs(sum(pts[i][0] * pts[(i + 1) % len(pts)][1]
                         - pts[(i + 1) % len(pts)][0] * pts[i][1] for i in range(len(pts))))


def _touched_pixels(tri_px, rows, cols, tol=1e-7):
    """(row-from-bottom, col) of every pixel a triangle (pixel units) overlaps, and whether
    part of it lies outside the image."""
    lo, hi = np.floor(tri_px.min(axis=0)).astype(int), np.floor(tri_px.max(axis=0)).astype(int)
    hits, inside_area = [], 0.0
    for c in range(lo[0], hi[0] + 1):
        for r in range(lo[1], hi[1] + 1):
            a = _clip_area(tri_px, c, r, c + 1, r + 1)
            if a > tol:
                if 0 <= c < cols and 0 <= r < rows:
                    hits.append((r, c))
                    inside_area += a
                else:
                    return hits, True
    return hits, False


def _wedge_triangles(placement, cell, i0, j0, nx, ny):
    """Image-frame vertices [m] of every wedge of the grid: (ny, nx, 4, 3, 2)."""
    base = np.array([[[0, 0], [1, 0], [0.5, 0.5]], [[1, 0], [1, 1], [0.5, 0.5]],
                     [[1, 1], [0, 1], [0.5, 0.5]], [[0, 1], [0, 0], [0.5, 0.5]]])
    jj, ii = np.meshgrid(np.arange(ny) + j0, np.arange(nx) + i0, indexing="ij")
    u = base[None, None] + np.stack([ii, jj], axis=-1)[:, :, None, None, :]
    c, s = math.cos(placement.yaw), math.sin(placement.yaw)
    return (u * cell) @ np.array([[c, s], [-s, c]]) + [placement.x, placement.y]


def _random_ok(rng, rows, cols):
    ok = np.ones((rows, cols), dtype=bool)
    for _ in range(6):
        r, c = rng.integers(0, rows), rng.integers(0, cols)
        ok[r:r + rng.integers(1, 5), c:c + rng.integers(1, 5)] = False
    return ok


@pytest.mark.parametrize("seed", range(4))
def test_free_wedges_at_the_origin_match_resample(seed):
    rng = np.random.default_rng(seed)
    ok = _random_ok(rng, 31, 37)
    ref = resample(ok, 0.05, CELL)
    lat = free_wedges(FloorImage(ok, 0.05), CELL, Placement(0.0, 0.0, 0.0))
    assert (lat.i0, lat.j0) == (0, 0)
    assert (lat.free[:ref.shape[0], :ref.shape[1]] == ref).all()
    assert not lat.free[ref.shape[0]:, :, :].any() or lat.free.shape[0] > ref.shape[0]


@pytest.mark.parametrize("seed", range(3))
def test_free_wedges_match_brute_force_clipping_for_turned_lattices(seed):
    rng = np.random.default_rng(10 + seed)
    rows, cols, res = 22, 26, 0.05
    ok = _random_ok(rng, rows, cols)
    p = Placement(float(rng.uniform(0, CELL)), float(rng.uniform(0, CELL)),
                  float(rng.uniform(-math.pi / 4, math.pi / 4)))
    lat = free_wedges(FloorImage(ok, res), CELL, p)
    ny, nx, _ = lat.free.shape
    tris = _wedge_triangles(p, CELL, lat.i0, lat.j0, nx, ny) / res
    okb = ok[::-1]
    for cy in range(ny):
        for cx in range(nx):
            for d in range(4):
                hits, outside = _touched_pixels(tris[cy, cx, d], rows, cols)
                want = not outside and all(okb[r, c] for r, c in hits)
                assert lat.free[cy, cx, d] == want, (cy, cx, d)


def test_dominant_yaw_of_a_turned_office():
    ok = free_pixels(office_image(1, size_m=(5.0, 4.0), rotate_deg=17.0).astype(float),
                     negate=False, free_thresh=0.196, mode="trinary")
    yaws = dominant_yaws(FloorImage(ok, 0.05))
    assert abs(math.degrees(yaws[0]) - 17.0) < 0.5, np.degrees(yaws)


def test_search_finds_the_lattice_a_room_was_drawn_on():
    res = CELL / 6  # 6 pixels per cell: a room of whole cells, 3 pixels off the origin
    ok = np.zeros((6 * 5 + 6, 6 * 7 + 6), dtype=bool)
    ok[3:3 + 6 * 5, 3:3 + 6 * 7] = True
    img = FloorImage(ok, res)
    origin = free_wedges(img, CELL, Placement(0.0, 0.0, 0.0))
    found = search(img, CELL)
    assert origin.free.sum() < 4 * 5 * 7  # at the origin the walls cut every border cell
    assert found.lattice.free.sum() == 4 * 5 * 7  # the room's own lattice: every wedge free
    assert found.lattice.free.all()


def test_refinement_climbs_to_the_best_offset_and_turn():
    # a count peaked at a placement off every grid point: the pattern search walks to it
    target = (0.011, -0.007, math.radians(0.13))

    def count(q):
        d = ((q.x - target[0]) / 0.001) ** 2 + ((q.y - target[1]) / 0.001) ** 2 + (
            (q.yaw - target[2]) / math.radians(0.01)) ** 2
        return -int(d)

    start = Placement(0.0, 0.0, 0.0)
    p, n = _refine(start, count(start), count, 1 / 24, (0.0, 0.0), CELL, max_evals=400,
                   rounds=6)
    assert n == count(p) > count(start)
    assert abs(p.x - target[0]) < 0.004 and abs(p.y - target[1]) < 0.004
    assert abs(p.yaw - target[2]) < math.radians(0.03)


def test_refinement_keeps_more_wedges_on_turned_offices():
    # (not an invariant: the re-scoring by coverable wedges picks among the best few)
    for seed in (1, 3):
        ok = free_pixels(office_image(seed, rotate_deg=17.0).astype(float), negate=False,
                         free_thresh=0.196, mode="trinary")
        img = FloorImage(ok, 0.05)
        grid, refined = search(img, CELL, refine=False), search(img, CELL)
        assert refined.lattice.free.sum() >= grid.lattice.free.sum()
        assert refined.candidates > grid.candidates  # it did look beyond the grid


def _office_map(tmp_path, rotate=0.0, yaw=0.0, size=(9.0, 6.0), seed=0, name="office"):
    return write_ros_map(tmp_path, name, office_image(seed, size_m=size, rotate_deg=rotate),
                         0.05, (-1.0, -2.0, yaw))


def test_auto_keeps_more_floor_than_the_origin(tmp_path):
    path = _office_map(tmp_path)
    at_origin = read_ros_map(path, CELL, "origin")
    auto = read_ros_map(path, CELL, "auto")
    assert auto.free_floor_m2 == pytest.approx(at_origin.free_floor_m2)
    assert auto.n_free >= 1.05 * at_origin.n_free
    assert auto.meta["lattice"]["mode"] == "auto" and auto.yaw == 0.0


def test_given_lattice_and_origin_yaw(tmp_path):
    path = _office_map(tmp_path, yaw=0.3, size=(4.0, 3.0))
    ws = read_ros_map(path, CELL, "0.1,0.2,30")
    assert ws.yaw == pytest.approx(math.radians(30))
    # the grid corner is a lattice point of the given lattice
    c, s = math.cos(ws.yaw), math.sin(ws.yaw)
    dx, dy = ws.origin[0] - 0.1, ws.origin[1] - 0.2
    u, v = (c * dx + s * dy) / CELL, (-s * dx + c * dy) / CELL
    assert abs(u - round(u)) < 1e-9 and abs(v - round(v)) < 1e-9
    ws0 = read_ros_map(path, CELL, "origin")  # along the image, which the yaw turns
    assert ws0.yaw == pytest.approx(0.3) and ws0.origin == (-1.0, -2.0)


def test_lattice_option_errors(tmp_path):
    with pytest.raises(MapError, match="X,Y,YAW"):
        parse_lattice("1,2")
    assert parse_lattice("0,0,90") == (0.0, 0.0, pytest.approx(math.pi / 2))
    for argv, needle in ((["scenario1", "--lattice", "1,2,3"], "ROS maps only"),
                         (["scenario1", "--lattice", "sideways"], "--lattice")):
        r = subprocess.run([sys.executable, "-m", "htetran_opt", "plan", *argv, "--out",
                            str(tmp_path / "o"), "--quiet"], capture_output=True, text=True)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert needle in r.stderr.strip().splitlines()[-1]


def _image_frame(points, meta_origin, res):
    """Map-frame points -> image pixel units (x along columns, y up the rows)."""
    ox, oy, oyaw = meta_origin
    c, s = math.cos(oyaw), math.sin(oyaw)
    d = np.asarray(points) - [ox, oy]
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], -1) / res


def test_plan_on_a_turned_map_keeps_every_block_on_free_pixels(tmp_path, robot):
    from htetran_opt.model.lattice import MORPHOLOGIES
    from htetran_opt.motion.footprint import block_vertices
    from htetran_opt.motion.kinematics import poses

    img = office_image(2, size_m=(5.0, 4.0), rotate_deg=17.0)
    yaml_path = write_ros_map(tmp_path, "turned", img, 0.05, (-1.0, -2.0, 0.2))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "htetran_opt", "plan", str(yaml_path), "--solver",
                        "nearest", "--out", str(out), "--export", "csv", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    doc = json.loads((out / "plan.json").read_text())
    lat = doc["lattice"]
    assert lat["mode"] == "auto" and abs(lat["yaw_deg"] - (17.0 + math.degrees(0.2))) < 1.0
    assert lat["search_s"] > 0 and lat["search_cpu_s"] > 0
    cov = doc["coverage"]
    assert cov["free_floor_from"] == "pixels"
    assert cov["covered_area_m2"] <= cov["free_wedge_area_m2"] + 1e-9
    assert cov["free_wedge_area_m2"] <= cov["free_floor_m2"] + 1e-9
    ok = free_pixels(img.astype(float), negate=False, free_thresh=0.196, mode="trinary")[::-1]
    morph = np.array([MORPHOLOGIES.index(t["morphology"]) for t in doc["tiles"]])
    wp = np.array([t["waypoint"] for t in doc["tiles"]])
    tri = block_vertices(poses(morph, wp[:, :2], wp[:, 2], robot), robot.cell_size_m)
    tri_px = _image_frame(tri.reshape(-1, 3, 2), (-1.0, -2.0, 0.2), 0.05)
    checked = 0
    for t in tri_px:
        hits, outside = _touched_pixels(t, *ok.shape)
        assert not outside and hits and all(ok[rc] for rc in hits), t
        checked += len(hits)
    assert checked > 4 * len(doc["tiles"])
    # the exported trajectory starts at the first tile of the tour, in the map frame
    first = doc["tiles"][doc["regions"][0]["order"][0]]["waypoint"]
    rows = [ln for ln in (out / "trajectory.csv").read_text().splitlines()
            if ln and not ln.startswith("#")]
    head = rows[0].split(",")
    row = dict(zip(head, rows[1].split(","), strict=True))
    assert float(row["x"]) == pytest.approx(first[0], abs=1e-6)
    assert float(row["y"]) == pytest.approx(first[1], abs=1e-6)
    assert math.remainder(float(row["psi"]) - first[2], 2 * math.pi) == pytest.approx(0, abs=1e-6)
    # re-export from plan.json (map frame -> lattice frame -> map frame) gives the same file
    again = tmp_path / "again"
    r = subprocess.run([sys.executable, "-m", "htetran_opt", "export", str(out / "plan.json"),
                        "--format", "csv", "--out", str(again), "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    # (the same file up to the round-off of the frame transforms and back)
    a = (out / "trajectory.csv").read_text().splitlines()
    b = (again / "trajectory.csv").read_text().splitlines()
    assert len(a) == len(b) and [ln for ln in a if ln.startswith("#")] == [
        ln for ln in b if ln.startswith("#")]
    rows_a = [ln for ln in a if not ln.startswith("#")]
    rows_b = [ln for ln in b if not ln.startswith("#")]
    assert rows_a[0] == rows_b[0]  # the column header
    num_a = np.array([[float(v) for v in ln.split(",")[:-1]] for ln in rows_a[1:]])
    num_b = np.array([[float(v) for v in ln.split(",")[:-1]] for ln in rows_b[1:]])
    assert num_a.shape == num_b.shape and np.abs(num_a - num_b).max() < 1e-9
    assert [ln.rsplit(",", 1)[-1] for ln in a] == [ln.rsplit(",", 1)[-1] for ln in b]
