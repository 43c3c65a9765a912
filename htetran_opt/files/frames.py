"""Lattice frame -> map frame at the output boundary.

Planning works in the lattice frame (the map frame turned by -yaw about the workspace origin,
see :class:`htetran_opt.maps.workspace.Workspace`); what leaves the toolkit (plan.json
waypoints and paths, trajectory samples, pictures, bags) is in the map frame. A frame is
``(origin (x, y), yaw)``: a lattice-frame point p is the map point origin + R(yaw)(p - origin),
a heading h is h + yaw. With yaw 0 every function here is the identity.
"""

from __future__ import annotations

import copy
import math

import numpy as np


def frame_of(ws) -> tuple[tuple[float, float], float]:
    return (float(ws.origin[0]), float(ws.origin[1])), float(getattr(ws, "yaw", 0.0))


def frame_of_doc(doc: dict) -> tuple[tuple[float, float], float]:
    """The frame of a plan document: its ``origin`` and ``lattice.yaw_rad`` (0 if absent)."""
    lat = doc.get("lattice")
    yaw = lat.get("yaw_rad", 0.0) if isinstance(lat, dict) else 0.0
    if isinstance(yaw, bool) or not isinstance(yaw, int | float) or not math.isfinite(yaw):
        yaw = 0.0
    o = doc.get("origin", (0.0, 0.0))
    return (float(o[0]), float(o[1])), float(yaw)


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def points(xy, frame, inverse: bool = False) -> np.ndarray:
    """(..., 2) points from the lattice to the map frame (``inverse``: back)."""
    (ox, oy), yaw = frame
    xy = np.asarray(xy, dtype=float)
    if not yaw:
        return xy
    r = _rot(-yaw if inverse else yaw)
    return (xy - [ox, oy]) @ r.T + [ox, oy]


def vectors(v, frame, inverse: bool = False) -> np.ndarray:
    """(..., 2) velocities or accelerations: turned only."""
    yaw = frame[1]
    v = np.asarray(v, dtype=float)
    return v if not yaw else v @ _rot(-yaw if inverse else yaw).T


def samples(s, frame):
    """``trajectories.Samples`` (x, y, psi first) with the base pose in the map frame."""
    from dataclasses import replace

    yaw = frame[1]
    if not yaw:
        return s
    q, qd, qdd = s.q.copy(), s.qd.copy(), s.qdd.copy()
    q[:, :2] = points(q[:, :2], frame)
    q[:, 2] += yaw
    qd[:, :2] = vectors(qd[:, :2], frame)
    qdd[:, :2] = vectors(qdd[:, :2], frame)
    jerk = None
    if s.jerk is not None:
        jerk = s.jerk.copy()
        jerk[:, :2] = vectors(jerk[:, :2], frame)
    return replace(s, q=q, qd=qd, qdd=qdd, jerk=jerk)


def doc_points(doc: dict, frame, inverse: bool = False) -> dict:
    """A copy of a plan document with its waypoints, detour paths and via points moved to the
    map frame (``inverse``: back to the lattice frame). Malformed entries are left as they are
    (``read_plan`` and the motion reader report them)."""
    if not frame[1]:
        return doc
    doc = copy.deepcopy(doc)
    yaw = -frame[1] if inverse else frame[1]
    for t in doc.get("tiles", []) if isinstance(doc.get("tiles"), list) else []:
        wp = t.get("waypoint") if isinstance(t, dict) else None
        if _xy_list(wp, 3):
            x, y = points(wp[:2], frame, inverse).tolist()
            t["waypoint"] = [x, y, float(wp[2]) + yaw]
    for d in doc.get("detours", []) if isinstance(doc.get("detours"), list) else []:
        if isinstance(d, dict) and _path(d.get("path")):
            d["path"] = points(d["path"], frame, inverse).reshape(-1, 2).tolist()
    traj = doc.get("trajectory")
    for v in traj.get("vias", []) if isinstance(traj, dict) and isinstance(
            traj.get("vias"), list) else []:
        if isinstance(v, dict) and _path(v.get("points")):
            v["points"] = points(v["points"], frame, inverse).reshape(-1, 2).tolist()
        poses = v.get("poses") if isinstance(v, dict) else None
        if isinstance(poses, list) and poses and all(_xy_list(q, 6) for q in poses):
            xy = points([q[:2] for q in poses], frame, inverse).reshape(-1, 2).tolist()
            v["poses"] = [[*p, float(q[2]) + yaw, *q[3:]] for p, q in zip(xy, poses,
                                                                          strict=True)]
    for m in doc.get("moves", []) if isinstance(doc.get("moves"), list) else []:
        for part in m.get("motion", []) if isinstance(m, dict) else []:
            q = part.get("to") if isinstance(part, dict) else None
            if _xy_list(q, 6):
                x, y = points(q[:2], frame, inverse).tolist()
                part["to"] = [x, y, float(q[2]) + yaw, *q[3:]]
    for u in doc.get("unreachable_tiles", []) if isinstance(doc.get("unreachable_tiles"),
                                                            list) else []:
        wp = u.get("waypoint") if isinstance(u, dict) else None
        if _xy_list(wp, 3):
            x, y = points(wp[:2], frame, inverse).tolist()
            u["waypoint"] = [x, y, float(wp[2]) + yaw]
    if isinstance(traj, dict) and "moves" in doc:
        traj["moves"] = doc["moves"]
    return doc


def _xy_list(v, n: int) -> bool:
    return (isinstance(v, list) and len(v) == n and all(
        isinstance(c, int | float) and not isinstance(c, bool) and math.isfinite(c) for c in v))


def _path(p) -> bool:
    return isinstance(p, list) and len(p) > 0 and all(_xy_list(q, 2) for q in p)
