"""Plan -> trajectories: poses, loads, rest at the waypoints, the blend footprint check, report."""

import math

import numpy as np
import pytest

import trajectories as tj
from htetran_opt import motion as mo
from htetran_opt.errors import PlanFileError
from htetran_opt.files import motion_doc as md
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.maps.workspace import Workspace, from_text
from htetran_opt.model.energy import wrap_angle
from htetran_opt.model.lattice import MORPHOLOGIES, Placement, vertex, wedge_centroid
from htetran_opt.model.morphology import orientation_levers, servo_angles_rad, transformation_table
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.pipeline import plan

# DESIGN §3 table, degrees; as servo values of the default ranges (h1 in [90, 270]).
TABLE_DEG = {
    "square": (270, 270, 270),
    "triangle": (270, 180, 270),
    "rectangle": (270, 180, 90),
    "curve": (270, 270, 180),
    "parallelogram": (90, 180, 270),
}


def pose_of(p: Placement, robot, origin=(0.0, 0.0)) -> np.ndarray:
    x, y = p.waypoint
    h = np.radians(TABLE_DEG[p.morphology])
    return np.array([x * robot.cell_size_m + origin[0], y * robot.cell_size_m + origin[1],
                     p.heading_rad, *h])


def test_servo_angles_are_the_morphology_table(robot):
    servo = servo_angles_rad(robot)
    for m, shape in enumerate(MORPHOLOGIES):
        assert np.degrees(servo[m]) == pytest.approx(TABLE_DEG[shape])


@pytest.mark.parametrize("shape", MORPHOLOGIES)
@pytest.mark.parametrize("rotation", range(4))
def test_pose_places_the_blocks_of_every_placement(robot, shape, rotation):
    origin = (0.4, -1.3)
    p = Placement(shape, rotation, (2, -1))
    q = mo.poses([MORPHOLOGIES.index(shape)], [np.array(p.waypoint) * robot.cell_size_m
                                               + origin], [p.heading_rad], robot)
    assert q[0] == pytest.approx(pose_of(p, robot, origin))
    got = mo.block_vertices(q, robot.cell_size_m)[0]
    want = np.array([[vertex(w, n) for n in "RPQ"] for w in p.blocks]) * robot.cell_size_m
    assert got == pytest.approx(want + origin, abs=1e-12)


def small_plan(robot, text, *, closed=True, tiling="backtrack"):
    ws = from_text(text, robot.cell_size_m, name="t", origin=(0.5, 0.25))
    return plan(ws, robot, PlanParams(tiling=tiling, closed=closed))


ROOM = """\
F.....7
..#....
L.....J
"""


@pytest.fixture(scope="module")
def room_plan(robot):
    return small_plan(robot, ROOM)


def test_tile_poses_match_the_tiles(robot, room_plan):
    t = room_plan.tiles
    q = mo.tile_poses(t, robot)
    assert q[:, :2] == pytest.approx(t.xy)
    assert q[:, 2] == pytest.approx(t.heading)
    assert np.degrees(q[:, 3:]) == pytest.approx(
        np.array([TABLE_DEG[MORPHOLOGIES[m]] for m in t.morph], dtype=float))
    got = mo.block_vertices(q, robot.cell_size_m)
    want = mo.wedge_vertices(t.blocks, robot.cell_size_m, room_plan.workspace.origin)
    assert np.abs(got - want).max() < 1e-12
    # B2's centroid is the waypoint
    assert got[:, 1].mean(axis=1) == pytest.approx(t.xy)


