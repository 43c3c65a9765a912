"""Tilers: exact (backtracking, CP-SAT) and maximum coverage, behind one ``tile`` function.

``auto`` works region by region: a region whose wedge count is a multiple of 4 and that
has at most ``exact_max_tiles`` tiles is tiled exactly by CP-SAT (the optimising tiler);
if that proves impossible or runs out of time, or the region is larger, it gets the
maximum-coverage tiler. ``windows`` is ``auto`` whose regions above ``exact_max_tiles``
tiles then get the windowed CP-SAT pass (:func:`htetran_opt.tiling.windows.improve_windows`:
the same shape/heading-change objective as ``cpsat``, window by window, coverage unchanged).
It is not the default: it lowers that objective on every floor measured, and the plan's time
and energy on warehouse aisles (2-5 %), but on office floors the plans came out 0.4-2.3 %
slower (``benchmarks/results/windows.md``) for up to ~25 s more CPU at 10,000 tiles.
Each region's method is recorded in ``Tiling.stats["regions"]``, with the window pass's
statistics under ``"windows"``.
"""

from __future__ import annotations

import time

import numpy as np

from htetran_opt.errors import TilingError
from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling.backtrack import tile_backtrack
from htetran_opt.tiling.check import check_tiling
from htetran_opt.tiling.coverage import tile_coverage
from htetran_opt.tiling.cpsat import tile_cpsat
from htetran_opt.tiling.model import Candidates, Tiling, candidates
from htetran_opt.tiling.windows import improve_windows

METHODS = ("auto", "windows", "backtrack", "cpsat", "coverage")

__all__ = ["METHODS", "Candidates", "Tiling", "candidates", "check_tiling", "tile",
           "tile_backtrack", "tile_coverage", "tile_cpsat", "merge", "improve_windows"]


def tile(ws: Workspace, method: str = "auto", *, time_limit: float = 5.0, seed: int = 0,
         exact_max_tiles: int = 300, windows: bool | None = None) -> Tiling:
    """Tile ``ws`` with ``method`` (see the module docstring); ``windows`` (``auto`` and
    ``windows`` only): the windowed CP-SAT pass on large regions' coverage tilings on (True)
    or off (False); None: as the method says (on for ``windows``, off for ``auto``)."""
    if method not in METHODS:
        raise TilingError(
            f"unknown tiling method {method!r} (expected one of {', '.join(METHODS)})")
    if method == "backtrack":
        result = tile_backtrack(ws, time_limit=time_limit, seed=seed)
    elif method == "cpsat":
        result = tile_cpsat(ws, time_limit=time_limit, seed=seed)
    elif method == "coverage":
        result = tile_coverage(ws, time_limit=time_limit, seed=seed)
    else:
        on = (method == "windows") if windows is None else bool(windows)
        result = _auto(ws, time_limit, seed, exact_max_tiles, on, method)
    check_tiling(result)
    return result


def _auto(ws: Workspace, time_limit: float, seed: int, exact_max_tiles: int,
          windows: bool = False, method: str = "auto") -> Tiling:
    labels, k = ws.regions()
    parts, records = [], []
    t0 = time.perf_counter()
    for region in range(1, k + 1):
        mask = labels == region
        size = int(mask.sum())
        sub = Workspace(mask, ws.cell_size_m, ws.origin, ws.name)
        record = {"region": region, "free_wedges": size}
        part = None
        if size % 4 == 0 and size // 4 <= exact_max_tiles:
            try:
                part = tile_cpsat(sub, time_limit=time_limit, seed=seed)
                record["method"] = "cpsat"
            except TilingError as exc:
                record["exact_failed"] = str(exc)
        elif size % 4:
            record["exact_failed"] = f"{size} free wedges is not a multiple of 4"
        else:
            record["exact_failed"] = f"{size // 4} tiles is above exact_max_tiles={exact_max_tiles}"
        if part is None:
            part = tile_coverage(sub, time_limit=time_limit, seed=seed)
            record["method"] = "coverage"
            if windows and size // 4 > exact_max_tiles:  # keeps the coverage tiling's stats
                part = improve_windows(part, seed=seed)
                record["windows"] = dict(part.stats["windows"])
        record["uncovered_wedges"] = len(part.uncovered)
        record["wall_capped"] = (bool(part.stats.get("wall_capped", False))
                                 or bool(record.get("windows", {}).get("capped", False)))
        parts.append(part)
        records.append(record)
    merged = merge(ws, parts, method)
    merged.stats.update({"regions": records, "wall_time_s": time.perf_counter() - t0})
    return merged


def merge(ws: Workspace, parts: list[Tiling], method: str) -> Tiling:
    """Join tilings of disjoint parts of ``ws`` into one tiling of ``ws``."""
    labels, _ = ws.regions()
    def cat(name, shape):
        return (np.concatenate([getattr(p, name) for p in parts])
               if parts else np.zeros(shape, dtype=np.int64))
    wedges = cat("wedges", (0, 4)).reshape(-1, 4)
    covered = np.zeros(ws.free.size, dtype=bool)
    covered[wedges.ravel()] = True
    free_ids = np.flatnonzero(ws.free.ravel())
    return Tiling(
        ws, cat("morph", (0,)), cat("rot", (0,)), cat("offset", (0, 2)).reshape(-1, 2), wedges,
        free_ids[~covered[free_ids]], labels.ravel()[wedges[:, 1]] if len(wedges) else
        np.zeros(0, dtype=np.int64), method, {},
    )
