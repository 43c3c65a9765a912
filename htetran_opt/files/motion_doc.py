"""plan.json's motion side: the ``trajectory`` section, and motions rebuilt from a plan document."""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.errors import PlanFileError
from htetran_opt.limits import MIN_PACE, is_pace
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.model.robot import Robot
from htetran_opt.motion.assemble import ENERGY_RATE_HZ, Motion, _check_mode, build_motion
from htetran_opt.motion.footprint import Footprint, block_vertices, wedge_vertices
from htetran_opt.motion.kinematics import poses


def free_mask_hex(free: np.ndarray) -> list[str]:
    """Rows cy = 0.. of hex digits, one per cell: bit d set when wedge d (S, E, N, W) is free."""
    bits = (np.asarray(free, dtype=np.int64) << np.arange(4)).sum(axis=2)
    return ["".join("0123456789abcdef"[v] for v in row) for row in bits.tolist()]


def _free_mask_from_hex(rows, nx: int, ny: int, where: str) -> np.ndarray:
    if not isinstance(rows, list) or len(rows) != ny:
        raise PlanFileError(f"{where}: trajectory.free_mask_hex must be a list of {ny} rows")
    free = np.zeros((ny, nx, 4), dtype=bool)
    for cy, row in enumerate(rows):
        if not isinstance(row, str) or len(row) != nx:
            raise PlanFileError(
                f"{where}: trajectory.free_mask_hex[{cy}] must be a string of {nx} hex digits")
        try:
            vals = np.array([int(ch, 16) for ch in row], dtype=np.int64)
        except ValueError:
            raise PlanFileError(
                f"{where}: trajectory.free_mask_hex[{cy}] holds a non-hex digit") from None
        free[cy] = (vals[:, None] >> np.arange(4)) & 1
    return free


def motion_inputs_from_doc(doc: dict, robot: Robot, where: str = "plan.json"):
    """Poses, morphology indices, tours, closed flag, footprint (or None) and vias of a plan
    document that :func:`htetran_opt.files.planfile.read_plan` accepted. Errors name the field.
    Waypoints and vias come back from the map frame to the lattice frame of the blocks."""
    from htetran_opt.files.frames import doc_points, frame_of_doc

    doc = doc_points(doc, frame_of_doc(doc), inverse=True)
    cell = float(doc["cell_size_m"])
    if not math.isclose(cell, robot.cell_size_m, rel_tol=1e-9):
        raise PlanFileError(
            f"{where}: cell_size_m {cell} does not match the robot's cell size "
            f"{robot.cell_size_m} (leg_m * sqrt(2)); use the robot file the plan was made with")
    origin = doc["origin"]
    if not (isinstance(origin, list) and len(origin) == 2
            and all(isinstance(v, int | float) for v in origin)):
        raise PlanFileError(f"{where}: origin must be [x, y]")
    tiles = doc["tiles"]
    morph = np.array([MORPHOLOGIES.index(t["morphology"]) for t in tiles], dtype=np.int64)
    wp = np.array([t["waypoint"] for t in tiles], dtype=float).reshape(-1, 3)
    q = poses(morph, wp[:, :2], wp[:, 2], robot)
    _check_blocks(doc, q, cell, origin, where)
    closed = doc.get("closed", True)
    if not isinstance(closed, bool):
        raise PlanFileError(f"{where}: closed must be true or false")
    if "regions" not in doc:
        raise PlanFileError(f"{where}: missing field 'regions'")
    regions = doc["regions"]
    if not isinstance(regions, list):
        raise PlanFileError(f"{where}: regions must be a list")
    tours, seen = [], []
    for i, r in enumerate(regions):
        order = r.get("order") if isinstance(r, dict) else None
        if not (isinstance(order, list) and order
                and all(isinstance(v, int) and not isinstance(v, bool) for v in order)):
            raise PlanFileError(f"{where}: regions[{i}].order must be a non-empty list of "
                                "tile indices")
        region = r.get("region", i)
        if not isinstance(region, int) or isinstance(region, bool):
            raise PlanFileError(f"{where}: regions[{i}].region must be an integer")
        tours.append((region, order))
        seen += order
    if sorted(seen) != list(range(len(tiles))):
        raise PlanFileError(f"{where}: regions[].order must list every tile index exactly once")
    footprint = None
    traj = doc.get("trajectory")
    if isinstance(traj, dict) and "free_mask_hex" in traj:
        grid = doc.get("grid_cells")
        if not (isinstance(grid, list) and len(grid) == 2
                and all(isinstance(v, int) and v > 0 for v in grid)):
            raise PlanFileError(f"{where}: grid_cells must be [nx, ny]")
        free = _free_mask_from_hex(traj["free_mask_hex"], grid[0], grid[1], where)
        footprint = Footprint(free, cell, (float(origin[0]), float(origin[1])))
    vias = {}
    for i, v in enumerate(traj.get("vias", []) if isinstance(traj, dict) else []):
        pts = v.get("points") if isinstance(v, dict) else None
        ok = (isinstance(pts, list) and all(
            isinstance(p, list) and len(p) == 2
            and all(isinstance(c, int | float) and math.isfinite(c) for c in p) for p in pts)
            and all(isinstance(v.get(k), int) and 0 <= v[k] < len(tiles) for k in ("from", "to")))
        if not ok:
            raise PlanFileError(f"{where}: trajectory.vias[{i}] must be "
                                "{from: tile, to: tile, points: [[x, y], ...]}")
        vias[(v["from"], v["to"])] = np.array(pts, dtype=float).reshape(-1, 2)
        via_poses = v.get("poses")
        if via_poses is not None:
            if not (isinstance(via_poses, list) and len(via_poses) == len(pts) and all(
                    isinstance(p, list) and len(p) == 6 and all(
                        isinstance(c, int | float) and not isinstance(c, bool)
                        and math.isfinite(c) for c in p) for p in via_poses)):
                raise PlanFileError(f"{where}: trajectory.vias[{i}].poses must hold one "
                                    "[x, y, psi, h1, h2, h3] per point")
            full = np.array(via_poses, dtype=float)
            if not np.allclose(full[:, :2], vias[(v["from"], v["to"])], atol=1e-6):
                raise PlanFileError(f"{where}: trajectory.vias[{i}].poses do not match its "
                                    "points")
            vias[(v["from"], v["to"])] = full
    return q, morph, tours, closed, footprint, vias


