"""An independent checker: a tiling is valid only if every claim it makes is true.

It rebuilds each tile from its (morphology, rotation, offset) with ``lattice.Placement``
rather than the vectorised placement table the tilers use.
"""

from __future__ import annotations

import numpy as np

from htetran_opt.errors import TilingError
from htetran_opt.model.lattice import MORPHOLOGIES, Placement
from htetran_opt.tiling.model import Tiling


def check_tiling(tiling: Tiling) -> None:
    """Raise TilingError naming the first tile or wedge that breaks a rule."""
    ws = tiling.workspace
    ny, nx, _ = ws.free.shape
    seen = np.zeros(ws.free.size, dtype=bool)
    for i in range(len(tiling)):
        m, r = int(tiling.morph[i]), int(tiling.rot[i])
        if not (0 <= m < len(MORPHOLOGIES) and 0 <= r < 4):
            raise TilingError(f"tile {i}: morphology {m} / rotation {r} is not a robot placement")
        place = Placement(MORPHOLOGIES[m], r, tuple(int(v) for v in tiling.offset[i]))
        for b, (cx, cy, d) in enumerate(place.blocks):
            if not (0 <= cx < nx and 0 <= cy < ny):
                raise TilingError(f"tile {i}: block B{b + 1} at cell ({cx}, {cy}) is off the map")
            if not ws.free[cy, cx, d]:
                raise TilingError(
                    f"tile {i}: block B{b + 1} lies on blocked wedge ({cx}, {cy}, {d})")
            wid = (cy * nx + cx) * 4 + d
            if int(tiling.wedges[i, b]) != wid:
                raise TilingError(f"tile {i}: block B{b + 1} is not where its placement puts it")
            if seen[wid]:
                raise TilingError(
                    f"tile {i}: block B{b + 1} overlaps another tile at ({cx}, {cy}, {d})")
            seen[wid] = True
    free = ws.free.ravel()
    uncovered = np.flatnonzero(free & ~seen)
    if not np.array_equal(np.sort(np.asarray(tiling.uncovered)), uncovered):
        raise TilingError(
            f"reported {len(tiling.uncovered)} uncovered wedges, "
            f"the checker counts {len(uncovered)}"
        )
