"""The ``htetran-opt`` command line: a thin layer over the library.

User mistakes (bad maps, files, names, values) end with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import solvers

from . import __version__
from .errors import HtetranError
from .maps import DEFAULT_MAP, DEFAULT_MAPS

USER_ERRORS: tuple[type[BaseException], ...] = (HtetranError, solvers.SolverError)
try:  # the trajectory package has its own root exception
    from trajectories.errors import TrajectoryError

    USER_ERRORS += (TrajectoryError,)
except ImportError:  # pragma: no cover - the package ships with this one
    pass


class Progress:
    """Step lines on stderr with the time each step took (silenced by --quiet)."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.t = None
        self.name = None

    def __call__(self, name: str) -> None:
        self.finish()
        self.name, self.t = name, time.perf_counter()
        if not self.quiet:
            print(f"  {name} ...", end="", file=sys.stderr, flush=True)

    def finish(self, failed: bool = False) -> None:
        if self.name is not None and not self.quiet:
            end = "failed" if failed else f"{time.perf_counter() - self.t:.2f} s"
            print(f" {end}", file=sys.stderr, flush=True)
        self.name = None


def _add_plan(sub) -> None:
    p = sub.add_parser("plan", help="plan complete coverage of a map",
                       description="Tile a map, order the tiles with a solver, write plan.json "
                                   "and plan.png.")
    p.add_argument("map", nargs="?", default=None,
                   help=f"built-in map ({', '.join(DEFAULT_MAPS)}; default {DEFAULT_MAP}), a "
                        ".txt text map, a ROS .yaml map or a .npy array")
    p.add_argument("--solver", default="nearest+oropt", help="solver or chain (see 'solvers')")
    p.add_argument("--profile", default="paper", choices=("paper", "kinematic"))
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
    from .cli_export import add_motion_options

    add_motion_options(p)


def _run_plan(args) -> int:
    from .cli_export import check_motion_args, export_writers, parse_formats
    from .maps import load_map
    from .motion import plan_motion
    from .pipeline import plan
    from .planfile import plan_to_dict
    from .robot import load_robot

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
    from .outdir import write_all
    from .render import render_plan

    writers = {
        "plan.json": lambda p: p.write_text(json.dumps(doc, indent=1)),
        "plan.png": lambda p: render_plan(result, p),
        **(extra or {}),
    }
    return write_all(args.out, writers)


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
        from .cli_export import summary_lines

        for line in summary_lines(doc["trajectory"]):
            print(line)
    print("wrote " + ", ".join(str(p) for p in written))


def _add_solvers(sub) -> None:
    sub.add_parser("solvers", help="list the registered solvers and whether they run here")


def _run_solvers(args) -> int:
    for a in solvers.available():
        note = "" if a.available else f" (missing: {a.missing})"
        print(f"{a.name:12s} {'yes' if a.available else 'no '}  {a.spec.description}{note}")
    return 0


#: Subcommands that live in their own modules: each has add_parser(sub) and run(args).
COMMAND_MODULES: dict[str, str] = {"tsp": "cli_tsp", "train": "cli_train",
                                   "export": "cli_export", "bench": "cli_bench"}


def _command_module(command: str):
    import importlib

    return importlib.import_module(f".{COMMAND_MODULES[command]}", __package__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="htetran-opt", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=__version__)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_plan(sub)
    _add_solvers(sub)
    for command in COMMAND_MODULES:
        _command_module(command).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.progress = Progress(getattr(args, "quiet", False))
    handlers = {"plan": _run_plan, "solvers": _run_solvers}
    try:
        if args.command in handlers:
            return handlers[args.command](args)
        return _command_module(args.command).run(args)
    except USER_ERRORS as exc:
        args.progress.finish(failed=True)
        print(f"htetran-opt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        args.progress.finish(failed=True)
        print("htetran-opt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
