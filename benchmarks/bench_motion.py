"""Plan -> trajectory benchmark: sequential against blended on the built-in maps, and the whole
trajectory of a ~1,000-tile plan (plan, blend check, energy, 100 Hz sampling, exports).

    python benchmarks/bench_motion.py [--tiles 1000] [--seed 0] [--rate 100]
                                      [--out benchmarks/results/motion.md]

Every plan uses the pipeline defaults (auto tiling, the default solver, paper profile, closed
tours); trajectories use the built-in robot description (limits and power model from
htetran_opt/data/robot.toml) and ruckig time-optimal profiles (speed 1).
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
from pathlib import Path

import trajectories as tj
from htetran_opt import load_map, load_robot, plan
from htetran_opt.bench import measure
from htetran_opt.files.motion_doc import trajectory_section
from htetran_opt.instances import office_floor
from htetran_opt.motion import plan_motion
from htetran_opt.planning.params import DEFAULT_SOLVER

MAPS = ("scenario1", "scenario2", "testbed")


def timed(fn):
    val, seconds, _ = measure.timed(fn)
    return seconds, val


def row(name, p, mode, wall, m):
    s = trajectory_section(m, p.cost.to_dict())
    return (f"| {name} | {len(p.tiles)} | {mode} | {s['time_s']:.1f} | {s['energy_J']:.1f} | "
            f"{s['translation_J']:.1f} | {s['transformation_J']:.1f} | {s['orientation_J']:.1f} | "
            f"{s['segments_blended']}/{s['segments_total']} | {s['segments_fallback']} | "
            f"{p.cost.total:.2f} | {1000 * wall:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tiles", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--out", default=None, help="write the Markdown table here too")
    args = ap.parse_args()
    robot = load_robot()
    lines = ["# Motion benchmark (plan -> trajectories)", ""]
    cmd = measure.recorded_command("bench_motion.py", sys.argv[1:])
    lines += [f"Command: `{cmd}`", "",
              f"Python {platform.python_version()}, {platform.machine()}; solver "
              f"`{DEFAULT_SOLVER}`, auto tiling, paper profile, closed tours, built-in "
              "robot.toml, ruckig, speed 1.", ""]
    head = ("| map | tiles | mode | time [s] | energy [J] | translation [J] | "
            "transformation [J] | orientation [J] | blended | fell back | cost weight [kg·m] "
            "| motion wall [ms] |")
    lines += ["## Sequential against blended, built-in maps", "", head, "|" + "---|" * 12]
    for name in MAPS:
        p = plan(load_map(name, robot.cell_size_m), robot)
        for mode in ("sequential", "blended"):
            wall, m = timed(lambda p=p, mode=mode: plan_motion(p, mode=mode))
            lines.append(row(name, p, mode, wall, m))
            print(lines[-1], flush=True)
    lines += ["", "`motion wall` is `plan_motion` (ruckig planning, blend footprint check, "
              "energy integration) on an already planned map.", ""]

    ws = office_floor(args.seed, args.tiles, robot.cell_size_m)
    t_plan, p = timed(lambda: plan(ws, robot))
    lines += [f"## Whole trajectory of a large plan: office_floor(seed={args.seed}, "
              f"{args.tiles}) ({len(p.tiles)} tiles, {len(p.tours)} region(s))", "",
              f"plan (tiling, costs, tour, routing): {t_plan:.2f} s "
              f"({', '.join(f'{k} {v:.2f} s' for k, v in p.timings_s.items())})", "",
              head, "|" + "---|" * 12]
    motions = {}
    for mode in ("sequential", "blended"):
        wall, m = timed(lambda mode=mode: plan_motion(p, mode=mode))
        motions[mode] = (wall, m)
        lines.append(row("office_floor", p, mode, wall, m))
        print(lines[-1], flush=True)
    lines += ["", "| step | sequential | blended |", "|---|---|---|"]
    w = {k: v[1].timings_s for k, v in motions.items()}
    segs = {k: sum(t.n_segments for t in v[1].tours) for k, v in motions.items()}
    for key in ("plan", "blend_check", "energy"):
        lines.append(f"| {key} | {1000 * w['sequential'][key]:.0f} ms | "
                     f"{1000 * w['blended'][key]:.0f} ms |")
    lines.append(f"| plan_motion total ({segs['sequential']} / {segs['blended']} segments) | "
                 f"{motions['sequential'][0]:.2f} s | {motions['blended'][0]:.2f} s |")
    samples = {}
    for mode, (_, m) in motions.items():
        t_s, smp = timed(lambda m=m: m.samples(args.rate)[0])
        samples[mode] = (t_s, smp)
    lines.append(f"| sample at {args.rate:g} Hz | {samples['sequential'][0]:.2f} s "
                 f"({len(samples['sequential'][1]):,} samples) | {samples['blended'][0]:.2f} s "
                 f"({len(samples['blended'][1]):,} samples) |")
    with tempfile.TemporaryDirectory() as tmp:
        for fmt, ext in (("csv", "csv"), ("json", "json"), ("rosbag", None)):
            cells = []
            for mode in ("sequential", "blended"):
                # a ROS 2 bag is a folder, and its name must not end in .bag
                path = Path(tmp) / (f"{mode}.{ext}" if ext else f"{mode}_bag")
                t_e, _ = timed(lambda path=path, fmt=fmt, mode=mode:
                               tj.export(samples[mode][1], path, fmt))
                cells.append(f"{t_e:.2f} s")
            lines.append(f"| export {fmt} | {cells[0]} | {cells[1]} |")
            print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