def test_loads_hand_example_square_to_parallelogram(robot):
    ld = mo.segment_loads(robot, "square", "parallelogram")
    m = robot.blocks_kg
    leg, a = robot.leg_m, robot.cell_size_m
    assert ld.planar == tuple((mb, 1.0) for mb in m)
    # parallelogram blocks S(0,0) E(0,0) W(1,0) N(1,0): centroid (1, 1/2); B1, B4 are
    # sqrt(13)/6 cells from it, B2, B3 1/6 cell
    r = np.array([math.sqrt(13) / 6, 1 / 6, 1 / 6, math.sqrt(13) / 6]) * a
    assert np.array(ld.heading) == pytest.approx(np.column_stack([m, r]))
    # h1 270 -> 90 swings B1 about the R hinge: leg * sqrt(2) / 3
    assert np.array(ld.h1) == pytest.approx(np.array([[m[0], leg * math.sqrt(2) / 3]]))
    # h2 270 -> 180 swings B3 (leg * sqrt(5) / 3 from B2.P) and B4 (still square: E(0,0),
    # centroid (5/6, 1/2), from B2.P = (0, 1): sqrt(34) / 6 cells)
    assert np.array(ld.h2) == pytest.approx(
        np.array([[m[2], leg * math.sqrt(5) / 3], [m[3], math.sqrt(34) / 6 * a]]))
    assert ld.h3 == ()  # 270 -> 270: h3 does not turn


def test_loads_agree_with_the_kinematic_energy_profile(robot):
    servo = servo_angles_rad(robot)
    table = transformation_table(robot, "kinematic")
    levers = orientation_levers(robot, "kinematic")
    for i, src in enumerate(MORPHOLOGIES):
        for j, dst in enumerate(MORPHOLOGIES):
            ld = mo.segment_loads(robot, src, dst)
            work = sum(abs(servo[j, h] - servo[i, h]) * sum(mb * r for mb, r in pairs)
                       for h, pairs in enumerate((ld.h1, ld.h2, ld.h3)))
            assert work == pytest.approx(table[i, j])
            assert sum(mb * r for mb, r in ld.heading) == pytest.approx(levers[j])
            if i == j:
                assert ld.h1 == ld.h2 == ld.h3 == ()


def test_limits_and_power_model_come_from_the_robot(robot):
    lim, pm = mo.robot_limits(robot), mo.robot_power_model(robot)
    assert lim.planar.as_tuple() == (robot.planar_v_mps, robot.planar_a_mps2,
                                     robot.planar_j_mps3)
    assert lim.heading.as_tuple() == (robot.heading_w_radps, robot.heading_a_radps2,
                                      robot.heading_j_radps3)
    assert all(h.as_tuple() == (robot.hinge_w_radps, robot.hinge_a_radps2,
                                robot.hinge_j_radps3) for h in lim.hinge)
    assert (pm.rolling_coefficient, pm.gravity, pm.idle_power_W,
            pm.copper_coefficient_W_per_N2) == (robot.rolling_mu, robot.gravity_mps2,
                                                robot.idle_W, robot.copper_loss_W_per_N2)


@pytest.mark.parametrize("mode", ["sequential", "blended"])
@pytest.mark.parametrize("closed", [True, False])
def test_segments_start_and_end_at_rest_at_their_waypoints(robot, mode, closed):
    p = small_plan(robot, ROOM, closed=closed)
    # nonstop=False: stop at every waypoint (straight runs otherwise pass them without stopping)
    motion = mo.plan_motion(p, mode=mode, nonstop=False)
    (tour,) = motion.tours
    q = mo.tile_poses(p.tiles, robot)
    n = len(p.tiles)
    moves = [r for r in tour.records if r.part == 0]  # routed moves have several parts
    assert len(moves) == (n if closed else n - 1)
    assert tour.n_segments == len(moves) + sum(len(v) for v in motion.vias.values())
    stops = list(p.order) + ([p.order[0]] if closed else [])
    assert [(r.src, r.dst) for r in moves] == list(zip(stops[:-1], stops[1:], strict=True))
    traj = tour.trajectory
    for seg, rec in zip(traj.segments, tour.records, strict=True):
        ends = traj.evaluate([seg.t_start, seg.t_end])
        assert np.abs(ends.qd).max() < 1e-9 and np.abs(ends.qdd).max() < 1e-9
        for k, tile, at_tile in ((0, rec.src, rec.part == 0),
                                 (1, rec.dst, rec.part == rec.parts - 1)):
            if at_tile:
                want = q[tile].copy()
            else:  # a via pose of the planned move (part j ends at via j, starts at via j - 1)
                via = np.asarray(motion.vias[(rec.src, rec.dst)], dtype=float)
                want = via[rec.part - 1 + k].copy()
                if want.shape[-1] != 6:  # anchor-only vias: the destination's shape
                    want = np.r_[want, q[rec.dst][2:]]
            got = ends.q[k].copy()
            got[2] = wrap_angle(got[2] - want[2])
            want[2] = 0.0
            assert got == pytest.approx(want, abs=1e-9)
    if closed:
        assert tour.records[-1].dst == tour.records[0].src


