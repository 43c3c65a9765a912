"""Whole-body safety of exported motions, and what it costs.

For every map: plan with the defaults, build the trajectories in ``sequential`` and ``blended``
mode, and count the moves in which some block enters a blocked wedge (or leaves the map) by
more than 1 mm, with the independent audit :mod:`htetran_opt.motion.audit` (dense sampling,
exact triangle-triangle penetration; no planner tables). Prints cost weight, time and energy
beside it, and the planning + export time of each map (plan, sequential trajectory, CSV).

    python benchmarks/bench_safety.py --maps scenario1,scenario2,testbed,room:1,room:2,office:405 \
        --ros-map /work/shared/maps/turtlebot3_world.yaml
    python benchmarks/bench_safety.py --maps office:2000,office:10000 --no-audit

Map specs: a built-in name or map file, ``room:SEED`` (``instances.random_room``, 80 tiles),
``pillars:SEED`` (a room with pillars and a narrow door, ``instances.pillar_room`` when the
package has it) or ``office:N`` (``instances.office_floor`` of about N tiles, seed 0).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import trajectories as tj
from htetran_opt import instances
from htetran_opt.maps.builtin import load_map
from htetran_opt.model.robot import load_robot
from htetran_opt.motion import plan_motion
from htetran_opt.motion.audit import audit_motion
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.pipeline import plan


def workspace(spec: str, robot):
    kind, _, arg = spec.partition(":")
    if kind == "room" and arg:
        return instances.random_room(int(arg), 80, robot.cell_size_m)
    if kind == "pillars" and arg and hasattr(instances, "pillar_room"):
        return instances.pillar_room(int(arg), 90, robot.cell_size_m)
    if kind == "office" and arg:
        return instances.office_floor(0, int(arg), robot.cell_size_m)
    return load_map(spec, robot.cell_size_m)


def run(spec: str, robot, audit: bool, tiling: str = "auto") -> list[dict]:
    ws = workspace(spec, robot)
    t0 = time.perf_counter()
    p = plan(ws, robot, PlanParams(tiling=tiling))
    t_plan = time.perf_counter() - t0
    rows = []
    for mode in ("sequential", "blended"):
        t1 = time.perf_counter()
        motion = plan_motion(p, mode=mode)
        t_motion = time.perf_counter() - t1
        t_export = 0.0
        if mode == "sequential":
            t1 = time.perf_counter()
            with tempfile.TemporaryDirectory() as tmp:
                for i, tour in enumerate(motion.tours):
                    tj.export(tour.trajectory.sample(100.0), Path(tmp) / f"t{i}.csv", "csv")
            t_export = time.perf_counter() - t1
        a = audit_motion(motion, ws.free, robot.cell_size_m, ws.origin) if audit else None
        tot = motion.totals()
        unreachable = len(getattr(p, "unreachable", ()) or ())
        rows.append({
            "map": spec, "mode": mode, "tiles": len(p.tiles), "unreachable": unreachable,
            "moves": len(p.moves), "colliding": None if a is None else len(a["colliding"]),
            "deepest_mm": None if a is None else 1000 * a["max_depth_m"],
            "cost": p.cost["total"], "time_s": tot.report.time_s, "energy_J": tot.report.energy_J,
            "t_plan": t_plan, "t_motion": t_motion, "t_export": t_export,
        })
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="scenario1,scenario2,testbed,room:1,room:2,office:405")
    ap.add_argument("--ros-map", default=None, help="a ROS map .yaml to add (skipped if absent)")
    ap.add_argument("--no-audit", action="store_true", help="timings only")
    ap.add_argument("--tiling", default="auto", help="tiling method (coverage: deterministic, "
                    "the same tiles for every code version)")
    args = ap.parse_args()
    robot = load_robot()
    specs = [s for s in args.maps.split(",") if s]
    if args.ros_map and Path(args.ros_map).exists():
        specs.append(args.ros_map)
    print("| map | mode | tiles | unreachable | moves | colliding (> 1 mm) | deepest [mm] "
          "| cost weight [kg·m] | time [s] | energy [J] | plan [s] | trajectory [s] "
          "| CSV export [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for spec in specs:
        for r in run(spec, robot, not args.no_audit, args.tiling):
            col = "-" if r["colliding"] is None else str(r["colliding"])
            deep = "-" if r["deepest_mm"] is None else f"{max(0.0, r['deepest_mm']):.1f}"
            name = Path(r["map"]).stem if r["map"].endswith(".yaml") else r["map"]
            print(f"| {name} | {r['mode']} | {r['tiles']} | {r['unreachable']} | {r['moves']} "
                  f"| {col} | {deep} | {r['cost']:.2f} | {r['time_s']:.1f} "
                  f"| {r['energy_J']:.1f} | {r['t_plan']:.1f} | {r['t_motion']:.1f} "
                  f"| {r['t_export']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
