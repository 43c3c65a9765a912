"""``htetran-opt animate PLAN_DIR``: a GIF of the robot's four blocks along a plan's trajectory."""

from __future__ import annotations

import math
from pathlib import Path

from htetran_opt.cli.options import add_command, add_quiet, add_robot
from htetran_opt.errors import HtetranError
from htetran_opt.planning.params import MOTION_MODES


def add_parser(sub) -> None:
    p = add_command(sub, "animate", "animate the robot along a plan's trajectory (GIF)",
                    "Rebuild the trajectory of a plan (the one 'export' writes) and write a GIF "
                    "of the robot's four blocks moving along it over the map and the tiles.")
    p.add_argument("plan", help="a plan folder (holding plan.json) or a plan.json file")
    p.add_argument("--out", default=None,
                   help="GIF file to write (default: plan.gif beside plan.json)")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    p.add_argument("--frames", type=int, default=200,
                   help="at most this many frames, spread evenly over the mission; a short "
                        "mission plays in real time (default 200)")
    p.add_argument("--dpi", type=float, default=80.0, help="resolution (default 80)")
    p.add_argument("--mode", default=None, choices=MOTION_MODES,
                   help="trajectory mode (default: the one plan.json records, else sequential)")
    p.add_argument("--speed", type=float, default=None,
                   help="speed in (0, 1] (default: the one plan.json records, else 1)")
    add_robot(p, "must match the plan's cell")
    add_quiet(p)


def run(args) -> int:
    from htetran_opt.files.animate import animate_plan
    from htetran_opt.files.motion_doc import motion_from_doc
    from htetran_opt.files.outdir import write_all
    from htetran_opt.files.planfile import read_plan
    from htetran_opt.model.robot import load_robot

    progress = args.progress
    src = Path(args.plan)
    plan_json = src / "plan.json" if src.is_dir() else src
    if not (math.isfinite(args.fps) and args.fps > 0):
        raise HtetranError(f"--fps must be > 0, got {args.fps:g}")
    if args.frames < 2:
        raise HtetranError(f"--frames must be at least 2, got {args.frames}")
    if not (math.isfinite(args.dpi) and 20 <= args.dpi <= 300):
        raise HtetranError(f"--dpi must be in 20..300, got {args.dpi:g}")
    out = Path(args.out) if args.out is not None else plan_json.parent / "plan.gif"
    if out.suffix.lower() != ".gif":
        raise HtetranError(f"--out {out}: the animation is a GIF; give a .gif file name")
    robot = load_robot(args.robot)
    progress("reading plan")
    doc = read_plan(plan_json)
    traj = doc.get("trajectory") if isinstance(doc.get("trajectory"), dict) else {}
    mode = args.mode or traj.get("mode", "sequential")
    speed = args.speed if args.speed is not None else traj.get("speed", 1.0)
    if not (isinstance(speed, int | float) and 0 < speed <= 1):
        raise HtetranError(f"--speed must be in (0, 1], got {speed}")
    progress(f"trajectory ({mode})")
    motion = motion_from_doc(doc, robot, mode=mode, speed=float(speed), where=str(plan_json))
    progress("drawing frames")
    count = {}
    written = write_all(out.parent, {out.name: lambda p: count.setdefault("n", animate_plan(
        doc, motion, p, fps=args.fps, max_frames=args.frames, dpi=args.dpi))})
    progress.finish()
    total = sum(t.trajectory.duration for t in motion.tours)
    print(f"animated {total:.1f} s of motion ({len(motion.tours)} region tour(s)) in "
          f"{count.get('n', 0)} frames at {args.fps:g} fps")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
