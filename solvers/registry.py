"""The solver registry: every solver described as data, imported only when used.

``SPECS`` maps a name to its :class:`~solvers.spec.SolverSpec`; insertion order is the listing
order. The built-in solvers are declared in :mod:`solvers.catalogue` and registered here on
import. A spec names a lazy ``"module:function"`` entry point; the function is called as
``fn(problem, *, init, time_limit, rng, **options)`` and returns an ``Outcome`` (see
``solvers.result``). ``init`` is the previous stage's order in a chain (None for the first
stage). ``Option``, ``SolverSpec`` and ``Availability`` are re-exported from
:mod:`solvers.spec`.
"""

from __future__ import annotations

import difflib

from .catalogue import BUILTIN
from .errors import UnknownSolverError
from .spec import Availability, Option, SolverSpec

__all__ = [
    "SPECS",
    "Availability",
    "Option",
    "SolverSpec",
    "available",
    "get_spec",
    "known_names",
    "register",
    "sparse_names",
]

SPECS: dict[str, SolverSpec] = {}


def register(spec: SolverSpec) -> SolverSpec:
    """Add a spec (names are unique)."""
    if spec.name in SPECS:
        raise ValueError(f"solver '{spec.name}' is already registered")
    SPECS[spec.name] = spec
    return spec


for _spec in BUILTIN:
    register(_spec)


def known_names() -> list[str]:
    return list(SPECS)


def get_spec(name: str) -> SolverSpec:
    """The spec of one solver name (not a chain); unknown names list the known ones."""
    spec = SPECS.get(name)
    if spec is None:
        close = difflib.get_close_matches(name, list(SPECS), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise UnknownSolverError(
            f"unknown solver '{name}'{hint}; known solvers: {', '.join(SPECS)}"
        )
    return spec


def sparse_names() -> list[str]:
    """The solvers that accept a ``SparseProblem``, in registry order."""
    return [s.name for s in SPECS.values() if s.accepts_sparse]


def available() -> list[Availability]:
    """Every registered solver, in registry order, with whether it can run here."""
    out = []
    for spec in SPECS.values():
        ok = spec.installed
        missing = None
        if not ok:
            missing = f"htetran-opt[{spec.extra}]" if spec.extra else spec.requires
        out.append(Availability(spec, ok, missing))
    return out
