"""Objectives: closed-form move prices against the exported trajectory, the objective names,
and the solver minimising the chosen objective."""

import numpy as np
import pytest

import trajectories as tj
from htetran_opt.maps.workspace import from_text
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.pricing import MovePricing, motion_prices
from htetran_opt.planning.objectives import combine, weight_of
from htetran_opt.planning.params import ParamsError, PlanParams
from htetran_opt.planning.pipeline import plan

ROOM = """\
..........
..........
....##....
..........
..........
"""


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def plans(robot):
    ws = from_text(ROOM, robot.cell_size_m, name="room")
    out = {}
    for obj in ("cost-weight", "time", "energy"):
        out[obj] = plan(ws, robot, PlanParams(objective=obj, solver="nearest+oropt", seed=0))
    return out


def test_every_priced_move_within_one_percent_of_its_trajectory(plans, robot):
    pricing = MovePricing.of(robot)
    runs = 0
    for p in plans.values():
        motion = plan_motion(p)
        for tour, units in zip(motion.tours, motion_prices(motion, pricing), strict=True):
            # a move is every segment between two tiles (a planned move can have several);
            # a straight run driven without stopping joins the moves it passes through
            owner = {}
            for r in tour.records:
                owner.setdefault((r.src, r.dst), set()).add(r.index)
            unit_of = {k: i for i, (ks, _, _) in enumerate(units) for k in ks}
            groups: dict[int, set[int]] = {}
            for segs in owner.values():
                ids = {unit_of[k] for k in segs}
                root = min(ids)
                for i in ids:
                    groups.setdefault(root, set()).update(units[i][0])
            for segs in groups.values():
                segs = sorted(segs)
                priced = [u for u in units if u[0][0] in segs]
                time_traj = sum(tour.records[k].duration_s for k in segs)
                energy_traj = float(tour.report.segment_motion_J[segs].sum())
                assert sum(u[1] for u in priced) == pytest.approx(time_traj, rel=0.01)
                assert sum(u[2] for u in priced) == pytest.approx(energy_traj, rel=0.01)
            runs += len(tour.trajectory.runs)
            # and the whole tour: times to rounding, energies to the sampling
            assert sum(u[1] for u in units) == pytest.approx(tour.report.time_s, rel=1e-9)
            assert sum(u[2] for u in units) == pytest.approx(tour.report.motion_J, rel=1e-3)
    assert runs > 0  # the room has straight runs driven without stopping


def test_direct_move_price_against_a_built_trajectory(robot):
    # square -> parallelogram with a quarter turn and a 0.9 m drive, built the way the planner
    # moves (one swing per segment along the shape path, then the turn and the drive)
    from htetran_opt.model.lattice import MORPHOLOGIES
    from htetran_opt.model.morphology import servo_angles_rad
    from htetran_opt.motion.kinematics import segment_loads
    from htetran_opt.motion.primitives import lattice

    pricing = MovePricing.of(robot)
    servo = servo_angles_rad(robot)
    path = lattice(servo).shape_path[(0, 4)]
    assert len(path) >= 3  # a real multi-swing shape change
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([0.54, 0.72, np.pi / 2])
    wp = [np.r_[start, servo[m]] for m in path] + [np.r_[goal, servo[4]]]
    wp.pop(-2)  # the last swing shares its segment with the turn and the drive
    traj = tj.build_trajectory(np.array(wp), pricing.limits)
    loads = [segment_loads(robot, MORPHOLOGIES[u], MORPHOLOGIES[w])
             for u, w in zip(path[:-1], path[1:], strict=True)]
    rep = tj.energy(traj, loads, pricing.power, rate_hz=400)

    class Two:  # the two tiles as the pricing sees them
        morph = np.array([0, 4])
        xy = np.array([start[:2], goal[:2]])
        heading = np.array([start[2], goal[2]])

    t, e = pricing.direct(Two, np.array([0]), np.array([1]))
    assert t[0] == pytest.approx(traj.duration, rel=1e-9)
    assert e[0] == pytest.approx(rep.motion_J, rel=1e-3)
    assert rep.transformation_J > rep.orientation_J > 0.0  # a real shape change and turn


