"""plan.png (outlines, the route as driven, arrows, sizes per dpi) and the animation."""

import numpy as np
import pytest
from PIL import Image

from htetran_opt.files.animate import animate_plan, frame_times
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.files.render import render_plan, route_paths, tile_outlines
from htetran_opt.maps.workspace import from_text
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.pipeline import plan

# a wall in the middle: some moves must go round it
ROOM = """\
......
..##..
..##..
......
"""


@pytest.fixture(scope="module")
def room(robot):
    ws = from_text(ROOM, robot.cell_size_m, name="room", origin=(1.0, -0.5))
    p = plan(ws, robot, PlanParams(tiling="backtrack"))
    return p, plan_motion(p)


def test_outlines_keep_tile_boundaries_and_drop_inner_block_edges():
    # two squares side by side (all four wedges of cells (0, 0) and (1, 0))
    blocks = np.array([[[0, 0, 0], [0, 0, 3], [0, 0, 2], [0, 0, 1]],
                       [[1, 0, 0], [1, 0, 3], [1, 0, 2], [1, 0, 1]]])
    edges, tile = tile_outlines(blocks)
    assert np.bincount(tile).tolist() == [4, 4]  # four sides each, no half-diagonals
    length = np.hypot(*(edges[:, 1] - edges[:, 0]).T)
    assert np.allclose(length, 1.0)
    # the side the two tiles share is drawn for both: neighbours of one shape stay apart
    shared = [e for e in edges if np.allclose(sorted(e[:, 0]), [1, 1])]
    assert len(shared) == 2


def test_route_is_drawn_as_driven(room):
    p, motion = room
    planned = route_paths(p)
    driven = route_paths(p, motion)
    detours = {(m.src, m.dst): m.path for m in p.moves if m.path is not None}
    assert detours, "the room should force a detour"
    stops = list(p.tours[0].order) + [p.tours[0].order[0]]
    moves = list(zip(stops[:-1], stops[1:], strict=True))
    for k, key in enumerate(moves):
        a, b = key
        for poly in (planned[0][k], driven[0][k]):
            assert np.allclose(poly[0], p.tiles.xy[a]) and np.allclose(poly[-1], p.tiles.xy[b])
        if key in detours:
            assert np.allclose(planned[0][k], detours[key])
            # every bend of the detour is on the driven polyline
            for via in detours[key][1:-1]:
                assert np.hypot(*(driven[0][k] - via).T).min() < 0.02


@pytest.mark.parametrize("dpi", [60, 200])
def test_plan_png_scales_with_dpi(room, tmp_path, dpi):
    p, motion = room
    render_plan(p, tmp_path / "a.png", motion=motion, dpi=dpi)
    render_plan(p, tmp_path / "b.png", dpi=2 * dpi)
    wa, ha = Image.open(tmp_path / "a.png").size
    wb, hb = Image.open(tmp_path / "b.png").size
    # laid out in pixels of the dpi: twice the dpi, about twice the pixels (labels as legible)
    assert 1.6 < wb / wa < 2.4 and 1.6 < hb / ha < 2.4


def test_frame_times_real_time_or_spread():
    assert frame_times([1.0], 100, 10.0) == [(0, pytest.approx(t)) for t in
                                             np.linspace(0, 1, 11)]
    fr = frame_times([30.0, 10.0], 9, 10.0)
    assert len(fr) == 9 and fr[0] == (0, 0.0) and fr[-1] == (1, pytest.approx(10.0))
    # every 5 s of the 40 s mission; t = 30 s is the start of the second tour
    assert [i for i, _ in fr] == [0] * 6 + [1] * 3 and fr[6] == (1, 0.0)


def test_animation_moves_the_blocks(room, tmp_path):
    p, motion = room
    doc = plan_to_dict(p, motion)
    n = animate_plan(doc, motion, tmp_path / "plan.gif", max_frames=12, dpi=50)
    im = Image.open(tmp_path / "plan.gif")
    assert n == 12 and im.n_frames == 12
    frames = []
    for k in (0, 6, 11):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0  # the robot moved
    with pytest.raises(Exception, match="GIF"):
        animate_plan(doc, motion, tmp_path / "plan.mp4")


def test_animate_command(tmp_path, capsys):
    from htetran_opt.cli import main

    (tmp_path / "m.txt").write_text(ROOM)
    out = tmp_path / "o"
    assert main(["plan", str(tmp_path / "m.txt"), "--tiling", "backtrack", "--out", str(out),
                 "--quiet"]) == 0
    capsys.readouterr()
    assert main(["animate", str(out), "--frames", "8", "--dpi", "40", "--quiet"]) == 0
    assert "in 8 frames" in capsys.readouterr().out
    assert Image.open(out / "plan.gif").n_frames == 8
    for argv, message in ((["animate", str(out), "--out", "a.mp4"], "is a GIF"),
                          (["animate", str(out), "--frames", "1"], "--frames must be"),
                          (["animate", str(tmp_path / "nowhere")], "cannot read plan file")):
        assert main(argv + ["--quiet"]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and "Traceback" not in err
