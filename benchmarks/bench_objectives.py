"""Objectives the robot pays: time and energy plans against the cost-weight plan, the
energy-time front, and the speed of the closed-form pricing and of the trajectory stage.

Per map (the built-in maps and generated rooms of 50-100 tiles), one tiling (auto, seed 0) is
toured with the default solver under every objective; the plans are driven (sequential with
non-stop straight runs, and blended) and measured by their trajectories. ``--paper MAPS``
compares the full pipeline with the paper's (backtracking + exact + sequential). Prints the
ratios the issue's targets name, in one run:

    python benchmarks/bench_objectives.py [--maps scenario1,...,random_room:50]
        [--paper scenario1,scenario2,testbed] [--no-speed] [--no-plans] [--out FILE.md]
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
    """Per map and objective one plan, driven sequentially and blended (where the swept body
    stays clear; elsewhere sequential): the ratios against the cost-weight plan (sequential)
    and the energy-time front over all of them."""
    lines = ["| map | tiles | objective | motion | time (s) | motion energy (J) | idle (J) | "
             "cost weight (kg·m) | pace | kept search | planned in (s, CPU) | front |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    summary = []
    for spec in maps:
        ws = workspace(spec, robot)
        tiling = ht.tile(ws, "auto", seed=0)
        rows = []
        for obj in OBJECTIVES:
            params = ht.PlanParams(objective=obj, seed=0)
            wall, cpu, p = clock(lambda ws=ws, params=params, tiling=tiling: plan(
                ws, robot, params, tiling=tiling))
            kept = ", ".join(str(s["kept"]) for s in p.searches) or "-"
            for mode in ("sequential", "blended"):
                tot = plan_motion(p, mode=mode).totals()
                rows.append((obj, mode, tot.report.time_s, tot.motion_energy_J,
                             tot.report.idle_J, float(p.cost.total), p.params.pace, kept,
                             f"{wall:.1f}, {cpu:.1f}"))
                print(f"  {spec} {obj} {mode}: {tot.report.time_s:.1f} s, "
                      f"{tot.motion_energy_J:.1f} J", file=sys.stderr, flush=True)
        nd = front([(r[2], r[3]) for r in rows])
        for i, (obj, mode, t, e, idle, cw, pace, kept, took) in enumerate(rows):
            lines.append(f"| {spec} | {len(p.tiles)} | {obj} | {mode} | {t:.1f} | {e:.1f} | "
                         f"{idle:.1f} | {cw:.2f} | {pace:g} | {kept} | {took} | "
                         f"{'yes' if i in nd else ''} |")
        by = {(r[0], r[1]): r for r in rows}
        seq = "sequential"
        summary.append((spec, by["time", seq][2] / by["cost-weight", seq][2],
                        by["energy", seq][3] / by["cost-weight", seq][3], len(nd)))
    lines += ["", "| map | time plan / cost-weight plan: time (sequential) | energy plan / "
              "cost-weight plan: motion energy (sequential) | distinct non-dominated plans |",
              "|---|---|---|---|"]
    lines += [f"| {s} | {a:.3f} | {b:.3f} | {k} |" for s, a, b, k in summary]
    return lines


def clock(fn, repeat: int = 1):
    """Best wall and best CPU time [s] of ``repeat`` calls, and the last value (shared cores:
    the CPU time is the steadier figure)."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        val = fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu, val


