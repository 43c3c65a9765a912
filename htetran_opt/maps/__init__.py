"""Maps: the workspace (free wedges of the lattice) and the readers that build it.

Owns :class:`~htetran_opt.maps.workspace.Workspace` and its text / array forms
(``workspace``), ROS ``map_server`` maps (``ros``), occupancy grids and
``nav_msgs/OccupancyGrid``-like messages (``occupancy``) and the built-in maps with the one entry
point :func:`load_map` (``builtin``); the lattice placement on image maps (``placement``: the
search and ``--lattice``; ``pixel_wedges``: the exact free wedges of one placement;
``wall_directions``: candidate yaws) and generated office floors (``floorplans``). May import
``htetran_opt.errors``, ``htetran_opt.limits`` and ``htetran_opt.model.lattice`` only.
"""

from htetran_opt.maps.builtin import DEFAULT_MAP, DEFAULT_MAPS, load_map

__all__ = ["DEFAULT_MAP", "DEFAULT_MAPS", "load_map"]
