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

from htetran_opt.api import plan, save, timed, workspace
from htetran_opt.errors import HtetranError, MapError, PlanFileError, RobotConfigError, TilingError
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
