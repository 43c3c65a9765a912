"""Can a plan.json be trusted? Checks of a plan document against its own schema and map.

``export`` rebuilds trajectories from a plan file that anyone may have edited. Before any
motion is planned, :func:`check_plan` refuses, in one line naming the file and the field, a
document that

* has another or no ``schema`` version;
* places a tile block outside the grid, on a wedge another tile already covers, or (where the
  plan carries its free-space mask, ``trajectory.free_mask_hex``) on a blocked wedge, or whose
  mask has no free wedge at all or disagrees with ``free_wedges``;
* tours a tile in another region's tour, or orders a region so that the moves the planner
  recorded (``moves[]``, ``trajectory.segments[]``, ``detours[]``, ``trajectory.vias[]``, each
  ``from`` -> ``to``) are no longer moves of the tour: the routes around obstacles would be
  lost and the tour would drive through walls.

Field types the motion rebuild needs are checked there (``read_plan``, ``motion_doc``); this
module checks what they cannot see: consistency.
"""

from __future__ import annotations

import numpy as np

from htetran_opt.errors import PlanFileError
from htetran_opt.limits import MAX_GRID_CELLS


def check_plan(doc: dict, where: str = "plan.json") -> None:
    """Raise :class:`PlanFileError` if ``doc`` cannot be trusted (see the module docstring)."""
    from htetran_opt.files.planfile import SCHEMA

    schema = doc.get("schema")
    if schema != SCHEMA:
        what = "no schema field" if schema is None else f"schema {schema!r}"
        raise PlanFileError(f"{where}: {what}; this version reads {SCHEMA!r} (re-plan the map "
                            "with this version)")
    nx, ny = _grid(doc, where)
    free = _mask(doc, nx, ny, where)
    _check_blocks(doc, nx, ny, free, where)
    _check_tours(doc, where)


def _int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _grid(doc: dict, where: str) -> tuple[int, int]:
    grid = doc.get("grid_cells")
    if not (isinstance(grid, list) and len(grid) == 2 and all(_int(v) and v > 0 for v in grid)):
        raise PlanFileError(f"{where}: grid_cells must be [nx, ny] of positive integers, "
                            f"got {grid!r}")
    if grid[0] * grid[1] > MAX_GRID_CELLS:
        raise PlanFileError(f"{where}: grid_cells {grid} is {grid[0] * grid[1]:,} cells, above "
                            f"the limit of {MAX_GRID_CELLS:,} cells")
    return grid[0], grid[1]


def _mask(doc: dict, nx: int, ny: int, where: str) -> np.ndarray | None:
    traj = doc.get("trajectory")
    if not (isinstance(traj, dict) and "free_mask_hex" in traj):
        return None
    from htetran_opt.files.motion_doc import _free_mask_from_hex

    free = _free_mask_from_hex(traj["free_mask_hex"], nx, ny, where)
    n_free = int(free.sum())
    if n_free == 0:
        raise PlanFileError(f"{where}: trajectory.free_mask_hex has no free wedge: the plan's "
                            "map is all blocked")
    stated = doc.get("free_wedges")
    if _int(stated) and stated != n_free:
        raise PlanFileError(f"{where}: free_wedges is {stated} but trajectory.free_mask_hex "
                            f"has {n_free} free wedges")
    return free


def _check_blocks(doc: dict, nx: int, ny: int, free, where: str) -> None:
    owner: dict[tuple[int, int, int], int] = {}
    for i, t in enumerate(doc["tiles"]):
        blocks = t.get("blocks")
        if blocks is None:
            continue
        if not (isinstance(blocks, list) and len(blocks) == 4 and all(
                isinstance(w, list) and len(w) == 3 and all(_int(v) for v in w) for w in blocks)):
            raise PlanFileError(f"{where}: tiles[{i}].blocks must be 4 wedges [cx, cy, d]")
        for b, (cx, cy, d) in enumerate(blocks):
            name = f"{where}: tiles[{i}] block B{b + 1} at [{cx}, {cy}, {d}]"
            if not (0 <= cx < nx and 0 <= cy < ny and 0 <= d <= 3):
                raise PlanFileError(f"{name} lies outside the {nx} x {ny} grid")
            if free is not None and not free[cy, cx, d]:
                raise PlanFileError(f"{name} lies on a blocked wedge of the plan's map")
            other = owner.setdefault((cx, cy, d), i)
            if other != i:
                raise PlanFileError(f"{name} overlaps tiles[{other}]")


def _tour_pairs(order: list[int], closed: bool) -> list[tuple[int, int]]:
    pairs = list(zip(order[:-1], order[1:], strict=True))
    if closed and len(order) > 1:  # the return move (a tour of two tiles may record one)
        pairs.append((order[-1], order[0]))
    return pairs


def _check_tours(doc: dict, where: str) -> None:
    tiles = doc["tiles"]
    regions = doc.get("regions")
    if not isinstance(regions, list):
        return  # motion_doc names a missing or malformed regions field
    closed = doc.get("closed", True)
    moves: set[tuple[int, int]] = set()
    for k, r in enumerate(regions):
        order = r.get("order") if isinstance(r, dict) else None
        if not (isinstance(order, list) and all(_int(v) and 0 <= v < len(tiles) for v in order)):
            raise PlanFileError(f"{where}: regions[{k}].order must list tile indices "
                                f"0..{len(tiles) - 1}")
        region = r.get("region")
        for v in order:
            tr = tiles[v].get("region") if isinstance(tiles[v], dict) else None
            if _int(region) and _int(tr) and tr != region:
                raise PlanFileError(f"{where}: regions[{k}] (region {region}) tours tiles[{v}], "
                                    f"which lies in region {tr}")
        moves.update(_tour_pairs(order, closed is not False))
    traj = doc.get("trajectory") if isinstance(doc.get("trajectory"), dict) else {}
    for field, records in (("moves", doc.get("moves")), ("detours", doc.get("detours")),
                           ("trajectory.segments", traj.get("segments")),
                           ("trajectory.vias", traj.get("vias"))):
        for j, rec in enumerate(records if isinstance(records, list) else ()):
            if not isinstance(rec, dict) or not ("from" in rec and "to" in rec):
                continue
            pair = (rec["from"], rec["to"])
            if not (_int(pair[0]) and _int(pair[1])):
                raise PlanFileError(f"{where}: {field}[{j}].from and .to must be tile indices")
            if pair not in moves:
                raise PlanFileError(
                    f"{where}: {field}[{j}] records the move tiles[{pair[0]}] -> "
                    f"tiles[{pair[1]}], which the region tours no longer make: the order was "
                    "changed after planning (re-plan instead)")
