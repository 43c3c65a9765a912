"""The Python façade: a map in, a plan out, its files written — with the default robot and
the default :class:`~htetran_opt.planning.params.PlanParams` unless told otherwise.

>>> import htetran_opt as ht                                        # doctest: +SKIP
>>> p = ht.plan("scenario2", solver="aco", seed=1)                  # a name, a path or an array
>>> ht.save(p, "out/", export=("csv", "rosbag"))                    # plan.json, plan.png, ...

:func:`plan` takes what :func:`workspace` takes: a built-in map name or a map file path, a
:class:`~htetran_opt.maps.workspace.Workspace`, a numpy grid of 0/1 cells (or (ny, nx, 4)
wedges; row 0 at the bottom), an occupancy grid (values -1..100, with ``resolution_m``) or a
``nav_msgs/OccupancyGrid``-like message.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from htetran_opt.errors import HtetranError
from htetran_opt.files.frames import frame_of
from htetran_opt.files.outdir import stale_outputs, write_all
from htetran_opt.files.planfile import plan_to_dict
from htetran_opt.files.render import render_plan
from htetran_opt.files.trajectory_files import export_writers
from htetran_opt.maps.builtin import load_map
from htetran_opt.maps.occupancy import from_message, from_occupancy
from htetran_opt.maps.workspace import Workspace, from_array
from htetran_opt.model.robot import Robot, load_robot
from htetran_opt.motion.assemble import Motion, plan_motion
from htetran_opt.planning import pipeline
from htetran_opt.planning.params import EXPORT_FORMATS, ParamsError, PlanParams, did_you_mean

__all__ = ["plan", "save", "timed", "workspace"]


def workspace(source=None, cell_size_m: float | None = None, *, resolution_m: float | None = None,
              origin=(0.0, 0.0)) -> Workspace:
    """The workspace of ``source`` on a lattice of ``cell_size_m`` (default: the default
    robot's). ``resolution_m`` marks an array as an occupancy grid of that many metres per
    grid cell; ``origin`` is the world position of its lower-left corner."""
    if cell_size_m is None:
        cell_size_m = load_robot().cell_size_m
    if isinstance(source, Workspace):
        if not math.isclose(source.cell_size_m, cell_size_m, rel_tol=1e-9):
            raise HtetranError(f"workspace {source.name!r}: cell size {source.cell_size_m} m "
                               f"differs from the robot's {cell_size_m} m")
        return source
    if source is None or isinstance(source, str | Path):
        return load_map(source, cell_size_m)
    if hasattr(source, "info") and hasattr(source, "data"):
        return from_message(source, cell_size_m)
    if isinstance(source, np.ndarray | list | tuple):
        if resolution_m is not None:
            return from_occupancy(source, resolution_m, cell_size_m, origin=origin)
        return from_array(source, cell_size_m, origin=origin)
    raise HtetranError(f"map: expected a map name or path, a Workspace, a numpy grid or an "
                       f"OccupancyGrid-like message, got {type(source).__name__}")


def plan(map=None, robot: Robot | str | Path | None = None, params: PlanParams | None = None,
         *, resolution_m: float | None = None, origin=(0.0, 0.0), progress=None,
         **changes) -> pipeline.Plan:
    """Plan complete coverage of ``map`` (see :func:`workspace`; default ``scenario1``).

    ``robot``: a :class:`Robot` or a robot TOML path (default: the built-in robot).
    ``params``: a :class:`PlanParams` (default: the defaults); keyword ``changes`` replace
    its fields, e.g. ``plan("scenario2", solver="aco", seed=3)``.
    """
    robot = robot if isinstance(robot, Robot) else load_robot(robot)
    params = PlanParams() if params is None else params
    if changes:
        known = [f.name for f in fields(params)]
        for key in changes:
            if key not in known:
                raise ParamsError(key, f"unknown parameter{did_you_mean(key, known)}; "
                                  f"expected one of {', '.join(known)}")
        params = replace(params, **changes)
    ws = workspace(map, robot.cell_size_m, resolution_m=resolution_m, origin=origin)
    return pipeline.plan(ws, robot, params, progress=progress)


def timed(plan: pipeline.Plan) -> Motion:
    """The timed trajectories of ``plan`` in the motion mode and speed of its parameters."""
    return plan_motion(plan, mode=plan.params.motion, speed=plan.params.speed)


def _formats(export) -> list[str]:
    items = export.split(",") if isinstance(export, str) else list(export or ())
    out = []
    for item in items:
        fmt = str(item).strip().lower()
        if fmt not in EXPORT_FORMATS:
            raise HtetranError(f"export: unknown format {item!r} (expected "
                               f"{', '.join(EXPORT_FORMATS)})")
        if fmt not in out:
            out.append(fmt)
    return out


def save(plan: pipeline.Plan, out_dir: str | Path = "plan_out", *,
         export: Sequence[str] | str = (), rate_hz: float = 100.0,
         trajectory: Motion | None = None, picture: bool = True) -> list[Path]:
    """Write plan.json (with its trajectory section), plan.png and the trajectory files of
    ``export`` (csv, json, rosbag) into ``out_dir``, all or nothing; the paths written.

    ``trajectory``: the plan's :func:`timed` motion when already built (else it is built here)."""
    formats = _formats(export)
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, int | float) or not (
            math.isfinite(rate_hz) and rate_hz > 0):
        raise HtetranError(f"rate_hz: expected a sample rate > 0 Hz, got {rate_hz!r}")
    traj = timed(plan) if trajectory is None else trajectory
    files = export_writers(traj, formats, rate_hz, frame=frame_of(plan.workspace),
                           doc=lambda: doc, ros=plan.robot.ros)  # doc: built just below
    doc = plan_to_dict(plan, traj, export_files=list(files) if files else None,
                       export_rate_hz=rate_hz if files else None)
    writers = {"plan.json": lambda p: p.write_text(json.dumps(doc, indent=1))}
    if picture:
        writers["plan.png"] = lambda p: render_plan(plan, p, motion=traj)
    writers.update(files)
    return write_all(out_dir, writers, remove=stale_outputs(out_dir, writers))
