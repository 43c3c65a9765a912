"""What a solver is, as checked data: :class:`Option` (one declared option: kind, range or
choices, default, doc), :class:`SolverSpec` (entry points, needs, promises, options) and
:class:`Availability` (whether a registered solver can run here).

The built-in specs are in :mod:`solvers.catalogue`; :mod:`solvers.registry` holds them by name.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import MissingDependencyError, OptionError

_KINDS = ("int", "float", "bool", "choice", "str", "path")


@dataclass(frozen=True)
class Option:
    """One option a solver declares, as checked data.

    name, default, doc: the key, its default and a one-line meaning.
    kind: "int" (an integer, not a bool), "float" (a finite real number), "bool", "choice"
        (one of ``choices``), "str" or "path" (a string or ``os.PathLike``).
    low, high: inclusive bounds of an int or float (None: unbounded); ``low_open``: the
        lower bound itself is excluded (``low=0, low_open=True`` means > 0).
    none_ok: None is accepted too (it means what ``doc`` says).
    """

    name: str
    default: Any
    doc: str
    kind: str = "str"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[Any, ...] = ()
    none_ok: bool = False

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"option '{self.name}': kind must be one of {_KINDS}")
        if self.kind == "choice" and not self.choices:
            raise ValueError(f"option '{self.name}': a choice needs choices")
        if self.default is not None or not self.none_ok:
            self.check(self.default, "default")

    def describe(self) -> str:
        """What the option accepts, in words (``"an integer >= 1 or None"``)."""
        if self.kind == "choice":
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        else:
            text = {"int": "an integer", "float": "a number", "bool": "True or False",
                    "str": "a string", "path": "a file path"}[self.kind]
            if self.low is not None and self.high is not None and not self.low_open:
                text += f" in [{self.low:g}, {self.high:g}]"
            else:
                if self.low is not None:
                    text += f" {'>' if self.low_open else '>='} {self.low:g}"
                if self.high is not None:
                    text += f"{' and' if self.low is not None else ''} <= {self.high:g}"
        return text + (" or None" if self.none_ok else "")

    def check(self, value: Any, where: str = "") -> Any:
        """``value`` normalised (numpy scalars to Python ones), or an ``OptionError``."""
        if value is None and self.none_ok:
            return None
        ok = True
        out = value
        if self.kind == "int":
            ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
            out = int(value) if ok else value
        elif self.kind == "float":
            ok = (isinstance(value, (int, float, np.integer, np.floating))
                  and not isinstance(value, (bool, np.bool_)) and math.isfinite(value))
            out = float(value) if ok else value
        elif self.kind == "bool":
            ok = isinstance(value, (bool, np.bool_))
            out = bool(value) if ok else value
        elif self.kind == "choice":
            ok = any(type(value) is type(c) and value == c for c in self.choices)
        elif self.kind == "str":
            ok = isinstance(value, str)
        elif self.kind == "path":
            ok = isinstance(value, (str, os.PathLike))
        if ok and self.kind in ("int", "float"):
            if self.low is not None:
                ok = out > self.low if self.low_open else out >= self.low
            if ok and self.high is not None:
                ok = out <= self.high
        if not ok:
            at = f" ({where})" if where else ""
            raise OptionError(f"{self.name}{at}: expected {self.describe()}, got {value!r}")
        return out


@dataclass(frozen=True)
class SolverSpec:
    """What a solver is, needs and promises.

    name: the registry key.
    entry_point: ``"module:function"``, imported on first use.
    description: one line.
    scaling: how far it goes in practice (measured on this kind of 2-core machine).
    needs_coords: needs ``Problem.features`` (x, y columns).
    requires: the importable module it needs beyond the base install, or None.
    extra: the pip extra that installs ``requires`` (``pip install htetran-opt[extra]``).
    is_exact: proves optimality (reports OPTIMAL and a lower bound when it finishes).
    can_construct: may be the first stage of a chain (builds an order from nothing).
    can_improve: may be a later stage (starts from the previous stage's order).
    options: the options it declares, with defaults.
    default_time_limit: seconds used when ``solve`` gets ``time_limit=None`` (None: no limit).
    licence: a note when the back-end's licence is not the project's (MIT).
    sparse_entry_point: ``"module:function"`` run when ``solve`` is given a ``SparseProblem``
        (candidate lists + pair costs), or None when the solver needs a dense matrix.
    """

    name: str
    entry_point: str
    description: str
    scaling: str
    needs_coords: bool = False
    requires: str | None = None
    extra: str | None = None
    is_exact: bool = False
    can_construct: bool = True
    can_improve: bool = False
    options: tuple[Option, ...] = ()
    default_time_limit: float | None = None
    licence: str = ""
    sparse_entry_point: str | None = None

    @property
    def accepts_sparse(self) -> bool:
        """Whether this solver runs on a ``SparseProblem`` (see ``sparse_entry_point``)."""
        return self.sparse_entry_point is not None

    @property
    def defaults(self) -> dict[str, Any]:
        return {o.name: o.default for o in self.options}

    @property
    def installed(self) -> bool:
        """Whether ``requires`` can be imported here (checked without importing it)."""
        return self.requires is None or importlib.util.find_spec(self.requires) is not None

    def load(self, sparse: bool = False) -> Callable[..., Any]:
        """Import and return the solver function (raises when its package is missing);
        ``sparse``: the one for a ``SparseProblem`` (``sparse_entry_point``)."""
        if not self.installed:
            hint = f"pip install 'htetran-opt[{self.extra}]'" if self.extra else (
                f"install the '{self.requires}' package")
            raise MissingDependencyError(
                f"solver '{self.name}' needs the optional package '{self.requires}': {hint}"
            )
        entry = self.entry_point
        if sparse:
            if self.sparse_entry_point is None:
                raise ValueError(f"solver '{self.name}' has no sparse entry point")
            entry = self.sparse_entry_point
        module_name, func_name = entry.split(":")
        return getattr(importlib.import_module(module_name), func_name)


@dataclass(frozen=True)
class Availability:
    """A registered solver and whether it can run here (``missing`` says what to install)."""

    spec: SolverSpec
    available: bool
    missing: str | None = None

    @property
    def name(self) -> str:
        return self.spec.name
