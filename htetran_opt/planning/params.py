"""Plan parameters: every choice a plan makes, in one frozen value checked once.

:class:`PlanParams` is what :func:`htetran_opt.planning.pipeline.plan` takes; the CLI builds it
from its flags, the benchmark suites from TOML (:meth:`PlanParams.from_mapping`), Python callers
directly. The allowed values of each choice are declared here, once (or imported here from the
layer that owns them), and the CLI, the bench and the pipeline import them from this module:

>>> from htetran_opt.planning.params import PlanParams
>>> PlanParams(solver="aco", tiling="cpsat").tiling
'cpsat'
>>> PlanParams.from_mapping({}) == PlanParams()
True
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path
from typing import Any

import solvers
from htetran_opt.errors import HtetranError
from htetran_opt.limits import MAX_TIME_LIMIT_S, MIN_PACE, MIN_SPEED, is_pace
from htetran_opt.model.morphology import PROFILES
from htetran_opt.tiling import METHODS as TILING_METHODS
from trajectories import FORMATS as EXPORT_FORMATS
from trajectories import MODES as MOTION_MODES

__all__ = ["DEFAULT_SOLVER", "EXPORT_FORMATS", "MOTION_MODES", "OBJECTIVES", "PROFILES",
           "ParamsError", "PlanParams", "TILING_METHODS", "TRAVEL_MODES", "check_objective",
           "check_solver", "did_you_mean"]

DEFAULT_SOLVER = "auto"  # the declared portfolio of solvers.auto (ils, exact or a bound)
#: How moves between tiles are priced and driven (``htetran_opt.planning.travel``).
TRAVEL_MODES = ("geodesic", "straight")
#: What the tour minimises (``htetran_opt.planning.objectives``): ``cost-weight`` is the
#: paper's energy model (kg·m), ``time`` the trajectory time [s], ``energy`` the motion energy
#: [J, idle excluded], ``weighted:W`` W x time + (1 - W) x energy in one-cell-move units.
OBJECTIVES = ("cost-weight", "time", "energy", "weighted:W")


class ParamsError(HtetranError):
    """A plan parameter with a wrong type or value; ``field`` names it, ``reason`` says why."""

    def __init__(self, field_name: str, reason: str, where: str = ""):
        self.field, self.reason, self.where = field_name, reason, where
        prefix = f"{where}: " if where else "plan parameter "
        super().__init__(f"{prefix}{field_name}: {reason}")


def did_you_mean(name: str, known) -> str:
    """`` (did you mean 'x'?)`` for the nearest known name, else an empty string."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _choice(name: str, value, allowed) -> str:
    if not isinstance(value, str) or value not in allowed:
        hint = did_you_mean(value, allowed) if isinstance(value, str) else ""
        raise ParamsError(name, f"expected one of {', '.join(allowed)}, got {value!r}{hint}")
    return value


def check_objective(value) -> str:
    """An objective name from :data:`OBJECTIVES`; ``weighted:W`` needs W in [0, 1] and comes
    back normalised (``weighted:0.250`` -> ``weighted:0.25``)."""
    if isinstance(value, str) and value.startswith("weighted"):
        _, sep, w = value.partition(":")
        try:
            weight = float(w) if sep else math.nan
        except ValueError:
            weight = math.nan
        if not (math.isfinite(weight) and 0.0 <= weight <= 1.0):
            raise ParamsError("objective", f"weighted:W needs a weight W in [0, 1] (the share "
                              f"of time), got {value!r}")
        return f"weighted:{weight:g}"
    if not isinstance(value, str) or value not in OBJECTIVES[:-1]:
        hint = did_you_mean(value, OBJECTIVES) if isinstance(value, str) else ""
        raise ParamsError("objective", f"expected one of {', '.join(OBJECTIVES)}, got "
                          f"{value!r}{hint}")
    return value


def check_solver(name, options: Mapping[str, Any] | None = None) -> None:
    """The solver or chain ``name`` is registered and, when ``options`` are given, takes them
    (``solvers.check``); raises the solver package's error."""
    solvers.check(name, **dict(options or {}))


def _seconds(name: str, value, *, optional: bool) -> float | None:
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value > 0):
        what = "a positive number of seconds" + (" or none" if optional else "")
        raise ParamsError(name, f"expected {what}, got {value!r}")
    if value > MAX_TIME_LIMIT_S:
        raise ParamsError(name, f"{value:g} s is above the limit of {MAX_TIME_LIMIT_S:g} s")
    return float(value)


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise ParamsError(name, f"expected true or false, got {value!r}")
    return value


