"""plan.json: the plan as a document (schema in the README), and reading it back."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from htetran_opt.errors import PlanFileError
from htetran_opt.files.frames import doc_points, frame_of
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.motion.assemble import plan_pace
from htetran_opt.planning.pipeline import Plan

SCHEMA = "htetran-opt/plan/1"


def plan_to_dict(plan: Plan, motion=None, *, export_files: list[str] | None = None,
                 export_rate_hz: float | None = None) -> dict:
    """The plan document; with ``motion`` (:class:`htetran_opt.motion.Motion`) it carries the
    ``trajectory`` section (report, segment records, the free-space mask for re-export)."""
    ws, tiles, tiling = plan.workspace, plan.tiles, plan.tiling
    cx, cy, d = ws.wedge_of(tiling.uncovered)
    free_area = ws.free_area_m2()
    uncovered_area = len(tiling.uncovered) * ws.cell_size_m**2 / 4
    doc = {
        "schema": SCHEMA,
        "map": ws.name,
        "cell_size_m": ws.cell_size_m,
        "origin": [float(ws.origin[0]), float(ws.origin[1])],
        "grid_cells": [int(ws.shape[1]), int(ws.shape[0])],
        "morphologies": list(MORPHOLOGIES),
        "profile": plan.profile,
        "solver": plan.solver,
        "objective": plan.params.objective,  # what the tour minimised
        "pace": plan_pace(plan),  # the drive's pace: fraction of the planar limits
        "searches": [dict(s) for s in plan.searches],  # the tour searches per region
        "seed": plan.seed,
        "closed": plan.closed,
        "tiles": [
            {
                "index": i,
                "morphology": MORPHOLOGIES[int(tiles.morph[i])],
                "rotation": int(tiles.rot[i]),
                "blocks": tiles.blocks[i].tolist(),
                "waypoint": [float(tiles.xy[i, 0]), float(tiles.xy[i, 1]),
                             float(tiles.heading[i])],
                "region": int(tiling.region[i]),
            }
            for i in range(len(tiles))
        ],
        "order": list(plan.order),
        "regions": [
            {
                "region": t.region,
                "order": list(t.order),
                "solver_result": None if t.result is None else t.result.to_dict(),
            }
            for t in plan.tours
        ],
        "cost": plan.cost.to_dict(),
        "travel": plan.travel,
        "detours": [
            {"from": m.src, "to": m.dst, "straight_m": m.straight_m, "length_m": m.length_m,
             "path": m.path.tolist()}
            for m in plan.moves if m.path is not None
        ],
        "free_wedges": ws.n_free,
        "covered_wedges": tiling.n_covered,
        "uncovered_wedges": np.stack([cx, cy, d], axis=-1).tolist(),
        "free_area_m2": free_area,
        "uncovered_area_m2": uncovered_area,
        "uncovered_share": uncovered_area / free_area if free_area else 0.0,
        "coverage": coverage_figures(ws, tiling.n_covered),
        "lattice": lattice_record(ws),
        "tiling": {"method": tiling.method, "stats": _jsonable(tiling.stats)},
        "timings_s": plan.timings_s,
    }
    if motion is not None:
        from htetran_opt.files.motion_doc import trajectory_section

        doc["trajectory"] = trajectory_section(motion, plan.cost.to_dict(), free=ws.free,
                                               files=export_files, rate_hz=export_rate_hz)
    from htetran_opt.files.move_records import move_records, unreachable_records

    doc["moves"] = [r.to_dict() for r in move_records(plan)]
    doc["unreachable_tiles"] = unreachable_records(plan)
    if "trajectory" in doc:
        doc["trajectory"]["moves"] = doc["moves"]
    return doc_points(doc, frame_of(ws))  # waypoints, paths and vias in the map frame


def coverage_figures(ws, covered_wedges: int) -> dict:
    """What the tiles cover of the map's free floor (free pixels of an image map, the free
    wedges of a text or array map), of the free wedges, and the best the lattice allows."""
    wedge_m2 = ws.cell_size_m**2 / 4
    floor = ws.free_floor_m2
    covered = covered_wedges * wedge_m2
    free = ws.n_free * wedge_m2
    return {
        "free_floor_m2": floor,
        "free_floor_from": "pixels" if "free_floor_m2" in ws.meta else "wedges",
        "free_wedge_area_m2": free,
        "covered_area_m2": covered,
        "floor_share": covered / floor if floor else 0.0,
        "wedge_share": covered_wedges / ws.n_free if ws.n_free else 0.0,
        "lattice_share": free / floor if floor else 0.0,
    }


def lattice_record(ws) -> dict:
    """Where the lattice lies in the map frame: lattice point (0, 0) of the grid at ``origin``,
    its x axis at ``yaw``; how it was chosen (``mode``: auto, given, origin, or fixed for maps
    drawn on the lattice)."""
    rec = dict(ws.meta.get("lattice") or {"mode": "fixed"})
    rec.update({"origin": [float(ws.origin[0]), float(ws.origin[1])], "yaw_rad": ws.yaw,
                "yaw_deg": math.degrees(ws.yaw)})
    return _jsonable(rec)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_plan(path: str | Path) -> dict:
    """Load and validate a plan.json; errors name the file and the field."""
    path = Path(path)
    try:
        data = path.read_bytes()
        doc = json.loads(data.decode("utf-8"))
    except OSError as exc:
        raise PlanFileError(f"{path}: cannot read plan file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise PlanFileError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                            f"{exc.start})") from None
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(doc, dict):
        raise PlanFileError(f"{path}: expected a JSON object")
    for key in ("cell_size_m", "origin", "morphologies", "tiles", "order"):
        if key not in doc:
            raise PlanFileError(f"{path}: missing field '{key}'")
    cell = doc["cell_size_m"]
    if not isinstance(cell, int | float) or not math.isfinite(cell) or cell <= 0:
        raise PlanFileError(f"{path}: cell_size_m must be a positive number, got {cell!r}")
    tiles = doc["tiles"]
    if not isinstance(tiles, list):
        raise PlanFileError(f"{path}: tiles must be a list")
    for i, t in enumerate(tiles):
        if not isinstance(t, dict):
            raise PlanFileError(f"{path}: tiles[{i}] must be an object")
        if t.get("morphology") not in MORPHOLOGIES:
            raise PlanFileError(
                f"{path}: tiles[{i}].morphology {t.get('morphology')!r} is not a shape "
                f"(expected one of {', '.join(MORPHOLOGIES)})"
            )
        wp = t.get("waypoint")
        if not (isinstance(wp, list) and len(wp) == 3
                and all(isinstance(v, int | float) and math.isfinite(v) for v in wp)):
            raise PlanFileError(f"{path}: tiles[{i}].waypoint must be [x, y, heading_rad]")
    order = doc["order"]
    if not isinstance(order, list) or sorted(order) != list(range(len(tiles))):
        raise PlanFileError(f"{path}: order must list every tile index exactly once")
    return doc