def test_matrices_agree_with_direct_and_scale(robot):
    pricing = MovePricing.of(robot)

    class Tiles:
        morph = np.array([0, 1, 2, 3, 4, 0])
        xy = np.random.default_rng(0).uniform(0, 3, (6, 2))
        heading = np.array([0, 1, 2, 3, 0, 1]) * np.pi / 2

        def __len__(self):
            return 6

    T, E = pricing.matrices(Tiles(), chunk=4)
    a, b = np.nonzero(~np.eye(6, dtype=bool))
    t, e = pricing.direct(Tiles, a, b)
    assert np.allclose(T[a, b], t) and np.allclose(E[a, b], e)
    assert (np.diag(T) == 0).all() and (T[a, b] > 0).all()
    T2, _ = pricing.matrices(Tiles(), factor=np.full((6, 6), 2.0))
    assert (T2[a, b] > T[a, b]).all()  # longer drives take longer


def test_objective_names_and_weights():
    assert PlanParams(objective="weighted:0.250").objective == "weighted:0.25"
    assert weight_of("time") == 1.0 and weight_of("energy") == 0.0
    assert weight_of("weighted:0.25") == 0.25
    with pytest.raises(ParamsError, match="did you mean 'time'"):
        PlanParams(objective="tme")
    for bad in ("weighted:1.5", "weighted:-0.1", "weighted", "weighted:nan", "weighted:x"):
        with pytest.raises(ParamsError, match=r"W in \[0, 1\]"):
            PlanParams(objective=bad)


def test_weighted_objective_mixes_time_and_energy(robot):
    pricing = MovePricing.of(robot)
    t, e = np.array([pricing.cell_time, 0.0]), np.array([0.0, pricing.cell_energy])
    assert combine("weighted:1", pricing, t, e).tolist() == [1.0, 0.0]
    assert combine("weighted:0", pricing, t, e).tolist() == [0.0, 1.0]
    assert combine("weighted:0.25", pricing, t, e) == pytest.approx([0.25, 0.75])


def test_solver_minimises_the_chosen_objective(robot):
    # exact tours on the objective's matrix: the solver's time tour is no slower on the time
    # matrix than the cost-weight tour, and the time plan drives faster
    import htetran_opt.planning.objectives as ob

    ws = from_text(ROOM, robot.cell_size_m, name="room")
    seen = {}
    real = ob.objective_problem

    def spy(problem, objective, *args, **kw):
        out = real(problem, objective, *args, **kw)
        seen[objective] = out
        return out

    pl = __import__("htetran_opt.planning.pipeline", fromlist=["objective_problem"])
    pl.objective_problem = spy
    try:
        # pose choice off: the tours compared are priced in the tiler's configurations
        out = {o: plan(ws, robot, PlanParams(objective=o, solver="exact", seed=0, time_limit=20,
                                             pose_choice=False))
               for o in ("cost-weight", "time")}
    finally:
        pl.objective_problem = real
    cost = seen["time"].cost
    order = list(out["cost-weight"].tours[0].result.order)
    on_time = sum(cost[i, j] for i, j in zip(order, order[1:] + order[:1], strict=True))
    # the solver's own tour (before the re-ordering for straight runs, planning.run_tours)
    steps = out["time"].tours[0].result.steps
    solver_steps = [s for s in steps if s["solver"] != "runs"]
    assert solver_steps[-1]["cost"] <= on_time * (1 + 1e-9)
    driven = {o: plan_motion(p).totals().report.time_s for o, p in out.items()}
    assert driven["time"] < driven["cost-weight"]
    if len(solver_steps) == len(steps):  # not re-ordered: the matrix predicts the time
        assert out["time"].tours[0].result.cost == pytest.approx(driven["time"], rel=0.10)
    assert out["time"].cost.total > 0  # cost weight reported beside it


