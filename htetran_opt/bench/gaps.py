"""What a gap is measured against: the proven optimum of a TSPLIB file (an OPTIMA.txt-like
file or a ``*.opt.tour`` beside it), else per region the best of the solver's own bound and
the instance's bound from :mod:`solvers.bounds`."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from htetran_opt.bench.records import BenchRow, Bound
from solvers.tsplib import read_tour


def read_optima_file(path: Path) -> dict[str, float]:
    """``name ... value`` lines (comments after ``#``): the last number on a line is the
    optimum of the instance named by its first token (OPTIMA.txt, ``name : value``, ...)."""
    out = {}
    for line in path.read_text(errors="replace").splitlines():
        line = line.split("#", 1)[0].replace(":", " ").strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2:
            continue
        for tok in reversed(tokens[1:]):
            try:
                value = float(tok)
            except ValueError:
                continue
            if math.isfinite(value):
                out[tokens[0]] = value
            break
    return out


_OPTIMA_NAMES = ("OPTIMA.txt", "optima.txt", "solutions", "solutions.txt", "bestSolutions.txt")


def tsplib_reference(path: Path, problem) -> tuple[float, str] | None:
    """The proven optimum of a TSPLIB file: from an OPTIMA.txt-like file in its folder, else
    the cost of ``<name>.opt.tour`` beside it; None when neither exists."""
    for fname in _OPTIMA_NAMES:
        f = path.parent / fname
        if f.is_file():
            table = read_optima_file(f)
            if path.stem in table:
                return table[path.stem], f"optimum ({fname})"
    tour = path.with_name(path.stem + ".opt.tour")
    if tour.is_file():
        order = read_tour(tour)
        return float(problem.cost_of(problem.check_order(order))), f"optimum ({tour.name})"
    return None


def fill_gap(row: BenchRow, solver_lb: dict, map_bound: Bound | None,
             reference) -> BenchRow:
    """``row`` with ``lower_bound``, ``bound_source`` and ``gap`` set (when it is ok).

    TSPLIB with a known optimum: gap to it. Otherwise per region the larger of the solver's
    own proven bound and the instance's bound from ``solvers.bounds``; ``bound_source`` says
    which gave the total (``solver``, the bound method such as ``lp``, or both joined by
    ``+`` when regions differ).
    """
    if not row.ok:
        return row
    if reference is not None:
        lb, source = reference
    else:
        mb = map_bound.regions if map_bound is not None and map_bound.ok else None
        method = map_bound.method if map_bound is not None else "bound"
        total, sources = 0.0, set()
        for region, slb in solver_lb.items():
            cands = []
            if slb is not None:
                cands.append((float(slb), "solver"))
            if mb is not None and region in mb:
                cands.append((float(mb[region]), method))
            if not cands:
                total = None
                break
            value, src = max(cands, key=lambda t: t[0])
            total += value
            if value > 0 or len(solver_lb) == 1:
                sources.add(src)
        if total is None:
            return replace(row, lower_bound=None, bound_source=None, gap=None)
        lb, source = total, "+".join(sorted(sources)) or "solver"
    cost = row.tour_cost
    gap = max(0.0, (cost - lb) / lb) if lb and lb > 0 else (0.0 if cost <= 0 else None)
    return replace(row, lower_bound=lb, bound_source=source, gap=gap)