def _check_blocks(doc: dict, q: np.ndarray, cell: float, origin, where: str) -> None:
    """Where tiles list their blocks, the pose must reproduce them (a cheap consistency check)."""
    tiles = doc["tiles"]
    idx, blocks = [], []
    for i, t in enumerate(tiles):
        b = t.get("blocks")
        if b is None:
            continue
        if not (isinstance(b, list) and len(b) == 4 and all(
                isinstance(w, list) and len(w) == 3
                and all(isinstance(v, int) and not isinstance(v, bool) for v in w) for w in b)
                and all(0 <= w[2] <= 3 for w in b)):
            raise PlanFileError(f"{where}: tiles[{i}].blocks must be 4 wedges [cx, cy, d]")
        idx.append(i)
        blocks.append(b)
    if not idx:
        return
    want = wedge_vertices(np.array(blocks), cell, origin)
    got = block_vertices(q[idx], cell)
    err = np.abs(got - want).max(axis=(1, 2, 3))
    bad = np.flatnonzero(err > 1e-6 * max(1.0, cell))
    if len(bad):
        i = idx[bad[0]]
        raise PlanFileError(
            f"{where}: tiles[{i}]: waypoint {tiles[i]['waypoint']} does not place a "
            f"{tiles[i]['morphology']} on its blocks {tiles[i]['blocks']}")


def doc_pace(doc: dict, where: str = "plan.json") -> float:
    """The drive pace a plan document records (``pace``; 1 for files written before it)."""
    pace = doc.get("pace", 1.0)
    if not is_pace(pace):
        raise PlanFileError(f"{where}: pace must be a number in [{MIN_PACE:g}, 1], got {pace!r}")
    return float(pace)