def test_bench_objectives_sweep_labels_and_refusals(tmp_path):
    from htetran_opt.bench.suites import SuiteError, builtin_suite, with_objectives

    suite = builtin_suite("generated", solver_names=["nearest+oropt"], seeds=1, sizes=[20])
    swept = with_objectives(suite, ["time", "energy", "weighted:0.250"])
    assert len(swept.runs) == 3 * len(suite.runs)
    assert [r.config.objective for r in swept.runs[:3]] == ["time", "energy", "weighted:0.25"]
    assert len({r.instance_key for r in swept.runs if r.map == suite.runs[0].map}) == 1
    with pytest.raises(SuiteError, match="did you mean 'time'"):
        with_objectives(suite, ["tme"])
    with pytest.raises(SuiteError, match=r"W in \[0, 1\]"):
        with_objectives(suite, ["weighted:1.5"])


def test_bad_power_values_name_the_key(tmp_path):
    from htetran_opt.errors import RobotConfigError

    for key, value in (("servo_hold_W", -1.0), ("turn_mu", "nan"), ("drive_efficiency", 1.5)):
        f = tmp_path / f"{key}.toml"
        f.write_text(f"[power]\n{key} = {value}\n")
        with pytest.raises(RobotConfigError, match=f"power.{key}"):
            load_robot(f)


def _priced_one_at_a_time(parts, pricing, world):
    # a move's parts priced on their own, pose by pose (how parts_price priced them before
    # parts_prices): a swing, then a spin, then a drive make one segment; a part of an
    # earlier kind starts the next; each segment's ends mapped to metres one pose at a time
    from trajectories.closed_form import segment_cost

    rank = {"swing": 0, "spin": 1, "drive": 2}
    segs, last = [], -1
    for p in parts:
        if segs and rank[p.kind] > last:
            segs[-1].append(p)
        else:
            segs.append([p])
        last = rank[p.kind]
    if not segs:
        return 0.0, 0.0
    q0 = np.array([world(s[0].q_from) for s in segs])
    q1 = np.array([world(s[-1].q_to) for s in segs])
    coef = np.array([pricing.coef[s[0].morph_from, s[-1].morph_to] for s in segs])
    t, e = segment_cost(q0, q1, pricing.limits, coef)
    return float(t.sum()), float(e.sum())


def test_moves_priced_together_as_one_at_a_time(robot):
    # parts_prices prices many planned moves in one closed-form call, planned_prices once per
    # move: the same figures as a plain loop pricing each move on its own, and parts_price
    from htetran_opt.model.energy import EnergyModel
    from htetran_opt.motion.moves import MoveGraph
    from htetran_opt.motion.pricing import parts_price, parts_prices
    from htetran_opt.planning.objectives import planned_prices

    ws = from_text(ROOM, robot.cell_size_m, name="room")
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    pricing = MovePricing.of(robot)
    rng = np.random.default_rng(2)
    moves = []
    for u, v in rng.integers(0, g.n_nodes, size=(60, 2)):
        mv = g.search(int(u), int(v)) if u != v else None
        if mv is not None:
            moves.append(mv)
    moves.append(moves[0])  # a move twice
    assert len({len(m.parts) for m in moves}) > 3  # moves of many lengths
    one = np.array([_priced_one_at_a_time(m.parts, pricing, g.world) for m in moves])
    assert len(np.unique(one[:, 0])) > 3  # not one figure for all
    t, e = parts_prices([m.parts for m in moves], pricing, g.world)
    assert np.array_equal(t, one[:, 0]) and np.array_equal(e, one[:, 1])
    assert [list(parts_price(m.parts, pricing, g.world)) for m in moves] == one.tolist()
    assert (t > 0).all() and (e > 0).all()
    for _ in range(2):  # priced, then looked up
        t2, e2 = planned_prices(moves, pricing, g)
        assert np.array_equal(t2, one[:, 0]) and np.array_equal(e2, one[:, 1])
    assert parts_prices([], pricing)[0].shape == (0,)
