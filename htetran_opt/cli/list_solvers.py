"""``htetran-opt solvers``: the registered solvers and whether they can run here."""

from __future__ import annotations

import solvers


def add_parser(sub) -> None:
    sub.add_parser("solvers", help="list the registered solvers and whether they run here")


def run(args) -> int:
    for a in solvers.available():
        note = "" if a.available else f" (missing: {a.missing})"
        print(f"{a.name:12s} {'yes' if a.available else 'no '}  {a.spec.description}{note}")
    notes = [(a.name, a.spec.licence) for a in solvers.available() if a.spec.licence]
    if notes:  # back-ends under another licence than the project's (MIT) say so
        print()
        for name, licence in notes:
            print(f"licence of {name}: {licence}")
    return 0