WALL = """\
.......
.......
...#...
.......
.......
"""


def wall_case(robot, text):
    ws = from_text(text, robot.cell_size_m, name="wall")
    tiles = [Placement("square", 0, (1, 2)), Placement("square", 1, (5, 2))]
    q = np.array([pose_of(t, robot) for t in tiles])
    morph = np.array([MORPHOLOGIES.index(t.morphology) for t in tiles])
    return mo.build_motion(q, morph, [(1, [0, 1])], robot, closed=False, mode="blended",
                           footprint=mo.Footprint.from_workspace(ws))


def test_blend_through_a_wall_falls_back_and_says_why(robot):
    (rec,) = wall_case(robot, WALL).tours[0].records
    assert rec.mode == "sequential"
    assert "swept footprint leaves free space" in rec.fallback_reason
    assert "(3, 2," in rec.fallback_reason  # the wall cell
    (clear,) = wall_case(robot, WALL.replace("#", ".")).tours[0].records
    assert clear.mode == "blended" and clear.fallback_reason is None
    assert clear.duration_s < rec.duration_s


def test_blend_check_rejects_leaving_the_map(robot):
    # the same rotation about B2 in a one-row corridor sweeps out of the map
    ws = from_text("........\n", robot.cell_size_m)
    p0, p1 = Placement("square", 0, (1, 0)), Placement("square", 1, (3, 0))
    q = np.array([pose_of(p0, robot), pose_of(p1, robot)])
    m = mo.build_motion(q, np.zeros(2, int), [(1, [0, 1])], robot, closed=False,
                        mode="blended", footprint=mo.Footprint.from_workspace(ws))
    assert m.tours[0].records[0].mode == "sequential"
    hit = m.tours[0].records[0].fallback_reason
    assert ", 1," in hit or ", -1," in hit  # a wedge in the row above or below the map


def _erode(tri, r):
    """Triangles (k, 3, 2) shrunk inward by r (scaled about the incentre)."""
    a = np.linalg.norm(tri[:, [1, 2, 0]] - tri[:, [2, 0, 1]], axis=-1)  # opposite sides
    inc = (a[:, :, None] * tri).sum(axis=1) / a.sum(axis=1, keepdims=True)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    rho = 2 * area / a.sum(axis=1)
    return inc[:, None] + (tri - inc[:, None]) * ((rho - r) / rho)[:, None, None]


