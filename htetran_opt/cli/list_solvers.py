"""``htetran-opt solvers``: the registered solvers and whether they can run here.

``--json`` prints one JSON list, one object per solver: its name, whether it runs here (and
what is missing), what it needs and promises, and its options (kind, default, doc)."""

from __future__ import annotations

import json

import solvers
from htetran_opt.cli.options import add_command


def add_parser(sub) -> None:
    p = add_command(sub, "solvers", "list the registered solvers and whether they run here",
                    "List the registered solvers (in preference order), whether they run here, "
                    "and licence notes.")
    p.add_argument("--json", action="store_true",
                   help="print the registry as JSON (with every solver's options) on stdout")


def solver_record(a: solvers.Availability) -> dict:
    """One solver of the registry as JSON data."""
    s = a.spec
    return {
        "name": s.name, "available": a.available, "missing": a.missing,
        "description": s.description, "scaling": s.scaling, "needs_coords": s.needs_coords,
        "requires": s.requires, "extra": s.extra, "is_exact": s.is_exact,
        "can_construct": s.can_construct, "can_improve": s.can_improve,
        "accepts_sparse": s.accepts_sparse, "default_time_limit": s.default_time_limit,
        "licence": s.licence,
        "options": [{"name": o.name, "kind": o.kind, "accepts": o.describe(),
                     "default": _json_value(o.default), "doc": o.doc} for o in s.options],
    }


def _json_value(value):
    value = solvers.jsonable(value)
    try:
        json.dumps(value)
    except TypeError:
        return repr(value)
    return value


def run(args) -> int:
    found = solvers.available()
    if getattr(args, "json", False):
        print(json.dumps([solver_record(a) for a in found]))
        return 0
    for a in found:
        note = "" if a.available else f" (missing: {a.missing})"
        print(f"{a.name:12s} {'yes' if a.available else 'no '}  {a.spec.description}{note}")
    notes = [(a.name, a.spec.licence) for a in found if a.spec.licence]
    if notes:  # back-ends under another licence than the project's (MIT) say so
        print()
        for name, licence in notes:
            print(f"licence of {name}: {licence}")
    return 0
