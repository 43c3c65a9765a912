"""The planning pipeline: map -> tiling -> waypoints -> cost matrix -> tour, region by region.

Disconnected free regions cannot be joined by driving, so each region gets its own tour; the
plan's ``order`` is the concatenation of the region tours (largest region first) and its cost
is the sum of the region tours' costs.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

import solvers

from .energy import EnergyModel
from .robot import Robot
from .tiling import Tiling, tile
from .waypoints import Tiles, tiles_from_tiling
from .workspace import Workspace

log = logging.getLogger(__name__)

DEFAULT_SOLVER = "nearest+oropt"


@dataclass(frozen=True)
class RegionTour:
    region: int
    order: tuple[int, ...]  # global tile indices
    result: solvers.Result | None  # None for a single-tile region


@dataclass(frozen=True)
class Plan:
    workspace: Workspace
    robot: Robot
    tiling: Tiling
    tiles: Tiles
    profile: str
    solver: str
    closed: bool
    seed: int
    tours: tuple[RegionTour, ...]
    cost: dict
    timings_s: dict = field(default_factory=dict)

    @property
    def order(self) -> tuple[int, ...]:
        return tuple(i for t in self.tours for i in t.order)


def region_problem(tiles: Tiles, index: np.ndarray, model: EnergyModel, closed: bool,
                   name: str) -> solvers.Problem:
    sub = tiles.take(index)
    return solvers.Problem(model.matrix(sub), closed=closed, features=sub.features(), name=name)


def plan(ws: Workspace, robot: Robot, *, solver: str = DEFAULT_SOLVER, profile: str = "paper",
         tiling_method: str = "auto", seed: int = 0, time_limit: float | None = None,
         tiling_time_limit: float = 5.0, closed: bool = True, progress=None) -> Plan:
    """Plan complete coverage of ``ws``. ``progress(step: str)`` is called before each stage."""
    step = progress or (lambda s: None)
    timings = {}
    t0 = time.perf_counter()
    step("tiling")
    tiling = tile(ws, tiling_method, time_limit=tiling_time_limit, seed=seed)
    timings["tiling"] = time.perf_counter() - t0
    tiles = tiles_from_tiling(tiling)
    model = EnergyModel.build(robot, profile)
    # validate the solver name and options before any long work
    solvers.api.parse_chain(solver)
    tours = []
    regions = np.unique(tiling.region)
    sizes = {int(r): int((tiling.region == r).sum()) for r in regions}
    for r in sorted(sizes, key=lambda r: (-sizes[r], r)):
        index = np.flatnonzero(tiling.region == r)
        if len(index) == 1:
            tours.append(RegionTour(r, (int(index[0]),), None))
            continue
        step(f"costs region {r} ({len(index)} tiles)")
        t1 = time.perf_counter()
        problem = region_problem(tiles, index, model, closed, f"{ws.name}/region{r}")
        timings["costs"] = timings.get("costs", 0.0) + time.perf_counter() - t1
        step(f"tour region {r} with {solver}")
        t1 = time.perf_counter()
        result = solvers.solve(problem, solver, seed=seed, time_limit=time_limit)
        timings["tour"] = timings.get("tour", 0.0) + time.perf_counter() - t1
        tours.append(RegionTour(r, tuple(int(index[i]) for i in result.order), result))
    cost = {t: 0.0 for t in ("translation", "transformation", "orientation", "total")}
    for tour in tours:
        for key, value in model.breakdown(tiles.take(list(tour.order)),
                                          np.arange(len(tour.order)), closed).items():
            cost[key] += value
    timings["total"] = time.perf_counter() - t0
    return Plan(ws, robot, tiling, tiles, profile, solver, closed, seed, tuple(tours), cost,
                timings)