def _orient(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (
        b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _overlap(t1, t2, eps=1e-13):
    """Positive-area overlap of triangle pairs (k, 3, 2): an edge crossing or a vertex strictly
    inside the other triangle (an independent test, not the separating-axis one)."""
    def inside(p, t):  # p (k, 3, 2) vertices, t (k, 3, 2) CCW or CW triangle
        s = [_orient(t[:, i, None], t[:, (i + 1) % 3, None], p) for i in range(3)]
        return ((s[0] > eps) & (s[1] > eps) & (s[2] > eps)
                | (s[0] < -eps) & (s[1] < -eps) & (s[2] < -eps)).any(axis=1)
    hit = inside(t1, t2) | inside(t2, t1)
    for i in range(3):
        p1, p2 = t1[:, i], t1[:, (i + 1) % 3]
        for j in range(3):
            q1, q2 = t2[:, j], t2[:, (j + 1) % 3]
            hit |= ((_orient(p1, p2, q1) * _orient(p1, p2, q2) < -eps)
                    & (_orient(q1, q2, p1) * _orient(q1, q2, p2) < -eps))
    return hit


def blocked_triangles(ws, robot, pad=4):
    ny, nx, _ = ws.free.shape
    obs = [[vertex((cx, cy, d), n) for n in "RPQ"]
           for cx in range(-pad, nx + pad) for cy in range(-pad, ny + pad) for d in range(4)
           if not (0 <= cx < nx and 0 <= cy < ny and ws.free[cy, cx, d])]
    return np.array(obs) * robot.cell_size_m + np.asarray(ws.origin)


def deep_overlaps(traj, seg, obs, robot, r, dt=0.004):
    """Samples of ``seg`` where a block, eroded by r, overlaps a blocked wedge ``obs``."""
    t = np.arange(seg.t_start, seg.t_end + dt, dt)
    v = mo.block_vertices(traj.evaluate(np.minimum(t, seg.t_end)).q, robot.cell_size_m)
    tris = _erode(v.reshape(-1, 3, 2), r)
    lo, hi = tris.min(axis=1), tris.max(axis=1)
    olo, ohi = obs.min(axis=1), obs.max(axis=1)
    near = ((ohi > lo.min(axis=0)) & (olo < hi.max(axis=0))).all(axis=1)
    obs, olo, ohi = obs[near], olo[near], ohi[near]
    ti, oi = np.nonzero(((hi[:, None] > olo[None]) & (ohi[None] > lo[:, None])).all(-1))
    return int(_overlap(tris[ti], obs[oi]).sum())


def test_accepted_blends_never_overlap_obstacles(robot):
    """Every blended segment of a plan on the default map passes an independent, dense
    overlap test; the rejected ones, planned blended anyway, do collide under that test."""
    from htetran_opt.maps import load_map

    ws = load_map("scenario1", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="backtrack"))
    motion = mo.plan_motion(p, mode="blended")
    (tour,) = motion.tours
    traj = tour.trajectory
    blended = [s for s in traj.segments if s.mode == "blended"]
    rejected = [r.index for r in tour.records if r.fallback_reason]
    assert blended and rejected
    obs = blocked_triangles(ws, robot)
    for seg in blended:
        assert deep_overlaps(traj, seg, obs, robot, mo.CONTACT_TOL_M) == 0, seg.index
    # the test has teeth: blending the rejected segments does collide
    q = [s.q_start for s in traj.segments] + [traj.segments[-1].q_goal]
    forced = tj.build_trajectory(q, motion.limits, mode="blended")
    assert all(deep_overlaps(forced, forced.segments[k], obs, robot, 0.0) > 0 for k in rejected)


def test_blend_without_a_map_falls_back_for_every_segment(robot, room_plan):
    doc = plan_to_dict(room_plan, mo.plan_motion(room_plan))
    del doc["trajectory"]["free_mask_hex"]
    m = md.motion_from_doc(doc, robot, mode="blended")
    recs = m.tours[0].records
    assert all(r.mode == "sequential" and "free-space mask" in r.fallback_reason
               for r in recs)


@pytest.mark.parametrize("mode", ["sequential", "blended"])
def test_report_split_sums_to_the_total_and_doc_round_trips(robot, room_plan, mode):
    motion = mo.plan_motion(room_plan, mode=mode)
    doc = plan_to_dict(room_plan, motion)
    t = doc["trajectory"]
    assert t["translation_J"] + t["transformation_J"] + t["orientation_J"] == pytest.approx(
        t["energy_J"], rel=1e-12)
    assert t["energy_J"] > t["idle_J"] > 0
    assert t["idle_J"] == pytest.approx(robot.idle_W * t["time_s"])
    assert t["time_s"] == pytest.approx(sum(s["duration_s"] for s in t["segments"]))
    assert t["energy_J"] == pytest.approx(sum(s["energy_J"] for s in t["segments"]))
    assert t["cost_weight"] == pytest.approx(room_plan.cost.to_dict())
    assert sum(s["part"] == 0 for s in t["segments"]) == len(room_plan.tiles)  # closed tour
    assert t["segments_total"] == len(t["segments"])
    assert t["segments_blended"] + (mode == "blended") * t["segments_fallback"] == (
        t["segments_total"] if mode == "blended" else 0)
    # rebuilding from the document gives the same trajectory (blended uses the stored mask)
    again = md.motion_from_doc(doc, robot, mode=mode)
    assert again.totals().to_dict() == pytest.approx(motion.totals().to_dict(), rel=1e-12)
    assert [r.mode for r in again.tours[0].records] == [s["mode"] for s in t["segments"]]


def test_separate_regions_are_separate_trajectories(robot):
    tiles = [Placement("square", 0, (0, 0)), Placement("square", 0, (1, 0)),
             Placement("triangle", 0, (6, 0)), Placement("square", 2, (8, 0)),
             Placement("square", 0, (9, 0))]
    q = np.array([pose_of(t, robot) for t in tiles])
    morph = np.array([MORPHOLOGIES.index(t.morphology) for t in tiles])
    motion = mo.build_motion(q, morph, [(2, [2, 4, 3]), (1, [1, 0])], robot)
    assert [t.n_segments for t in motion.tours] == [3, 2]
    for tour in motion.tours:  # each starts at rest at t = 0 on its own first tile
        assert tour.trajectory.segments[0].t_start == 0.0
        assert tour.trajectory.q0 == pytest.approx(q[tour.tiles[0]])
        assert tour.records[-1].dst == tour.tiles[0]
    assert mo.export_names(motion, "rosbag") == ["trajectory_bag", "trajectory_region1_bag"]
    tot = motion.totals()
    assert tot.report.time_s == pytest.approx(sum(t.report.time_s for t in motion.tours))
    assert tot.report.energy_J == pytest.approx(sum(t.report.energy_J for t in motion.tours))


def test_routed_moves_pass_their_via_points(robot, room_plan):
    motion = mo.plan_motion(room_plan)
    doc = plan_to_dict(room_plan, motion)
    a, b = room_plan.order[0], room_plan.order[1]
    via = [[0.1, 0.2], [0.3, 0.4]]
    old = [v for v in doc["trajectory"]["vias"] if (v["from"], v["to"]) != (a, b)]
    before = motion.tours[0].n_segments - len(motion.vias.get((a, b), ()))
    doc["trajectory"]["vias"] = old + [{"from": a, "to": b, "points": via}]
    routed = md.motion_from_doc(doc, robot)
    (tour,) = routed.tours
    assert tour.n_segments == before + 2
    recs = tour.records[:3]
    assert [(r.src, r.dst, r.part, r.parts) for r in recs] == [
        (a, b, 0, 3), (a, b, 1, 3), (a, b, 2, 3)]
    q = mo.tile_poses(room_plan.tiles, robot)
    traj = tour.trajectory
    for k, p in enumerate(via):
        end = traj.evaluate([traj.segments[k].t_end])
        assert end.q[0, :2] == pytest.approx(p)
        assert end.q[0, 3:] == pytest.approx(q[b, 3:])  # the shape changes at the source
        assert np.abs(end.qd).max() < 1e-9
    assert sorted(map(str, md.trajectory_section(routed)["vias"])) == sorted(
        map(str, doc["trajectory"]["vias"]))
    doc["trajectory"]["vias"] = [{"from": a, "to": b, "points": [[0.1]]}]
    with pytest.raises(PlanFileError, match=r"trajectory.vias\[0\]"):
        md.motion_from_doc(doc, robot)


def test_single_tile_region_has_no_segments(robot):
    ws = Workspace(np.ones((1, 1, 4), dtype=bool), robot.cell_size_m, name="one")
    p = plan(ws, robot, PlanParams(tiling="backtrack"))
    m = mo.plan_motion(p, mode="blended")
    assert m.tours[0].n_segments == 0 and m.totals().report.energy_J == 0.0
    assert len(m.samples(100.0)[0]) == 1


def test_free_mask_hex_round_trip():
    rng = np.random.default_rng(3)
    free = rng.random((5, 7, 4)) < 0.6
    rows = md.free_mask_hex(free)
    assert len(rows) == 5 and all(len(r) == 7 for r in rows)
    assert (md._free_mask_from_hex(rows, 7, 5, "x") == free).all()
    # wedge bits: S = 1, E = 2, N = 4, W = 8
    one = np.zeros((1, 1, 4), dtype=bool)
    one[0, 0, 2] = True
    assert md.free_mask_hex(one) == ["4"]
    assert wedge_centroid((0, 0, 2)) == pytest.approx((0.5, 5 / 6))