def speed(robot) -> list[str]:
    import solvers
    from htetran_opt.model.lattice import MORPHOLOGIES
    from htetran_opt.motion.kinematics import poses, robot_limits, segment_loads

    pricing = MovePricing.of(robot)
    tiles = random_tileset(0, 2000, robot.cell_size_m)
    rng = np.random.default_rng(0)
    m = 2_000_000
    src, dst = rng.integers(0, 2000, m), rng.integers(0, 2000, m)
    pricing.direct(tiles, src[:1000], dst[:1000])  # warm
    w_price, c_price, _ = clock(lambda: pricing.direct(tiles, src, dst), repeat=3)
    # a whole dense objective matrix of 2,000 tiles, from the cost-weight problem's matrix
    model = ht.EnergyModel.build(robot, "paper")
    t_cw, _, cw = clock(lambda: model.matrix(tiles))
    t_dense, _, _ = clock(lambda: objective_problem(solvers.Problem(cw), "time", robot, model,
                                                    tiles))
    # the trajectory stage: a real tour's segments (nearest-neighbour order of the tiles, ten
    # laps; short moves), planned without and with non-stop runs, then its energy integrated
    n_seg = 20_000
    order = np.asarray(solvers.solve(solvers.Problem(cw), "nearest").order)
    idx = np.concatenate([order] * (n_seg // 2000 + 1))[: n_seg + 1]
    q = poses(tiles.morph[idx], tiles.xy[idx], tiles.heading[idx], robot)
    lim = robot_limits(robot)
    passing = [True] * (n_seg - 1)
    w_b, c_b, traj = clock(lambda: tj.build_trajectory(q, lim), repeat=3)
    w_r, c_r, with_runs = clock(lambda: tj.build_trajectory(q, lim, pass_through=passing),
                                repeat=3)
    w_ref, c_ref, _ = clock(lambda: tj.build_trajectory(q, lim, pass_through=passing,
                                                        batch=False))
    loads = [segment_loads(robot, MORPHOLOGIES[a], MORPHOLOGIES[b])
             for a, b in zip(tiles.morph[idx[:-1]], tiles.morph[idx[1:]], strict=True)]
    w_e, c_e, _ = clock(lambda: tj.energy(traj, loads, pricing.power))
    w_x, c_x, _ = clock(lambda: tj.energy(traj, loads, pricing.power, rate_hz=None), repeat=3)

    def rate(wall, cpu):
        return f"{n_seg / wall:,.0f} segments/s (CPU time: {n_seg / cpu:,.0f})"

    return [
        f"- closed-form pricing of tile moves (`MovePricing.direct`, 2,000,000 random moves "
        f"among 2,000 tiles, best of 3): {m / w_price:,.0f} moves/s (CPU time: "
        f"{m / c_price:,.0f})",
        f"- dense 2,000-tile time matrix from the cost-weight problem "
        f"(`objective_problem`): {t_dense:.2f} s (the cost-weight matrix itself: {t_cw:.2f} s)",
        f"- trajectory stage (`build_trajectory`, best of 3), {n_seg:,} sequential segments of "
        f"a nearest-neighbour tour ({traj.duration / n_seg:.2f} s each on average): "
        f"{rate(w_b, c_b)}; with non-stop runs ({len(with_runs.runs):,} runs): "
        f"{rate(w_r, c_r)}; the per-segment reference (`batch=False`, one ruckig call per "
        f"phase): {rate(w_ref, c_ref)}",
        f"- energy integration of that trajectory (`trajectories.energy`) at 100 Hz: "
        f"{rate(w_e, c_e)}; exact (`rate_hz=None`, best of 3): {rate(w_x, c_x)}; planned and "
        f"integrated exactly, together: {rate(w_b + w_x, c_b + c_x)}",
    ]


PAPER_OBJECTIVES = ("time", "energy", "weighted:0.5")


def driven(p, mode: str) -> tuple[float, float]:
    """Time [s] and motion energy [J] of a plan as driven in ``mode``."""
    tot = plan_motion(p, mode=mode).totals()
    return tot.report.time_s, tot.motion_energy_J


def paper(maps: list[str], robot) -> list[str]:
    """The full pipeline (auto tiling: CP-SAT per region, pose choice, exact tour, an
    objective the robot pays, sequential or blended motion) against the paper's (backtracking
    tiling, exact tour on the cost weight, sequential stops), per map."""
    lines = ["| map | plan | time (s) | motion energy (J) | time / paper | energy / paper |",
             "|---|---|---|---|---|---|"]
    summary = []
    for spec in maps:
        ws = workspace(spec, robot)
        base = plan(ws, robot, ht.PlanParams(seed=0, solver="exact", tiling="backtrack"),
                    tiling=ht.tile(ws, "backtrack", seed=0))
        t0, e0 = driven(base, "sequential")
        lines.append(f"| {spec} | paper: backtrack + exact + sequential | {t0:.1f} | {e0:.1f} "
                     f"| 1 | 1 |")
        tiling = ht.tile(ws, "auto", seed=0)
        best = None
        for obj in PAPER_OBJECTIVES:
            p = plan(ws, robot, ht.PlanParams(seed=0, solver="exact", objective=obj,
                                              pose_choice=True), tiling=tiling)
            for mode in ("sequential", "blended"):
                t, e = driven(p, mode)
                lines.append(f"| {spec} | full: {obj}, {mode} | {t:.1f} | {e:.1f} | "
                             f"{t / t0:.3f} | {e / e0:.3f} |")
                print(f"  {spec} {obj} {mode}: {t:.1f} s, {e:.1f} J", file=sys.stderr,
                      flush=True)
                worst = max(t / t0, e / e0)
                if best is None or worst < best[0]:
                    best = (worst, obj, mode, t / t0, e / e0)
        summary.append((spec, *best[1:]))
    lines += ["", "| map | full pipeline with the larger of the two ratios lowest | time / paper "
              "| motion energy / paper |", "|---|---|---|---|"]
    lines += [f"| {s} | {o}, {m} | {a:.3f} | {b:.3f} |" for s, o, m, a, b in summary]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=MAPS)
    ap.add_argument("--out", default=None)
    ap.add_argument("--no-plans", action="store_true", help="no per-objective plans")
    ap.add_argument("--no-speed", action="store_true", help="no speed figures")
    ap.add_argument("--paper", default="", help="maps for the comparison with the paper's "
                    "pipeline (e.g. scenario1,scenario2,testbed); none by default")
    args = ap.parse_args(argv)
    robot = ht.load_robot()
    lines = ["# Objectives: time and energy plans, the front, pricing speed", "",
             f"Command: `{recorded_command('bench_objectives.py', argv or sys.argv[1:])}`", "",
             "Default solver (auto; `exact` in the comparison with the paper), default pose "
             "choice (by the objective), tiling auto seed 0, plans driven sequentially (non-stop "
             "straight runs) and blended, power model of robot.toml, energy integrated exactly. "
             "Timings: wall and CPU time of this run.", ""]
    if not args.no_speed:
        lines += ["## Speed", ""] + speed(robot) + [""]
    if not args.no_plans:
        lines += ["## Plans per objective", ""] + plans(args.maps.split(","), robot) + [""]
    if args.paper:
        lines += ["## Against the paper's pipeline", ""] + paper(args.paper.split(","), robot)
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
