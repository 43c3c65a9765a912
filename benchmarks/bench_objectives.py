"""Objectives the robot pays: time and energy plans against the cost-weight plan, the
energy-time front, and the speed of the closed-form pricing and of the trajectory stage.

Per map (the built-in maps and generated rooms of 50-100 tiles), one tiling (auto, seed 0) is
toured with the default solver under every objective; the plans are driven (sequential,
non-stop straight runs) and measured by their exported trajectories. Prints the ratios the
issue's targets name, in one run:

    python benchmarks/bench_objectives.py [--maps scenario1,...,random_room:50] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import htetran_opt as ht
import trajectories as tj
from htetran_opt.bench import measure
from htetran_opt.bench.measure import recorded_command
from htetran_opt.instances import random_room, random_tileset
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.objectives import objective_problem
from htetran_opt.planning.pipeline import plan

MAPS = "scenario1,scenario2,testbed,random_room:50,random_room:75,random_room:100"
OBJECTIVES = ("cost-weight", "time", "energy", "weighted:0.25", "weighted:0.5",
              "weighted:0.75")


def workspace(spec: str, robot):
    if spec.startswith("random_room:"):
        return random_room(0, int(spec.split(":")[1]), robot.cell_size_m)
    return ht.workspace(spec)


def front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the non-dominated points (both coordinates minimised; duplicates count
    once)."""
    out = []
    for i, (a, b) in enumerate(points):
        dominated = any((c <= a and d <= b and (c < a or d < b)) for c, d in points)
        if not dominated and (a, b) not in [points[j] for j in out]:
            out.append(i)
    return out


def plans(maps: list[str], robot) -> list[str]:
    lines = ["| map | tiles | objective | time (s) | motion energy (J) | idle (J) | cost weight "
             "(kg·m) | front |", "|---|---|---|---|---|---|---|---|"]
    summary = []
    for spec in maps:
        ws = workspace(spec, robot)
        tiling = ht.tile(ws, "auto", seed=0)
        rows = []
        for obj in OBJECTIVES:
            p = plan(ws, robot, ht.PlanParams(objective=obj, seed=0), tiling=tiling)
            tot = plan_motion(p).totals()
            rows.append((obj, tot.report.time_s, tot.motion_energy_J, tot.report.idle_J,
                         float(p.cost.total)))
            print(f"  {spec} {obj}: {tot.report.time_s:.1f} s, {tot.motion_energy_J:.1f} J",
                  file=sys.stderr, flush=True)
        nd = front([(r[1], r[2]) for r in rows])
        for i, (obj, t, e, idle, cw) in enumerate(rows):
            lines.append(f"| {spec} | {len(p.tiles)} | {obj} | {t:.1f} | {e:.1f} | {idle:.1f} | "
                         f"{cw:.2f} | {'yes' if i in nd else ''} |")
        by = {r[0]: r for r in rows}
        summary.append((spec, by["time"][1] / by["cost-weight"][1],
                        by["energy"][2] / by["cost-weight"][2], len(nd)))
    lines += ["", "| map | time plan / cost-weight plan: time | energy plan / cost-weight plan: "
              "motion energy | non-dominated plans |", "|---|---|---|---|"]
    lines += [f"| {s} | {a:.3f} | {b:.3f} | {k} |" for s, a, b, k in summary]
    return lines


def speed(robot) -> list[str]:
    pricing = MovePricing.of(robot)
    tiles = random_tileset(0, 2000, robot.cell_size_m)
    rng = np.random.default_rng(0)
    m = 2_000_000
    src, dst = rng.integers(0, 2000, m), rng.integers(0, 2000, m)
    pricing.direct(tiles, src[:1000], dst[:1000])  # warm
    t0 = time.perf_counter()
    pricing.direct(tiles, src, dst)
    rate = m / (time.perf_counter() - t0)
    # a whole dense objective matrix of 2,000 tiles, from the cost-weight problem's matrix
    import solvers

    model = ht.EnergyModel.build(robot, "paper")
    t0 = time.perf_counter()
    cw = model.matrix(tiles)
    t_cw = time.perf_counter() - t0
    t0 = time.perf_counter()
    objective_problem(solvers.Problem(cw), "time", robot, model, tiles)
    t_dense = time.perf_counter() - t0
    # the trajectory stage: plan and integrate a long chain of tile-to-tile segments
    from htetran_opt.motion.kinematics import poses, robot_limits, segment_loads

    # a real tour's segments (nearest-neighbour order of the tiles, ten laps): short moves
    n_seg = 20_000
    order = np.asarray(solvers.solve(solvers.Problem(cw), "nearest").order)
    idx = np.concatenate([order] * (n_seg // 2000 + 1))[: n_seg + 1]
    q = poses(tiles.morph[idx], tiles.xy[idx], tiles.heading[idx], robot)
    t0 = time.perf_counter()
    traj = tj.build_trajectory(q, robot_limits(robot))
    t_build = time.perf_counter() - t0
    from htetran_opt.model.lattice import MORPHOLOGIES

    loads = [segment_loads(robot, MORPHOLOGIES[a], MORPHOLOGIES[b])
             for a, b in zip(tiles.morph[idx[:-1]], tiles.morph[idx[1:]], strict=True)]
    t0 = time.perf_counter()
    tj.energy(traj, loads, pricing.power)
    t_energy = time.perf_counter() - t0
    return [
        f"- closed-form pricing of tile moves (`MovePricing.direct`, 2,000,000 random moves "
        f"among 2,000 tiles): {rate:,.0f} moves/s",
        f"- dense 2,000-tile time matrix from the cost-weight problem "
        f"(`objective_problem`): {t_dense:.2f} s (the cost-weight matrix itself: {t_cw:.2f} s)",
        f"- trajectory stage, {n_seg:,} sequential segments of a nearest-neighbour tour "
        f"({traj.duration / n_seg:.2f} s each on average): build {n_seg / t_build:,.0f} "
        f"segments/s, energy integration at 100 Hz {n_seg / t_energy:,.0f} segments/s, "
        f"together {n_seg / (t_build + t_energy):,.0f} segments/s",
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=MAPS)
    ap.add_argument("--out", default=None)
    ap.add_argument("--no-plans", action="store_true", help="speed figures only")
    args = ap.parse_args(argv)
    robot = ht.load_robot()
    lines = ["# Objectives: time and energy plans, the front, pricing speed", "",
             f"Command: `{recorded_command('bench_objectives.py', argv or sys.argv[1:])}`", "",
             "Default solver (nearest+oropt), tiling auto seed 0, sequential motion with "
             "non-stop straight runs, power model of robot.toml; 2 CPU cores shared with other "
             "work (timings are indicative).", ""]
    lines += ["## Speed", ""] + speed(robot) + [""]
    if not args.no_plans:
        lines += ["## Plans per objective", ""] + plans(args.maps.split(","), robot)
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
