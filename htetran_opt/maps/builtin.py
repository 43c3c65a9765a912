"""Finding a workspace: the built-in maps by name, or a file by its extension."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from htetran_opt.errors import MapError
from htetran_opt.limits import MAX_GRID_CELLS, check_size
from htetran_opt.maps.ros import read_ros_map
from htetran_opt.maps.workspace import Workspace, from_array, from_text

#: Built-in maps (package data): rooms in the manner of the paper's two simulation scenarios
#: (Fig. 9a, 9b), drawn on the wedge lattice so that every exact tiling of them needs all five
#: shapes (tests/test_tiling.py proves it with CP-SAT). Their layouts are ours: the paper
#: prints no map. ``testbed`` is the scenario-1 room: the paper's real testbed is that room
#: (Fig. 8 is "similar to Fig. 9", it cites tiles 34 and 39 of Fig. 9a for the testbed, and
#: Tables 3 and 4 print the same cost weights).
DEFAULT_MAPS = {
    "scenario1": "Fig. 9a-like room: a pillar, cut corners, diagonal wall notches; 56 tiles",
    "scenario2": "Fig. 9b-like room: pillars with diagonal notches; 46 tiles",
    "testbed": "the paper's real testbed: the scenario1 room (56 tiles)",
}
#: Built-in names that are another built-in map under a second name.
ALIASES = {"testbed": "scenario1"}
DEFAULT_MAP = "scenario1"


def load_map(spec: str | Path | None, cell_size_m: float, lattice="auto") -> Workspace:
    """``None`` or a built-in name, a ``.txt`` text map, a ROS ``.yaml`` map or a ``.npy`` array.

    ``lattice`` places the lattice on a ROS map (``auto``: the placement that keeps the most
    floor; ``origin``; ``X,Y,YAW``, see :func:`htetran_opt.maps.ros.read_ros_map`); text and
    array maps are drawn on the lattice already, so only ``auto`` or ``origin`` fit them."""
    if spec is None:
        spec = DEFAULT_MAP
    if isinstance(spec, str) and spec in DEFAULT_MAPS:
        _lattice_fixed(lattice, spec)
        stem = ALIASES.get(spec, spec)
        text = resources.files("htetran_opt").joinpath(f"data/maps/{stem}.txt").read_text()
        return from_text(text, cell_size_m, where=spec, name=spec)
    path = Path(spec)
    if not path.exists():
        raise MapError(
            f"{path}: no such map file (built-in maps: {', '.join(DEFAULT_MAPS)})"
        )
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return read_ros_map(path, cell_size_m, lattice)
    _lattice_fixed(lattice, path)
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False, mmap_mode="r")  # the header first
            check_size(f"array of shape {arr.shape}", arr.size, 4 * MAX_GRID_CELLS,
                       where=str(path), unit="values", error=MapError)
            arr = np.array(arr)
        except (OSError, ValueError) as exc:
            raise MapError(f"{path}: not a readable .npy array ({exc})") from None
        return from_array(arr, cell_size_m, name=path.stem)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"{path}: cannot read text map ({exc})") from None
    return from_text(text, cell_size_m, where=str(path), name=path.stem)


def _lattice_fixed(lattice, where) -> None:
    """Text, array and built-in maps are drawn on the lattice: no placement to choose."""
    from htetran_opt.maps.placement import parse_lattice

    if parse_lattice(lattice) not in ("auto", "origin"):
        raise MapError(f"{where}: --lattice X,Y,YAW applies to ROS maps only (this map is "
                       "drawn on the lattice already; use auto or origin)")
