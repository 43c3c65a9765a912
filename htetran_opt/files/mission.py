"""mission.yaml: the plan as steps a ROS 2 robot executes one after another.

One entry per tile in visiting order, per region tour: the tile's pose (x, y, yaw in the map
frame), its shape, the hinge targets (joint names and positions with the robot file's zero
offsets, as in the bag), and the move that brings the robot there: the via points of a routed
move and the motion sequence, one action per phase of the exported trajectory, in order, with
its start time and duration:

- ``reconfigure``: hinges to ``joints`` (a FollowJointTrajectory goal: one point at
  ``duration_s``), base still;
- ``rotate``: turn in place to ``pose.yaw``;
- ``drive``: straight to ``pose`` (x, y), heading kept (the robot is holonomic);
- ``blended``: everything at once to ``pose`` and ``joints`` (a blended segment whose swept
  footprint was checked free).

A Nav2 waypoint follower plus a FollowJointTrajectory client runs it step by step: for each
action send a pose goal (``rotate``, ``drive``) or a joint goal (``reconfigure``), or both
(``blended``), and wait for it. A closed tour ends with a ``return`` step back to the first
tile. Where plan.json holds per-move motion records (``moves``: method, cost, length,
clearance and the planned parts), each step carries its record unchanged under
``motion_record``; older plans without them give the same steps without it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SCHEMA = "htetran-opt/mission/1"
_ACTION = {"transformation": "reconfigure", "orientation": "rotate", "translation": "drive",
           "blended": "blended"}


def _f(v) -> float:
    return round(float(v), 6) + 0.0  # + 0.0: no "-0.0" in the file


def _joints(q, names, zero) -> dict:
    return {n: _f(q[3 + k] - zero[k]) for k, n in enumerate(names)}


def _move_records(doc: dict) -> dict:
    """plan.json's per-move motion records (``moves[]``, or ``trajectory.moves[]``), by
    (from, to), where the plan has them; anything malformed is left out."""
    moves = doc.get("moves") if isinstance(doc, dict) else None
    if not isinstance(moves, list):
        traj = doc.get("trajectory") if isinstance(doc, dict) else None
        moves = traj.get("moves") if isinstance(traj, dict) else None
    out = {}
    for m in moves if isinstance(moves, list) else []:
        if isinstance(m, dict) and isinstance(m.get("from"), int) and isinstance(m.get("to"), int):
            out[(m["from"], m["to"])] = m
    return out


def mission_doc(doc: dict, motion, ros, frame=None) -> dict:
    """The mission of a plan document ``doc`` and its :class:`htetran_opt.motion.Motion`;
    ``ros`` is the robot's :class:`htetran_opt.model.ros_names.RosNames`; ``frame``: the
    lattice frame of the motion (:mod:`htetran_opt.files.frames`): poses are written in the
    map frame."""
    from htetran_opt.files.frames import points

    names, zero = list(ros.hinge_joints), ros.hinge_zero_rad
    yaw = 0.0 if frame is None else float(frame[1])

    def _pose(q) -> dict:
        x, y = points(np.asarray(q[:2], dtype=float), frame) if yaw else q[:2]
        h = q[2] + yaw
        return {"x": _f(x), "y": _f(y), "yaw": _f(np.arctan2(np.sin(h), np.cos(h)))}

    def _action(ph) -> dict:
        kind = _ACTION.get(ph.kind, ph.kind)
        out = {"action": kind, "t_start_s": _f(ph.t_start), "duration_s": _f(ph.duration)}
        if kind in ("rotate", "drive", "blended"):
            out["pose"] = _pose(ph.q_to)
        if kind in ("reconfigure", "blended"):
            out["joints"] = _joints(ph.q_to, names, zero)
        return out

    tiles = doc["tiles"]
    records = _move_records(doc)
    regions = []
    for tour in motion.tours:
        traj = tour.trajectory
        by_move: dict[tuple[int, int], list] = {}
        for rec, seg in zip(tour.records, traj.segments, strict=True):
            by_move.setdefault((rec.src, rec.dst), []).append((rec, seg))
        stops = list(tour.tiles) + ([tour.tiles[0]] if tour.closed else [])
        steps = []
        for k, tile in enumerate(stops):
            t = tiles[tile]
            q = traj.q0 if k == 0 else by_move[(stops[k - 1], tile)][-1][1].q_goal
            step = {
                "step": k,
                "tile": int(tile),
                "kind": "start" if k == 0 else ("return" if k == len(tour.tiles) else "visit"),
                "shape": t["morphology"],
                "pose": _pose(q),
                "joints": _joints(q, names, zero),
            }
            if k > 0:
                key = (stops[k - 1], tile)
                parts = by_move[key]
                step["move"] = {
                    "from_tile": int(key[0]),
                    "via": [[_pose(s.q_goal)["x"], _pose(s.q_goal)["y"]] for _, s in parts[:-1]],
                    "t_start_s": _f(parts[0][1].t_start),
                    "duration_s": _f(sum(s.duration for _, s in parts)),
                    "actions": [_action(ph) for _, s in parts for ph in s.phases
                                if ph.duration > 0],
                }
                if key in records:
                    step["move"]["motion_record"] = records[key]
            steps.append(step)
        regions.append({"region": int(tour.region), "closed": bool(tour.closed),
                        "duration_s": _f(traj.duration), "steps": steps})
    return {
        "schema": SCHEMA,
        "map": doc.get("map"),
        "frame_id": ros.map_frame,
        "base_frame": ros.base_frame,
        "joint_names": names,
        "hinge_zero_deg": list(ros.hinge_zero_deg),
        "mode": motion.mode,
        "units": "m, rad, s; yaw counter-clockwise from the map x axis, in [-pi, pi]",
        "regions": regions,
    }


def write_mission(path: str | Path, doc: dict, motion, ros, frame=None) -> None:
    import yaml

    text = yaml.safe_dump(mission_doc(doc, motion, ros, frame), sort_keys=False,
                          default_flow_style=None, width=100)
    Path(path).write_text("# hTetran coverage mission (htetran-opt); see the README, 'mission'\n"
                          + text)
