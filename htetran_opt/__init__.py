"""htetran-opt: complete floor-coverage planning for the hTetran tiling robot.

The public API: read a map, tile it, price moves, order the tiles, plan a trajectory.

>>> import htetran_opt as ht
>>> robot = ht.load_robot()
>>> ws = ht.load_map("scenario1", robot.cell_size_m)
>>> p = ht.plan(ws, robot, solver="nearest+oropt")
>>> len(p.order)
56
"""

__version__ = "0.1.0"

from htetran_opt.errors import HtetranError, MapError, PlanFileError, RobotConfigError, TilingError
from htetran_opt.maps.builtin import DEFAULT_MAPS, load_map
from htetran_opt.maps.workspace import Workspace, from_array, from_text
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.lattice import MORPHOLOGIES, Placement
from htetran_opt.model.robot import Robot, load_robot
from htetran_opt.planning.pipeline import Plan, plan
from htetran_opt.tiling import Tiling, check_tiling, tile
from htetran_opt.tiling.waypoints import Tiles, tiles_from_tiling

__all__ = [
    "DEFAULT_MAPS", "EnergyModel", "HtetranError", "MORPHOLOGIES", "MapError", "Placement",
    "Plan", "PlanFileError", "Robot", "RobotConfigError", "Tiles", "Tiling", "TilingError",
    "Workspace", "check_tiling", "from_array", "from_text", "load_map", "load_robot", "plan",
    "tile", "tiles_from_tiling",
]
