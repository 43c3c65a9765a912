"""htetran-opt: complete floor-coverage planning for the hTetran tiling robot.

The public API: read a map, tile it, price moves, order the tiles, plan a trajectory.

>>> import htetran_opt as ht
>>> p = ht.plan("scenario1", solver="nearest+oropt")   # default robot, default parameters
>>> sorted(p.order) == list(range(len(p.tiles)))     # every tile once
True
>>> robot = ht.load_robot()
>>> ws = ht.load_map("scenario1", robot.cell_size_m)
>>> ht.plan(ws, robot, ht.PlanParams(tiling="cpsat")).params.tiling
'cpsat'
"""

__version__ = "0.1.0"

import importlib
from typing import TYPE_CHECKING

#: Each public name and the module that defines it. The names are imported on first use
#: (PEP 562), so ``import htetran_opt`` itself imports nothing: the command line's start-up
#: puts its interrupt handlers in place before the library's imports (about half a second).
_EXPORTS = {
    "plan": "api", "save": "api", "timed": "api", "workspace": "api",
    "HtetranError": "errors", "MapError": "errors", "PlanFileError": "errors",
    "RobotConfigError": "errors", "TilingError": "errors",
    "DEFAULT_MAPS": "maps.builtin", "load_map": "maps.builtin",
    "from_occupancy": "maps.occupancy",
    "Workspace": "maps.workspace", "from_array": "maps.workspace", "from_text": "maps.workspace",
    "CostBreakdown": "model.energy", "EnergyModel": "model.energy",
    "MORPHOLOGIES": "model.lattice", "Placement": "model.lattice",
    "Robot": "model.robot", "load_robot": "model.robot",
    "ParamsError": "planning.params", "PlanParams": "planning.params",
    "Plan": "planning.pipeline",
    "Tiling": "tiling", "check_tiling": "tiling", "tile": "tiling",
    "Tiles": "tiling.waypoints", "tiles_from_tiling": "tiling.waypoints",
}

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from htetran_opt.api import plan, save, timed, workspace
    from htetran_opt.errors import (
        HtetranError,
        MapError,
        PlanFileError,
        RobotConfigError,
        TilingError,
    )
    from htetran_opt.maps.builtin import DEFAULT_MAPS, load_map
    from htetran_opt.maps.occupancy import from_occupancy
    from htetran_opt.maps.workspace import Workspace, from_array, from_text
    from htetran_opt.model.energy import CostBreakdown, EnergyModel
    from htetran_opt.model.lattice import MORPHOLOGIES, Placement
    from htetran_opt.model.robot import Robot, load_robot
    from htetran_opt.planning.params import ParamsError, PlanParams
    from htetran_opt.planning.pipeline import Plan
    from htetran_opt.tiling import Tiling, check_tiling, tile
    from htetran_opt.tiling.waypoints import Tiles, tiles_from_tiling

__all__ = [
    "CostBreakdown", "DEFAULT_MAPS", "EnergyModel", "HtetranError", "MORPHOLOGIES", "MapError",
    "ParamsError", "Placement", "Plan", "PlanFileError", "PlanParams", "Robot",
    "RobotConfigError", "Tiles", "Tiling", "TilingError", "Workspace", "check_tiling",
    "from_array", "from_occupancy", "from_text", "load_map", "load_robot", "plan",
    "save", "tile", "tiles_from_tiling", "timed", "workspace",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value  # later look-ups find it directly
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
