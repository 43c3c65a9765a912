"""Integer scaling of float costs for back-ends that take integer arc costs.

Costs that are already integers no larger than ``max_int`` pass unchanged (scale 1, exact).
Otherwise every cost is multiplied by ``scale = max_int / max(cost)`` and rounded to the
nearest integer, so each arc is off by at most ``0.5 / scale`` in the original units and a
tour of m arcs by at most ``m * 0.5 / scale``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Scaled:
    ints: np.ndarray  # int64 matrix
    scale: float
    exact: bool

    def arc_error(self) -> float:
        """Largest rounding error of one arc, in original units."""
        return 0.0 if self.exact else 0.5 / self.scale

    def describe(self, m: int) -> str:
        if self.exact:
            return "integer costs used as given (no rounding)"
        return (f"costs scaled by {self.scale:.6g} and rounded to integers "
                f"(at most {m * self.arc_error():.3g} per tour)")


def scale_to_int(matrix: np.ndarray, max_int: float) -> Scaled:
    """Scale ``matrix`` (non-negative) to integers no larger than ``max_int``."""
    c = np.asarray(matrix, dtype=float)
    top = float(c.max()) if c.size else 0.0
    if top <= max_int and np.array_equal(c, np.rint(c)):
        return Scaled(c.astype(np.int64), 1.0, True)
    scale = max_int / top if top > 0 else 1.0
    return Scaled(np.rint(c * scale).astype(np.int64), scale, False)
