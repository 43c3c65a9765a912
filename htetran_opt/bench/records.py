"""What the bench's tasks hand back: typed records, so the driver never reads ad-hoc keys.

A task never raises (any executor can run it); a failure comes back as a record whose
``error`` says why. The CSV row itself stays a mapping of :data:`~.runner.COLUMNS` (its
columns are data: the same names go to pareto.csv and the Markdown tables).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Instance:
    """A shared instance: the tiling of a map × seed (every solver of that seed tours it), or
    the problem of a TSPLIB file and its proven optimum (``reference``: value, source)."""

    tiling: Any = None  # htetran_opt.tiling.Tiling for maps
    problem: Any = None  # solvers.Problem for TSPLIB files
    reference: tuple[float, str] | None = None
    hash: str | None = None  # the tiling_id column (a TSPLIB file's path)
    tiling_time_s: float | None = None
    tiling_capped: bool | None = None
    error: str | None = None  # why the instance could not be built

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Bound:
    """A lower bound per region problem of an instance (``solvers.bounds.lower_bound``)."""

    regions: dict[int, float] = field(default_factory=dict)
    method: str = "none"
    time_s: float | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class RunOutcome:
    """One run: its CSV ``row`` (status ok or failed with its error), the plan picture when
    asked for, the solver's own proven bound per region (for the gap) and, for a failed run,
    the traceback's tail."""

    row: dict[str, Any]
    png: bytes | None = None
    solver_bounds: dict[int, float | None] = field(default_factory=dict)
    traceback: str | None = None
