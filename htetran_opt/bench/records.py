"""What the bench's tasks hand back and what it writes: typed records, so the driver never reads
ad-hoc keys.

A task never raises (any executor can run it); a failure comes back as a record whose
``error`` says why. A run's CSV row is a :class:`BenchRow` (one field per column of
pareto.csv, :data:`COLUMNS`; ``as_row()`` gives the mapping a file writer needs and
``from_csv`` reads one back), and :class:`Summary` is one solver's aggregate over the seeds
(pareto.md's tables).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, get_args, get_type_hints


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

    row: BenchRow
    png: bytes | None = None
    solver_bounds: dict[int, float | None] = field(default_factory=dict)
    traceback: str | None = None


@dataclass(frozen=True)
class BenchRow:
    """One run of a suite, a row of pareto.csv (the README, "Benchmarks", says what each column
    means). Fields are None where a run has no value (a failed run, a TSPLIB file's map
    settings); values keep the types the run produced, so the CSV text is the same."""

    run: int | None = None
    suite: str | None = None
    map: str | None = None
    map_source: str | None = None
    seed: int | None = None
    solver: str | None = None
    objective: str | None = None
    label: str | None = None
    options: str | None = None  # JSON
    effective_options: str | None = None  # JSON
    time_limit_s: float | None = None
    profile: str | None = None
    tiling: str | None = None
    tiling_time_limit_s: float | None = None
    tiling_seed: int | None = None
    travel: str | None = None
    closed: bool | None = None
    robot: str | None = None
    motion: str | None = None
    status: str | None = None  # "ok" or "failed"
    error: str | None = None
    n: int | None = None
    regions: int | None = None
    uncovered_share: float | None = None
    tiling_id: str | None = None
    cost: float | None = None
    cost_translation: float | None = None
    cost_transformation: float | None = None
    cost_orientation: float | None = None
    energy_J: float | None = None
    energy_translation_J: float | None = None
    energy_transformation_J: float | None = None
    energy_orientation_J: float | None = None
    time_s: float | None = None
    motion_energy_J: float | None = None
    idle_J: float | None = None
    path_length_m: float | None = None
    compute_time_s: float | None = None
    tiling_time_s: float | None = None
    tiling_capped: bool | None = None
    motion_time_s: float | None = None
    solver_status: str | None = None
    tour_cost: float | None = None
    lower_bound: float | None = None
    bound_source: str | None = None
    gap: float | None = None
    pareto: bool | None = None
    pareto_et: bool | None = None
    pareto_objectives: str | None = None
    plan_png: str | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def name(self) -> str:
        """How tables and plots name the run: its label, else its solver."""
        return self.label or self.solver

    def as_row(self) -> dict[str, Any]:
        """The columns in order, as a mapping (what a CSV writer takes)."""
        return {k: getattr(self, k) for k in COLUMNS}

    @classmethod
    def from_csv(cls, cells: Mapping[str, str], where: str = "pareto.csv") -> BenchRow:
        """A row read back from pareto.csv's text cells (empty: None); unknown columns are
        refused with a line naming ``where`` and the column."""
        unknown = [k for k in cells if k not in _KIND]
        if unknown:
            raise ValueError(f"{where}: unknown column {unknown[0]!r}")
        values = {}
        for key, text in cells.items():
            kind = _KIND[key]
            try:
                values[key] = None if text in (None, "") else (
                    _BOOL_CELLS[text] if kind is bool else kind(text))
            except (KeyError, ValueError):
                raise ValueError(f"{where}: column {key}: expected {kind.__name__}, "
                                 f"got {text!r}") from None
        return cls(**values)


#: pareto.csv's columns, in order (the fields of :class:`BenchRow`).
COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(BenchRow))

#: The type of each column's values (its annotation without the None).
_KIND: dict[str, type] = {name: next(t for t in get_args(hint) if t is not type(None))
                          for name, hint in get_type_hints(BenchRow).items()}
_BOOL_CELLS = {"true": True, "false": False}


@dataclass(frozen=True)
class Summary:
    """One solver (its label) on one map of a suite, over the seeds: ``runs`` and ``ok``
    counts, ``pareto`` / ``pareto_et`` (seeds where the run was Pareto-optimal), ``n`` (tiles
    of the first successful run), the bound sources joined by commas, the errors of failed
    runs, and per aggregated column its (mean, sample sd) over the successful runs, or None."""

    suite: str | None
    map: str
    solver: str
    runs: int
    ok: int
    pareto: int
    pareto_et: int
    errors: tuple[str, ...]
    n: int | None
    bound_source: str
    stats: Mapping[str, tuple[float, float] | None] = field(default_factory=dict)

    def mean_sd(self, column: str) -> tuple[float, float] | None:
        return self.stats.get(column)


def number(value: Any) -> float | None:
    """A finite float of a cell or value (None for empty, text or non-finite)."""
    if value is None or value == "":
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None
