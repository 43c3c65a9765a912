"""``htetran-opt plan``: tile a map, order the tiles, time the tours, write plan.json and
plan.png (and trajectory files with ``--export``)."""

from __future__ import annotations

import argparse
import json

from htetran_opt.cli.export import (
    add_motion_options,
    check_motion_args,
    export_writers,
    parse_formats,
    summary_lines,
)
from htetran_opt.cli.options import add_command, add_quiet, add_robot, add_seed, add_time_limit
from htetran_opt.errors import HtetranError
from htetran_opt.files.frames import frame_of
from htetran_opt.files.outdir import stale_outputs, write_all
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.files.render import render_plan
from htetran_opt.maps.builtin import DEFAULT_MAP, DEFAULT_MAPS, load_map
from htetran_opt.maps.placement import parse_lattice
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.assemble import plan_motion
from htetran_opt.planning.params import (
    PROFILES,
    TILING_METHODS,
    TRAVEL_MODES,
    ParamsError,
    PlanParams,
)
from htetran_opt.planning.pipeline import plan

#: The flag of each plan parameter, for error messages that name what the user typed.
FLAGS = {"solver": "--solver", "objective": "--objective", "profile": "--profile",
         "tiling": "--tiling", "seed": "--seed",
         "time_limit": "--time-limit", "closed": "--open", "travel": "--travel",
         "pose_choice": "--poses", "motion": "--mode", "speed": "--speed", "pace": "--pace"}


def add_parser(sub) -> None:
    d = PlanParams()
    p = add_command(sub, "plan", "plan complete coverage of a map",
                    "Tile a map, order the tiles with a solver, time the tours, write plan.json "
                    "and plan.png (and trajectory files).")
    p.add_argument("map", nargs="?", default=None,
                   help=f"built-in map ({', '.join(DEFAULT_MAPS)}; default {DEFAULT_MAP}), a "
                        ".txt text map, a ROS .yaml map or a .npy array")
    p.add_argument("--solver", default=d.solver,
                   help=f"solver or chain, see 'htetran-opt solvers' (default {d.solver})")
    p.add_argument("--objective", default=d.objective, metavar="NAME",
                   help="what the tour minimises: cost-weight (the paper's energy model), "
                        "time [s], energy (motion energy [J], idle excluded) or weighted:W "
                        f"(W x time + (1 - W) x energy, W in [0, 1]) (default {d.objective})")
    p.add_argument("--profile", default=d.profile, choices=PROFILES,
                   help=f"energy profile of the cost matrix (default {d.profile})")
    p.add_argument("--tiling", default=d.tiling, choices=TILING_METHODS,
                   help=f"tiling method (default {d.tiling}: exact CP-SAT per region where "
                        "it can be, else maximum coverage; windows: auto, then CP-SAT windows over "
                        "regions above 300 tiles)")
    p.add_argument("--lattice", default="auto", metavar="auto|origin|X,Y,YAW",
                   help="where the lattice lies on a ROS map: auto (default) searches the offset "
                        "and rotation that keep the most floor; origin puts it on the map's "
                        "origin along the image; X,Y,YAW places lattice point (0, 0) at X, Y [m] "
                        "with its x axis at YAW [deg], map frame")
    add_robot(p)
    p.add_argument("--out", default="plan_out", help="output folder (default: plan_out)")
    add_seed(p, d.seed, "seed of the tiler and the solver")
    add_time_limit(p, d.time_limit, "solver time limit per stage [s] (default: each solver's own)")
    p.add_argument("--open", action="store_true",
                   help="open path instead of a closed tour (default: closed)")
    p.add_argument("--travel", default=d.travel, choices=TRAVEL_MODES,
                   help="geodesic: price and route moves around obstacles (default); straight: "
                        "straight-line moves as in the paper")
    p.add_argument("--poses", action=argparse.BooleanOptionalAction, default=None,
                   help="choose every tile's configuration together with the order, or "
                        "--no-poses: keep the tiler's (default: by the objective, on for "
                        "time, energy and weighted:W, off for cost-weight)")
    p.add_argument("--pace", default="auto", metavar="auto|P",
                   help="drive pace, a fraction P in (0, 1] of the planar limits (velocity x P, "
                        "acceleration x P^2, jerk x P^3); auto (default): by the objective, "
                        "full for cost-weight and time, the pace that minimises energy or "
                        "weighted:W as driven")
    p.add_argument("--json", action="store_true",
                   help="print a machine-readable summary (JSON) on stdout instead of text")
    add_quiet(p)
    add_motion_options(p)


