"""What every solver returns: one result type, whatever ran."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


class Status(StrEnum):
    """How a solve ended.

    OPTIMAL: the order is proven optimal (``lower_bound`` equals ``cost`` up to rounding).
    FEASIBLE: a complete order, the solver finished normally, no optimality proof.
    TIME_LIMIT: a complete order, the solver was stopped by its time limit.
    FAILED: the solver produced no usable order (``order`` is empty, ``cost`` is inf).
    """

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    TIME_LIMIT = "time_limit"
    FAILED = "failed"


@dataclass(frozen=True, eq=False)
class Outcome:
    """What one solver stage hands back to ``solve`` (internal; ``solve`` builds the Result).

    order: the node order in the original problem's indices (start first when fixed).
    lower_bound: a proven lower bound on the optimum of the same problem, or None.
    """

    order: tuple[int, ...]
    status: Status = Status.FEASIBLE
    lower_bound: float | None = None
    message: str = ""
    steps: tuple[dict[str, Any], ...] = ()


@dataclass(frozen=True, eq=False)
class Result:
    """The answer of ``solve``: the order, its cost recomputed from the matrix, and provenance.

    order: nodes in visiting order; starts at the fixed start when the problem has one.
    cost: the order's cost under the problem's matrix (closed or open as the problem).
    status: see ``Status``.
    lower_bound: a proven lower bound on the optimal cost, or None when the solver has none.
    wall_time_s: wall-clock seconds spent in ``solve``.
    solver: the solver name or chain as requested (e.g. ``"nearest+oropt"``).
    options: the effective options (defaults filled in), plus ``seed`` and ``time_limit``.
    message: free text from the solver (rounding error, time-limit notes, ...).
    steps: what ran, one dict per solver step in order: ``solver``, ``status``, ``cost``
        (None without a tour), ``lower_bound``, ``wall_time_s``, ``message`` (a chain has one
        step per stage; ``auto`` one per portfolio step, including those that failed).
    """

    order: tuple[int, ...]
    cost: float
    status: Status
    lower_bound: float | None = None
    wall_time_s: float = 0.0
    solver: str = ""
    options: dict[str, Any] = field(default_factory=dict)
    message: str = ""
    steps: tuple[dict[str, Any], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "order", tuple(int(v) for v in self.order))
        object.__setattr__(self, "cost", float(self.cost))
        object.__setattr__(self, "status", Status(self.status))
        if self.lower_bound is not None:
            object.__setattr__(self, "lower_bound", float(self.lower_bound))
        object.__setattr__(self, "options", dict(self.options))
        object.__setattr__(self, "steps", tuple(dict(s) for s in self.steps))

    @property
    def gap(self) -> float | None:
        """Relative gap ``(cost - lower_bound) / lower_bound``; None without a usable bound."""
        lb = self.lower_bound
        if lb is None or not math.isfinite(self.cost):
            return None
        if lb <= 0.0:
            return 0.0 if self.cost <= lb else None
        return max(0.0, (self.cost - lb) / lb)

    @property
    def is_optimal(self) -> bool:
        return self.status is Status.OPTIMAL

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (inf cost becomes None)."""
        return {
            "solver": self.solver,
            "status": self.status.value,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "order": list(self.order),
            "lower_bound": self.lower_bound,
            "gap": self.gap,
            "wall_time_s": self.wall_time_s,
            "options": {k: jsonable(v) for k, v in self.options.items()},
            "message": self.message,
            "steps": [jsonable(s) for s in self.steps],
        }


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data: numbers, strings, lists, dicts (str keys); a non-finite
    float becomes None; numpy scalars and arrays become numbers and lists; anything else its
    ``repr``."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    return repr(value)


_jsonable = jsonable  # the old private name, kept until every caller uses ``jsonable``
