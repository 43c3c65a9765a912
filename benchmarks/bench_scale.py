"""Real floors at scale: end-to-end time and peak memory; energy saved by pose choice and by
obstacle-aware moves.

Each size runs in a fresh child process (so its peak RSS is its own): tiling, costs, tour,
trajectory and CSV export of a generated office floor (``instances.office_floor``), and of
a ROS map given with --ros-map. Then, on the smaller floors, the same tiling planned with
straight-line costs is priced as actually driven (detours routed) against the geodesic plan,
and fixed poses against pose choice.

    python benchmarks/bench_scale.py --sizes 500,2500 --seed 0 \
        --ros-map /path/to/turtlebot3_world.yaml --out benchmarks/results/scale.md
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from htetran_opt.bench import measure


def run_one(spec: str, seed: int, solver: str) -> dict:
    """In this (child) process: plan, trajectory, export; times and peak RSS."""
    import numpy as np

    from htetran_opt.instances import office_floor
    from htetran_opt.maps import load_map
    from htetran_opt.model.robot import load_robot
    from htetran_opt.motion import plan_motion
    from htetran_opt.planning.params import PlanParams
    from htetran_opt.planning.pipeline import plan

    robot = load_robot()
    t0 = time.perf_counter()
    ws = (office_floor(seed, int(spec), robot.cell_size_m) if spec.isdigit()
          else load_map(spec, robot.cell_size_m))
    p = plan(ws, robot, PlanParams(solver=solver, seed=seed))
    t_plan = time.perf_counter() - t0
    t1 = time.perf_counter()
    motion = plan_motion(p)
    t_traj = time.perf_counter() - t1
    t1 = time.perf_counter()
    import trajectories as tj

    with tempfile.TemporaryDirectory() as tmp:
        for i, tour in enumerate(motion.tours):
            tj.export(tour.trajectory.sample(100.0), Path(tmp) / f"t{i}.csv", "csv")
    t_export = time.perf_counter() - t1
    detours = sum(m.path is not None for m in p.moves)
    return {
        "map": spec, "tiles": len(p.tiles), "regions": len(p.tours),
        "free_wedges": ws.n_free, "uncovered_share": len(p.tiling.uncovered) / ws.n_free,
        "detours": detours, "moves": len(p.moves),
        "t_tiling": p.timings_s.get("tiling", 0.0), "t_costs": p.timings_s.get("costs", 0.0),
        "t_tour": p.timings_s.get("tour", 0.0), "t_routing": p.timings_s.get("routing", 0.0),
        "t_plan": t_plan, "t_trajectory": t_traj, "t_export_csv": t_export,
        "t_total": time.perf_counter() - t0, "cost": p.cost.total,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "trajectory_energy_J": float(sum(t.report.energy_J for t in motion.tours)),
        "ok": bool(np.isfinite(p.cost.total)),
    }


def savings(spec: str, seed: int, solver: str) -> dict:
    """Straight-line planning priced as driven vs geodesic planning; fixed vs chosen poses."""
    from htetran_opt.instances import office_floor
    from htetran_opt.maps import load_map
    from htetran_opt.model.energy import EnergyModel
    from htetran_opt.model.robot import load_robot
    from htetran_opt.planning.params import PlanParams
    from htetran_opt.planning.pipeline import _region_tour, plan
    from htetran_opt.planning.travel import travel_lengths

    robot = load_robot()
    ws = (office_floor(seed, int(spec), robot.cell_size_m) if spec.isdigit()
          else load_map(spec, robot.cell_size_m))
    geo = plan(ws, robot, PlanParams(solver=solver, seed=seed))
    straight = plan(ws, robot, PlanParams(solver=solver, seed=seed, travel="straight"))
    model = EnergyModel.build(robot, "paper")
    driven = 0.0
    for tour in straight.tours:
        if tour.result is None:
            continue
        import numpy as np

        index = np.flatnonzero(straight.tiling.region == tour.region)
        sub = straight.tiles.take(index)
        lengths = travel_lengths(ws, sub.xy, sub.blocks)
        local = {g: k for k, g in enumerate(index)}
        result = type("R", (), {"order": [local[g] for g in tour.order]})
        _, c = _region_tour(ws, model, straight.tiles, index, tour.region, result, lengths,
                            straight.closed)
        driven += c.total
    posed = plan(ws, robot, PlanParams(solver=solver, seed=seed, pose_choice=True))
    return {
        "map": spec, "tiles": len(geo.tiles),
        "straight_planned_cost": straight.cost.total, "straight_driven_cost": driven,
        "geodesic_cost": geo.cost.total, "posed_cost": posed.cost.total,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="500,2500")
    ap.add_argument("--ros-map", default=None)
    ap.add_argument("--savings-sizes", default="500")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solver", default="nearest+oropt")
    ap.add_argument("--out", default=None)
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        kind, spec = args.child.split(":", 1)
        fn = run_one if kind == "run" else savings
        print(json.dumps(fn(spec, args.seed, args.solver)))
        return 0
    specs = [s for s in args.sizes.split(",") if s] + ([args.ros_map] if args.ros_map else [])
    saving_specs = [s for s in args.savings_sizes.split(",") if s] + (
        [args.ros_map] if args.ros_map else [])
    rows, saves = [], []
    for kind, group, sink in (("run", specs, rows), ("save", saving_specs, saves)):
        for spec in group:
            proc = subprocess.run([sys.executable, __file__, "--child", f"{kind}:{spec}",
                                   "--seed", str(args.seed), "--solver", args.solver],
                                  capture_output=True, text=True)
            if proc.returncode:
                sink.append({"map": spec, "error": proc.stderr.strip().splitlines()[-1]})
            else:
                sink.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            print(sink[-1], file=sys.stderr)
    cmd = measure.recorded_command("bench_scale.py", sys.argv[1:])
    lines = ["# Scale: end to end on real-size floors", "",
             f"Command: `{cmd}`", "",
             f"Machine: {platform.machine()}, 2 cores shared with other work, Python "
             f"{platform.python_version()}. Solver {args.solver}, seed {args.seed}; "
             "office floors from `instances.office_floor(seed, n)`.", "",
             "| map | tiles | regions | uncovered | detours / moves | tiling [s] | costs [s] "
             "| tour [s] | routing [s] | trajectory [s] | CSV export [s] | total [s] "
             "| peak RSS [MB] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['map']} | failed: {r['error']} |" + " |" * 11)
            continue
        lines.append(
            f"| {Path(r['map']).name} | {r['tiles']} | {r['regions']} "
            f"| {100 * r['uncovered_share']:.2f} % | {r['detours']} / {r['moves']} "
            f"| {r['t_tiling']:.1f} | {r['t_costs']:.1f} | {r['t_tour']:.1f} "
            f"| {r['t_routing']:.1f} | {r['t_trajectory']:.1f} | {r['t_export_csv']:.1f} "
            f"| {r['t_total']:.1f} | {r['peak_rss_mb']:.0f} |")
    lines += ["", "Energy (paper cost weight, kg·m) of the same tiling:", "",
              "| map | tiles | straight-line plan, as planned | same tour as driven (detours) "
              "| obstacle-aware plan | obstacle-aware + pose choice |",
              "|---|---|---|---|---|---|"]
    for r in saves:
        if "error" in r:
            lines.append(f"| {r['map']} | failed: {r['error']} | | | | |")
            continue
        lines.append(
            f"| {Path(r['map']).name} | {r['tiles']} | {r['straight_planned_cost']:.2f} "
            f"| {r['straight_driven_cost']:.2f} | {r['geodesic_cost']:.2f} "
            f"({100 * (1 - r['geodesic_cost'] / r['straight_driven_cost']):+.1f} % saved) "
            f"| {r['posed_cost']:.2f} ({100 * (1 - r['posed_cost'] / r['geodesic_cost']):+.1f} "
            "% saved) |")
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