def params_from_args(args) -> PlanParams:
    """The plan parameters of the command line; a bad value names its flag."""
    try:
        return PlanParams(solver=args.solver, objective=args.objective, profile=args.profile,
                          tiling=args.tiling,
                          seed=args.seed, time_limit=args.time_limit, closed=not args.open,
                          travel=args.travel, pose_choice=args.poses, motion=args.mode,
                          speed=args.speed, pace=_pace_arg(args.pace))
    except ParamsError as exc:
        raise HtetranError(f"{FLAGS.get(exc.field, exc.field)}: {exc.reason}") from None


def _pace_arg(text: str):
    """``--pace``: None for auto, else the number (PlanParams checks its range)."""
    if text == "auto":
        return None
    try:
        return float(text)
    except ValueError:
        raise HtetranError(f"--pace: expected auto or a number in (0, 1], got {text!r}") from None


def run(args) -> int:
    progress = args.progress
    params = params_from_args(args)  # every choice checked before any long work
    args.export_formats = parse_formats(args.export)
    check_motion_args(args)
    parse_lattice(args.lattice)
    params.check_solver_options()
    robot = load_robot(args.robot)
    progress("reading map")
    ws = load_map(args.map, robot.cell_size_m, args.lattice)
    result = plan(ws, robot, params, progress=progress)
    progress(f"trajectory ({params.motion})")
    motion = plan_motion(result, mode=params.motion, speed=params.speed)
    progress("writing plan.json, plan.png" + "".join(f", {f}" for f in args.export_formats))
    # the bag's map and markers come from the plan document, built just below (doc is looked
    # up when the files are written)
    files = export_writers(motion, args.export_formats, args.rate, frame=frame_of(ws),
                           doc=lambda: doc, ros=robot.ros, bag_storage=args.bag_storage)
    doc = plan_to_dict(result, motion, export_files=list(files) if files else None,
                       export_rate_hz=args.rate if files else None)
    written = _write_outputs(args, result, doc, files, motion=motion)
    progress.finish()
    if args.json:
        print(json.dumps(summary_dict(doc, written)))
    else:
        _summary(doc, written)
    return 0


def summary_dict(doc: dict, written) -> dict:
    """The ``--json`` summary: the plan's headline figures and the files written."""
    traj = doc.get("trajectory") or {}
    keys = ("time_s", "energy_J", "translation_J", "transformation_J", "orientation_J",
            "idle_J", "motion_energy_J", "mode", "speed", "pace")
    return {
        "map": doc["map"], "tiles": len(doc["tiles"]), "regions": len(doc["regions"]),
        "free_wedges": doc["free_wedges"], "covered_wedges": doc["covered_wedges"],
        "uncovered_share": doc["uncovered_share"], "coverage": doc["coverage"],
        "lattice": doc["lattice"], "solver": doc["solver"],
        "profile": doc["profile"], "seed": doc["seed"], "closed": doc["closed"],
        "travel": doc["travel"], "cost": doc["cost"], "order": doc["order"],
        "trajectory": {k: traj[k] for k in keys if k in traj} or None,
        "timings_s": doc["timings_s"], "files": [str(p) for p in written],
    }


def _write_outputs(args, result, doc, extra=None, motion=None):
    writers = {
        "plan.json": lambda p: p.write_text(json.dumps(doc, indent=1)),
        "plan.png": lambda p: render_plan(result, p, motion=motion),  # the route as driven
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
    print(coverage_line(doc))
    from htetran_opt.files.move_records import unreachable_line

    if unreachable_line(doc):
        print(unreachable_line(doc))
    print(f"tour by {doc['solver']} ({doc['profile']} profile): cost {c['total']:.3f} = "
          f"translation {c['translation']:.3f} + transformation {c['transformation']:.3f} + "
          f"orientation {c['orientation']:.3f}")
    if "trajectory" in doc:
        for line in summary_lines(doc["trajectory"]):
            print(line)
    print("wrote " + ", ".join(str(p) for p in written))


def coverage_line(doc: dict) -> str:
    """Floor coverage beside wedge coverage and what the lattice allows, and the placement."""
    cov, lat = doc["coverage"], doc["lattice"]
    where = (f"lattice {lat['mode']} at ({lat['origin'][0]:.3f}, {lat['origin'][1]:.3f}) m, "
             f"yaw {lat['yaw_deg']:.2f}°")
    return (f"floor covered {100 * cov['floor_share']:.1f} % of {cov['free_floor_m2']:.2f} m² "
            f"free ({cov['free_floor_from']}): {100 * cov['wedge_share']:.1f} % of the free "
            f"wedges, which hold {100 * cov['lattice_share']:.1f} % of the floor; {where}")