def motion_from_doc(doc: dict, robot: Robot, *, mode: str = "sequential", speed: float = 1.0,
                    method: str = "ruckig", where: str = "plan.json") -> Motion:
    """Rebuild the trajectories of a plan document (see :func:`motion_inputs_from_doc`), at
    the drive pace it records (:func:`doc_pace`)."""
    _check_mode(mode)
    pace = doc_pace(doc, where)
    q, morph, tours, closed, footprint, vias = motion_inputs_from_doc(doc, robot, where)
    reason = (f"{where} holds no free-space mask (trajectory.free_mask_hex): "
              "the swept footprint cannot be checked")
    return build_motion(q, morph, tours, robot, closed=closed, mode=mode, speed=speed,
                        method=method, footprint=footprint, no_footprint_reason=reason,
                        vias=vias, pace=pace)


def _via_record(a: int, b: int, p) -> dict:
    """A via entry: the points [[x, y], ...] and, for planned whole-body moves, the full
    segment end poses [[x, y, psi, h1, h2, h3], ...] (shape and heading on the way)."""
    p = np.asarray(p, dtype=float)
    out = {"from": int(a), "to": int(b), "points": p[:, :2].tolist()}
    if p.ndim == 2 and p.shape[1] == 6:
        out["poses"] = p.tolist()
    return out


def trajectory_section(motion: Motion, cost: dict | None = None, *,
                       free: np.ndarray | None = None, files: list[str] | None = None,
                       rate_hz: float | None = None) -> dict:
    """The ``trajectory`` object of plan.json (fields in the README)."""
    tot = motion.totals().to_dict()
    segs = [r.to_dict(region=t.region) for t in motion.tours for r in t.records]
    out = {
        "mode": motion.mode,
        "speed": motion.speed,
        "pace": motion.pace,
        "method": motion.method,
        "energy_rate_hz": ENERGY_RATE_HZ,
        **tot,
        "cost_weight": None if cost is None else {k: float(v) for k, v in cost.items()},
        "segments_total": len(segs),
        "segments_blended": sum(s["mode"] == "blended" for s in segs),
        "segments_fallback": sum(s["fallback_reason"] is not None for s in segs),
        "limits": {
            "planar": dict(zip(("velocity", "acceleration", "jerk"),
                               motion.limits.planar.as_tuple(), strict=True)),
            "heading": dict(zip(("velocity", "acceleration", "jerk"),
                                motion.limits.heading.as_tuple(), strict=True)),
            "hinge": dict(zip(("velocity", "acceleration", "jerk"),
                              motion.limits.hinge[0].as_tuple(), strict=True)),
        },
        "power_model": {
            "rolling_coefficient": motion.power_model.rolling_coefficient,
            "gravity_mps2": motion.power_model.gravity,
            "idle_W": motion.power_model.idle_power_W,
            "copper_loss_W_per_N2": motion.power_model.copper_coefficient_W_per_N2,
            "drive_efficiency": motion.power_model.drive_efficiency,
            "turn_mu": motion.power_model.turn_friction_coefficient,
            "servo_friction_mu": motion.power_model.servo_friction_coefficient,
            "servo_efficiency": motion.power_model.servo_efficiency,
            "servo_copper_W_per_Nm2": motion.power_model.servo_copper_W_per_Nm2,
            "servo_hold_W": motion.power_model.servo_hold_W,
        },
        "contact_tol_m": None if motion.footprint is None else motion.footprint.tol_m,
        "regions": [
            {
                "region": t.region,
                "tiles": len(t.tiles),
                "closed": t.closed,
                "segments": t.n_segments,
                "time_s": t.report.time_s,
                "energy_J": t.report.energy_J,
                "motion_energy_J": t.report.motion_J,
                "translation_J": t.report.translation_J,
                "transformation_J": t.report.transformation_J,
                "orientation_J": t.report.orientation_J,
            }
            for t in motion.tours
        ],
        "segments": segs,
        "vias": [_via_record(a, b, p) for (a, b), p in motion.vias.items()],
    }
    if files is not None:
        out["export"] = {"rate_hz": rate_hz, "files": files}
    if free is not None:
        out["free_mask_hex"] = free_mask_hex(free)
    return out
