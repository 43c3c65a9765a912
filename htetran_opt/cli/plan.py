"""``htetran-opt plan``: tile a map, order the tiles, time the tours, write plan.json and
plan.png (and trajectory files with ``--export``)."""

from __future__ import annotations

import json

from htetran_opt.cli.export import (
    add_motion_options,
    check_motion_args,
    export_writers,
    parse_formats,
    summary_lines,
)
from htetran_opt.files.outdir import stale_outputs, write_all
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.files.render import render_plan
from htetran_opt.maps.builtin import DEFAULT_MAP, DEFAULT_MAPS, load_map
from htetran_opt.model.morphology import PROFILES
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.planning.pipeline import plan


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan complete coverage of a map",
                       description="Tile a map, order the tiles with a solver, write plan.json "
                                   "and plan.png.")
    p.add_argument("map", nargs="?", default=None,
                   help=f"built-in map ({', '.join(DEFAULT_MAPS)}; default {DEFAULT_MAP}), a "
                        ".txt text map, a ROS .yaml map or a .npy array")
    p.add_argument("--solver", default="nearest+oropt", help="solver or chain (see 'solvers')")
    p.add_argument("--profile", default="paper", choices=PROFILES)
    p.add_argument("--tiling", default="auto", choices=("auto", "backtrack", "cpsat", "coverage"))
    p.add_argument("--robot", default=None, help="robot description TOML (default: built-in)")
    p.add_argument("--out", default="plan_out", help="output folder (default: plan_out)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--time-limit", type=float, default=None, help="solver time limit [s]")
    p.add_argument("--open", action="store_true", help="open path instead of a closed tour")
    p.add_argument("--travel", default="geodesic", choices=("geodesic", "straight"),
                   help="geodesic: price and route moves around obstacles (default); straight: "
                        "straight-line moves as in the paper")
    p.add_argument("--poses", action="store_true",
                   help="choose every tile's configuration together with the order")
    p.add_argument("--quiet", action="store_true")
    add_motion_options(p)


def run(args) -> int:
    progress = args.progress
    args.export_formats = parse_formats(args.export)
    check_motion_args(args)
    robot = load_robot(args.robot)
    progress("reading map")
    ws = load_map(args.map, robot.cell_size_m)
    result = plan(ws, robot, solver=args.solver, profile=args.profile, tiling_method=args.tiling,
                  seed=args.seed, time_limit=args.time_limit, closed=not args.open,
                  travel=args.travel, pose_choice=args.poses, progress=progress)
    progress(f"trajectory ({args.mode})")
    motion = plan_motion(result, mode=args.mode, speed=args.speed)
    progress("writing plan.json, plan.png" + "".join(f", {f}" for f in args.export_formats))
    files = export_writers(motion, args.export_formats, args.rate)
    doc = plan_to_dict(result, motion, export_files=list(files) if files else None,
                       export_rate_hz=args.rate if files else None)
    written = _write_outputs(args, result, doc, files)
    progress.finish()
    _summary(doc, written)
    return 0


def _write_outputs(args, result, doc, extra=None):
    writers = {
        "plan.json": lambda p: p.write_text(json.dumps(doc, indent=1)),
        "plan.png": lambda p: render_plan(result, p),
        **(extra or {}),
    }
    # trajectory files of an earlier plan in the same folder go with the plan.json they belong to
    return write_all(args.out, writers, remove=stale_outputs(args.out, writers))


def _summary(doc: dict, written) -> None:
    c = doc["cost"]
    print(f"map {doc['map']}: {len(doc['tiles'])} tiles, "
          f"{doc['covered_wedges']}/{doc['free_wedges']} free wedges covered "
          f"(uncovered {doc['uncovered_area_m2']:.3f} m², {100 * doc['uncovered_share']:.1f} %), "
          f"{len(doc['regions'])} region(s)")
    print(f"tour by {doc['solver']} ({doc['profile']} profile): cost {c['total']:.3f} = "
          f"translation {c['translation']:.3f} + transformation {c['transformation']:.3f} + "
          f"orientation {c['orientation']:.3f}")
    if "trajectory" in doc:
        for line in summary_lines(doc["trajectory"]):
            print(line)
    print("wrote " + ", ".join(str(p) for p in written))
