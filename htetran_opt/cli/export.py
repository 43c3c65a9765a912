"""``htetran-opt export PLAN_JSON``: rebuild a plan's trajectories and write them for a controller.

Also the trajectory options and writers that ``htetran-opt plan --export`` shares: formats
``csv``, ``json`` and ``rosbag`` go to ``trajectory.csv``, ``trajectory.json`` and the ROS 2
bag folder ``trajectory_bag`` with ``mission.yaml`` (the first, largest region tour; further
regions get ``trajectory_region<R>.csv``, ``.json``, ``_bag``), written into the output folder
all at once.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from htetran_opt.cli.options import add_command, add_quiet, add_robot
from htetran_opt.errors import HtetranError
from htetran_opt.files.frames import frame_of_doc
from htetran_opt.files.outdir import write_all
from htetran_opt.files.ros_files import BAG_STORAGES
from htetran_opt.files.trajectory_files import export_writers
from htetran_opt.limits import MIN_SPEED
from htetran_opt.planning.params import EXPORT_FORMATS, MOTION_MODES

FORMATS = EXPORT_FORMATS


def add_motion_options(p, *, export_flag: str | None = "--export") -> None:
    """Trajectory options of ``plan`` (``export_flag`` ``--export``) and ``export``."""
    if export_flag is not None:
        p.add_argument(export_flag, default=None, metavar="FORMATS",
                       help="write the trajectory too: comma-separated "
                            f"{','.join(FORMATS)} (default: none)")
    p.add_argument("--rate", type=float, default=100.0,
                   help="export sample rate [Hz] (default 100)")
    p.add_argument("--mode", default="sequential", choices=MOTION_MODES,
                   help="sequential (default): shape change, turn, translation in turn (the "
                        "paper); blended: all at once where the swept footprint stays free")
    p.add_argument("--bag-storage", default=None, choices=BAG_STORAGES,
                   help="rosbag2 storage of the bag: mcap (ROS 2 Iron and later) or sqlite3 "
                        "(Humble); default: ros.bag_storage of the robot file (mcap)")
    p.add_argument("--speed", type=float, default=1.0,
                   help=f"speed in [{MIN_SPEED:g}, 1]: 1 (default) is time-optimal, less "
                        "stretches every phase")


def parse_formats(text: str | None, flag: str = "--export") -> list[str]:
    """``"csv,json"`` -> ``["csv", "json"]``; empty or None -> ``[]``; unknown -> error."""
    if text is None:
        return []
    out = []
    for part in text.split(","):
        fmt = part.strip().lower()
        if not fmt:
            continue
        if fmt not in FORMATS:
            raise HtetranError(f"{flag}: unknown format {part.strip()!r} "
                               f"(expected a comma-separated list of {', '.join(FORMATS)})")
        if fmt not in out:
            out.append(fmt)
    if not out:
        raise HtetranError(f"{flag}: no format given (expected {', '.join(FORMATS)})")
    return out


def check_motion_args(args) -> None:
    """Fail fast, before any long planning, on a bad rate or speed."""
    rate, speed = args.rate, args.speed
    if not (math.isfinite(rate) and rate > 0):
        raise HtetranError(f"--rate must be a sample rate > 0 Hz, got {rate:g}")
    if not (math.isfinite(speed) and MIN_SPEED <= speed <= 1):
        raise HtetranError(f"--speed must be in [{MIN_SPEED:g}, 1], got {speed:g}")


def summary_lines(traj: dict) -> list[str]:
    """Human-readable lines of a plan.json ``trajectory`` section."""
    lines = [
        f"trajectory ({traj['mode']}, speed {traj['speed']:g}, pace {traj.get('pace', 1.0):g}): "
        f"{traj['time_s']:.1f} s, "
        f"{traj['energy_J']:.1f} J = translation {traj['translation_J']:.1f} + "
        f"transformation {traj['transformation_J']:.1f} + orientation "
        f"{traj['orientation_J']:.1f} J (idle {traj['idle_J']:.1f} J)"
    ]
    cw = traj.get("cost_weight")
    if cw:
        lines[0] += f"; paper cost weight {cw['total']:.3f} kg·m"
    if "motion_energy_J" in traj:
        lines.append(f"  objectives: cost weight {cw['total'] if cw else float('nan'):.3f} kg·m, "
                     f"time {traj['time_s']:.1f} s, motion energy {traj['motion_energy_J']:.1f} J, "
                     f"idle energy {traj['idle_J']:.1f} J")
    if traj["mode"] == "blended":
        kinds: dict[str, int] = {}
        for s in traj["segments"]:
            if s["fallback_reason"]:
                kind = s["fallback_reason"].split(":")[0]
                kinds[kind] = kinds.get(kind, 0) + 1
        why = "; ".join(f"{k}: {n}" for k, n in kinds.items())
        lines.append(f"  blended {traj['segments_blended']}/{traj['segments_total']} segments, "
                     f"{traj['segments_fallback']} fell back to sequential"
                     + (f" ({why})" if why else ""))
    return lines


def add_parser(sub) -> None:
    p = add_command(sub, "export", "rebuild the trajectory of a plan.json and export it",
                    "Rebuild the time-optimal trajectories of a plan.json (one per region tour) "
                    "and write them as CSV, JSON or a ROS 2 bag.")
    p.add_argument("plan_json", help="plan.json written by 'htetran-opt plan'")
    p.add_argument("--format", default="csv", metavar="FORMATS",
                   help="comma-separated csv,json,rosbag (default csv)")
    p.add_argument("--out", default=None, help="output folder (default: the plan's folder)")
    add_robot(p, "limits, masses, power")
    add_motion_options(p, export_flag=None)
    add_quiet(p)


def run(args) -> int:
    from htetran_opt.files.motion_doc import motion_from_doc, trajectory_section
    from htetran_opt.files.plan_check import check_plan
    from htetran_opt.files.planfile import read_plan
    from htetran_opt.model.robot import load_robot

    progress = args.progress
    formats = parse_formats(args.format, "--format")
    check_motion_args(args)
    robot = load_robot(args.robot)
    progress("reading plan")
    doc = read_plan(args.plan_json)
    check_plan(doc, str(args.plan_json))  # schema, tiles on the map, tours as recorded
    progress(f"trajectory ({args.mode})")
    motion = motion_from_doc(doc, robot, mode=args.mode, speed=args.speed,
                             where=str(args.plan_json))
    out = Path(args.out) if args.out is not None else Path(args.plan_json).parent
    progress("writing " + ", ".join(formats))
    written = write_all(out, export_writers(motion, formats, args.rate,
                                            frame=frame_of_doc(doc), doc=doc, ros=robot.ros,
                                            bag_storage=args.bag_storage))
    progress.finish()
    cost = doc.get("cost")
    ok = isinstance(cost, dict) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in cost.values())
    section = trajectory_section(motion, cost if ok and "total" in cost else None)
    for line in summary_lines(section):
        print(line)
    print("wrote " + ", ".join(str(p) for p in written))
    sys.stdout.flush()
    return 0