@dataclass(frozen=True)
class PlanParams:
    """The choices of one plan, validated on construction (:class:`ParamsError` names the
    field). Units: seconds for time limits; ``speed`` is a fraction of the time-optimal speed.
    """

    solver: str = DEFAULT_SOLVER  # a registered solver or chain, see ``htetran-opt solvers``
    options: tuple[tuple[str, Any], ...] = ()  # solver options (a mapping is accepted)
    objective: str = "cost-weight"  # what the tour minimises, see OBJECTIVES
    profile: str = "paper"  # energy profile, see PROFILES
    tiling: str = "auto"  # tiling method, see TILING_METHODS
    time_limit: float | None = None  # per solver stage [s]; None: each solver's default
    tiling_time_limit: float = 5.0  # [s]
    seed: int = 0  # one seed for the tiler and the solver (>= 0)
    closed: bool = True  # a closed tour (back to the first tile) or an open path
    travel: str = "geodesic"  # see TRAVEL_MODES
    #: choose each tile's configuration together with the order; None: by the objective (on
    #: for time, energy and weighted:W on regions of at most 2,000 tiles with geodesic travel,
    #: off for cost-weight), the plan records what it did
    pose_choice: bool | None = None
    motion: str = "sequential"  # trajectory mode, see MOTION_MODES
    speed: float = 1.0  # in (0, 1]: 1 is time-optimal, less stretches every phase
    #: the drive's pace, a fraction of the planar limits (velocity x pace, acceleration x
    #: pace^2, jerk x pace^3); None: by the objective (full pace for cost-weight and time,
    #: the pace that minimises energy or weighted:W as driven), the plan records it
    pace: float | None = None

    def __post_init__(self):
        def set_(name, value):  # normalised values of a frozen instance
            object.__setattr__(self, name, value)

        if not isinstance(self.solver, str):
            raise ParamsError("solver", f"expected a solver name, got {self.solver!r}")
        try:
            check_solver(self.solver)
        except solvers.SolverError as exc:
            raise ParamsError("solver", str(exc)) from None
        opts = self.options
        if isinstance(opts, Mapping):
            opts = tuple(opts.items())
        if not isinstance(opts, tuple | list) or not all(
                isinstance(kv, tuple | list) and len(kv) == 2 and isinstance(kv[0], str)
                for kv in opts):
            raise ParamsError("options", f"expected a table of solver options, got {opts!r}")
        set_("options", tuple(sorted((str(k), v) for k, v in opts)))
        set_("objective", check_objective(self.objective))
        _choice("profile", self.profile, PROFILES)
        _choice("tiling", self.tiling, TILING_METHODS)
        _choice("travel", self.travel, TRAVEL_MODES)
        _choice("motion", self.motion, MOTION_MODES)
        set_("time_limit", _seconds("time_limit", self.time_limit, optional=True))
        set_("tiling_time_limit", _seconds("tiling_time_limit", self.tiling_time_limit,
                                           optional=False))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParamsError("seed", f"expected a non-negative integer, got {self.seed!r}")
        _flag("closed", self.closed)
        if self.pose_choice is not None:
            _flag("pose_choice", self.pose_choice)
        s = self.speed
        if isinstance(s, bool) or not isinstance(s, int | float) or not (
                math.isfinite(s) and MIN_SPEED <= s <= 1):
            raise ParamsError("speed", f"expected a number in [{MIN_SPEED:g}, 1], got {s!r}")
        set_("speed", float(s))
        if self.pace is not None:
            p = self.pace
            if not is_pace(p):
                raise ParamsError("pace", f"expected a number in [{MIN_PACE:g}, 1] or none, "
                                  f"got {p!r}")
            set_("pace", float(p))

    @property
    def solver_options(self) -> dict[str, Any]:
        """The solver options as a dict (for ``solvers.solve(..., **options)``)."""
        return dict(self.options)

    def check_solver_options(self) -> None:
        """The solver takes these options (``solvers.check``); the pipeline calls this before
        any long work."""
        check_solver(self.solver, self.solver_options)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain values (``options`` as a dict); ``from_mapping`` reads it back."""
        out = asdict(self)
        out["options"] = self.solver_options
        return out

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The field names, which are also the mapping (TOML) keys."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        return {f.name: (f.default if f.default is not MISSING else f.default_factory())
                for f in fields(cls)}

    @classmethod
    def from_mapping(cls, doc: Mapping[str, Any], where: str = "<parameters>"):
        """Parameters from a mapping (a TOML table): the keys are the field names, missing keys
        keep their defaults, unknown keys are refused with the nearest known one;
        ``time_limit = "none"`` means no limit, ``pace = "auto"`` the objective's pace. Errors say
        ``where`` and the key."""
        if not isinstance(doc, Mapping):
            raise ParamsError("parameters", f"expected a table, got {type(doc).__name__}",
                              where)
        known = cls.keys()
        for key in doc:
            if key not in known:
                raise ParamsError(str(key), f"unknown key{did_you_mean(key, known)}; expected "
                                  f"one of {', '.join(known)}", where)
        values = dict(doc)
        if values.get("time_limit") == "none":
            values["time_limit"] = None
        if values.get("pace") == "auto":
            values["pace"] = None
        if isinstance(values.get("options"), Mapping):
            values["options"] = dict(values["options"])
        try:
            return cls(**values)
        except ParamsError as exc:
            raise ParamsError(exc.field, exc.reason, where) from None

    @classmethod
    def from_file(cls, path: str | Path):
        """Parameters from a TOML file (see :meth:`from_mapping`)."""
        path = Path(path)
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as exc:
            raise HtetranError(f"{path}: cannot read parameters ({exc})") from None
        except tomllib.TOMLDecodeError as exc:
            raise HtetranError(f"{path}: not valid TOML ({exc})") from None
        return cls.from_mapping(doc, str(path))
