"""Whole-body safety: no block of the robot enters an obstacle in any exported motion.

The judge is :mod:`htetran_opt.motion.audit`: dense sampling of the trajectories and exact
triangle-triangle penetration against the blocked wedges, with its own forward kinematics —
none of the planner's sweep tables. Its own tests come first (it must see a collision where
one is, and place the body exactly on the tiles).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from htetran_opt import instances
from htetran_opt.cli.main import main as cli_main
from htetran_opt.files.motion_doc import motion_from_doc
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.maps.builtin import load_map
from htetran_opt.maps.workspace import from_text
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.assemble import build_motion, plan_motion
from htetran_opt.motion.audit import audit_motion, body_triangles, triangle_depth, wedge_triangles
from htetran_opt.motion.kinematics import tile_poses
from htetran_opt.motion.moves import MoveGraph
from htetran_opt.motion.primitives import lattice
from htetran_opt.motion.sweep import part_hulls, placement_pose
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.pipeline import plan

TURTLEBOT = Path("/work/shared/maps/turtlebot3_world.yaml")
POCKET = "......\n..F...\n...J..\n"  # one tile fits in the pocket but cannot leave it
STUCK = "F.\n.J\n"  # three tiles, none can reach another


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _pillar_room(robot):
    """A generated room with pillars, and a wall with a narrow door."""
    ws = instances.random_room(3, 60, robot.cell_size_m)
    free = ws.free.copy()
    ny, nx, _ = free.shape
    x = nx // 2
    free[:, x] = False
    free[ny // 2: ny // 2 + 2, x] = True  # a two-cell door
    from htetran_opt.maps.workspace import Workspace

    return Workspace(free, ws.cell_size_m, ws.origin, "pillar_room")


def test_audit_places_the_body_on_the_tiles(robot):
    ws = load_map("scenario2", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    v = body_triangles(tile_poses(p.tiles, robot), robot.cell_size_m)
    b = p.tiles.blocks.reshape(-1, 3)
    w = wedge_triangles(b[:, 0], b[:, 1], b[:, 2], robot.cell_size_m, ws.origin)
    assert np.abs(v.reshape(-1, 3, 2) - w).max() < 1e-12


def test_triangle_depth_is_exact_for_simple_cases():
    a = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
    b = a + [0.9, 0.0]  # overlaps by a sliver along x
    far = a + [2.0, 0.0]
    touch = np.array([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]])  # shares the hypotenuse
    assert triangle_depth(a, far)[0] < 0
    assert abs(triangle_depth(a, touch)[0]) < 1e-12
    assert 0 < triangle_depth(a, b)[0] < 0.1


def test_audit_finds_the_collisions_of_unplanned_moves(robot):
    # the old behaviour: shape change at the source, turn, straight drive, no planning
    ws = load_map("scenario2", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    m = build_motion(tile_poses(p.tiles, robot), p.tiles.morph,
                     [(t.region, t.order) for t in p.tours], robot, closed=True)
    a = audit_motion(m, ws.free, robot.cell_size_m, ws.origin, step_m=5e-4)
    assert len(a["colliding"]) > 0 and a["max_depth_m"] > 0.01


def _maps(robot):
    out = [load_map("scenario2", robot.cell_size_m), _pillar_room(robot),
           instances.office_floor(1, 60, robot.cell_size_m)]
    if TURTLEBOT.exists():
        out.append(load_map(str(TURTLEBOT), robot.cell_size_m))
    return out


@pytest.mark.parametrize("which", [0, 1, 2, 3])
def test_exported_motions_never_enter_an_obstacle(robot, which):
    maps = _maps(robot)
    if which >= len(maps):
        pytest.skip("turtlebot3_world.yaml is not on this machine")
    ws = maps[which]
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    doc = json.loads(json.dumps(plan_to_dict(p, plan_motion(p))))
    for mode in ("sequential", "blended"):
        m = plan_motion(p, mode=mode)
        # blends may touch walls up to the 1 mm contact tolerance: audit at 1/4 mm steps
        a = audit_motion(m, ws.free, robot.cell_size_m, ws.origin, step_m=2.5e-4)
        assert a["moves"] == len(p.moves)
        assert not a["colliding"], (ws.name, mode, sorted(a["colliding"].items())[:3])
        # the same motion rebuilt from plan.json (``htetran-opt export``)
        if which == 0:
            again = motion_from_doc(doc, robot, mode=mode)
            b = audit_motion(again, ws.free, robot.cell_size_m, ws.origin, step_m=5e-4)
            assert not b["colliding"]
            assert again.totals().report.time_s == pytest.approx(m.totals().report.time_s)


def test_primitive_sweeps_hold_every_wedge_the_body_enters(robot):
    # an independent check of the tables: dense samples of the motion, exact overlap
    lat = lattice(servo_angles_rad(robot))
    rng = np.random.default_rng(0)
    picks = rng.choice(len(lat.primitives), size=40, replace=False)
    for i in picks:
        p = lat.primitives[i]
        q0 = placement_pose(p.src, (0, 0), lat.servo)
        q1 = placement_pose(p.dst, p.shift, lat.servo)
        if p.kind == "turn":
            qs = q0.copy()
            qs[2] += p.quarter * np.pi / 2
            q1[2] = qs[2]
            legs = [(q0, qs), (qs, q1)]
        else:
            q1[2] = q0[2]
            legs = [(q0, q1)]
        table = {tuple(w) for w in p.wedges.tolist()}
        for a, b in legs:
            s = np.linspace(0, 1, 400)[:, None]
            tri = body_triangles(a + s * (b - a), 1.0).reshape(-1, 3, 2)
            for cx in range(-4, 5):
                for cy in range(-4, 5):
                    for d in range(4):
                        w = wedge_triangles([cx], [cy], [d], 1.0, (0.0, 0.0))
                        hit = triangle_depth(tri, np.repeat(w, len(tri), axis=0)).max()
                        if hit > 1e-4:
                            assert (cx, cy, d) in table, (p.kind, p.src, (cx, cy, d))
        assert len(part_hulls(q0, q1)) > 0


def test_moves_are_priced_as_driven_and_recorded(robot, tmp_path):
    ws = load_map("scenario2", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    model = EnergyModel.build(robot, "paper")
    for m in p.moves:
        parts = m.motion
        assert parts and m.terms is not None and m.clearance_m >= 0
        swings = [(a["shape"], b["shape"]) for a, b in zip(parts[:-1], parts[1:], strict=True)
                  if b["kind"] == "swing"]
        tf = sum(model.transformation[u, v] for u, v in swings)
        first = parts[0]
        if first["kind"] == "swing":
            tf += model.transformation[int(p.tiles.morph[m.src]), first["shape"]]
        assert m.terms[1] == pytest.approx(tf)
    doc = plan_to_dict(p, plan_motion(p))
    assert len(doc["moves"]) == len(p.moves)
    assert len(doc["unreachable_tiles"]) == len(p.unreachable)
    assert {"method", "motion", "clearance_m", "cost"} <= set(doc["moves"][0])


def test_unreachable_tile_is_reported_left_out_and_uncovered(robot, tmp_path, capsys):
    ws = from_text(POCKET, robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    assert len(p.unreachable) == 1
    u = p.unreachable[0]
    gone = {tuple(b) for b in u["blocks"]}
    toured = {tuple(b) for t in p.tiles.blocks.tolist() for b in t}
    assert not gone & toured
    cx, cy, d = ws.wedge_of(p.tiling.uncovered)
    assert gone <= set(zip(cx.tolist(), cy.tolist(), d.tolist(), strict=True))
    m = plan_motion(p)
    assert not audit_motion(m, ws.free, robot.cell_size_m, ws.origin)["colliding"]
    path = tmp_path / "pocket.txt"
    path.write_text(POCKET)
    assert cli_main(["plan", str(path), "--out", str(tmp_path / "o"), "--tiling", "coverage"]) == 0
    out = capsys.readouterr().out
    assert "1 tile(s) unreachable without a collision" in out
    doc = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert len(doc["unreachable_tiles"]) == 1


def test_a_map_where_nothing_can_move_is_one_line_exit_2(robot, tmp_path, capsys):
    path = tmp_path / "stuck.txt"
    path.write_text(STUCK)
    assert cli_main(["plan", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = [e for e in capsys.readouterr().err.strip().splitlines() if "error" in e]
    assert len(err) == 1 and "no tile can be reached from another" in err[0]
    assert "Traceback" not in "".join(err)


def test_moves_respect_the_lower_bound_and_chain_their_parts(robot):
    # the solver's far-pair price must be a lower bound of every planned move, direct or
    # searched, and a move's parts must follow one another without jumps
    ws = load_map("scenario2", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    from htetran_opt.planning.move_costs import MovePricer, TileNodes

    n = TileNodes.of(g, p.tiles)
    pricer = MovePricer(g, p.tiles, n)
    pairs = list(zip(p.order[:-1], p.order[1:], strict=True))[:25]
    for a, b in pairs:
        lb = float(pricer.lower_bound([a], [b])[0])
        moves = [g.search(int(n.node[a]), int(n.node[b])),
                 g.direct(int(n.config[a]), n.offset[a], int(n.config[b]), n.offset[b])]
        assert moves[0] is not None
        for mv in (m for m in moves if m is not None):
            assert mv.cost >= lb - 1e-9
            q = g.pose(int(n.config[a]), n.offset[a])
            for part in mv.parts:
                assert np.allclose(part.q_from[[0, 1, 3, 4, 5]], q[[0, 1, 3, 4, 5]])
                q = part.q_to
            end = g.pose(int(n.config[b]), n.offset[b])
            assert np.allclose(q[[0, 1, 3, 4, 5]], end[[0, 1, 3, 4, 5]])
            assert abs(np.sin((q[2] - end[2]) / 2)) < 1e-9


@pytest.mark.parametrize("text", ["[limits]\nplanar_v_mps = 0\n", "[limits]\nhinge_w_radps = 0\n",
                                  "[hinges]\nh2_range_deg = [270.0, 270.0]\n"])
def test_a_robot_that_cannot_move_is_one_line_exit_2(tmp_path, capsys, text):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    assert cli_main(["plan", "scenario2", "--robot", str(path), "--out", str(tmp_path / "o"),
                     "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()
