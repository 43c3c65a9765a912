"""Pictures and ROS export of a large plan: plan.png, the animation (GIF) and the ROS 2 bag.

Plans a generated office floor of about --tiles tiles (``instances.office_floor``), builds its
trajectory, then times ``render_plan`` (route as driven, at --dpi), ``animate_plan`` (at most
--frames frames) and the bag of the first region tour at --rate Hz in each storage, and the
mission file. Target (issue 15): the animation of a 500-tile plan in < 60 s.

    python benchmarks/bench_render.py --tiles 500 --seed 0 --out benchmarks/results/render.md
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
from pathlib import Path

from htetran_opt.bench import measure


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tiles", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--dpi", type=float, default=80.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--no-bag", action="store_true", help="skip the bag timings")
    ap.add_argument("--out", default=None, help="Markdown file to write the results to")
    args = ap.parse_args(argv)

    from htetran_opt.files.animate import animate_plan
    from htetran_opt.files.mission import write_mission
    from htetran_opt.files.planfile import plan_to_dict
    from htetran_opt.files.render import render_plan
    from htetran_opt.files.ros_files import bag_writer
    from htetran_opt.instances import office_floor
    from htetran_opt.model.robot import load_robot
    from htetran_opt.motion import plan_motion
    from htetran_opt.planning.pipeline import plan

    load = os.getloadavg()[0]
    robot = load_robot()
    ws = office_floor(args.seed, args.tiles, robot.cell_size_m)
    p, t_plan, _ = measure.timed(lambda: plan(ws, robot))
    motion, t_motion, _ = measure.timed(lambda: plan_motion(p))
    doc = plan_to_dict(p, motion)
    mission_s = sum(t.trajectory.duration for t in motion.tours)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _, t, _ = measure.timed(lambda: render_plan(p, tmp / "plan.png", motion=motion,
                                                    dpi=args.dpi))
        rows.append(("plan.png (route as driven)", t, f"{(tmp / 'plan.png').stat().st_size} B"))
        n, t, _ = measure.timed(lambda: animate_plan(doc, motion, tmp / "plan.gif",
                                                     max_frames=args.frames, dpi=args.dpi))
        rows.append((f"plan.gif ({n} frames)", t, f"{(tmp / 'plan.gif').stat().st_size} B"))
        _, t, _ = measure.timed(lambda: write_mission(tmp / "mission.yaml", doc, motion,
                                                      robot.ros))
        rows.append(("mission.yaml", t, f"{(tmp / 'mission.yaml').stat().st_size} B"))
        if not args.no_bag:
            for storage in ("mcap", "sqlite3"):
                w = bag_writer(motion, 0, args.rate, lambda: doc, robot.ros, storage)
                _, t, _ = measure.timed(lambda w=w, s=storage: w(tmp / f"bag_{s}"))
                size = sum(f.stat().st_size for f in (tmp / f"bag_{storage}").iterdir())
                rows.append((f"bag, {storage}, {args.rate:g} Hz, region tour 1", t,
                             f"{size / 1e6:.1f} MB"))
    lines = [
        "# Pictures and ROS export of a large plan",
        "",
        f"`{measure.recorded_command('bench_render.py', sys.argv[1:] if argv is None else argv)}`",
        "",
        f"office floor, seed {args.seed}: {len(p.tiles)} tiles, {len(p.tours)} region(s), "
        f"mission {mission_s:.0f} s; plan {t_plan:.1f} s, trajectory {t_motion:.1f} s "
        f"(not part of the targets). Python {platform.python_version()}, "
        f"2 CPU cores shared with other work (load average {load:.1f} at the start; "
        "times vary by ±30 % and more under load).",
        "",
        "| output | wall time [s] | size |",
        "|---|---|---|",
        *(f"| {name} | {t:.1f} | {size} |" for name, t, size in rows),
    ]
    measure.emit(lines, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
