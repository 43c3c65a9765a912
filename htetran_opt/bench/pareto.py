"""Pareto flags and aggregates over seeds.

A run is Pareto-optimal when no other successful run on the same instance (map and seed)
is at least as good in every objective and strictly better in one (all minimised). The
objectives are, in order of preference:

* maps with trajectory reports: motion energy [J] (trajectory energy without idle, which is
  idle power x time), trajectory time [s], compute time [s] (flag ``pareto``) and motion
  energy, time alone (``pareto_et``, free of wall-clock noise); rows without a motion energy
  use the trajectory energy;
* maps without them (motion unavailable): cost weight, compute time — said in
  ``pareto_objectives``;
* TSPLIB files: tour cost, compute time (``pareto_et``: cost alone, i.e. the best tours).
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import replace

from htetran_opt.bench.records import BenchRow, Summary, number


def pareto_mask(points: Sequence[Sequence[float]]) -> list[bool]:
    """For each point (all coordinates minimised), whether no other point dominates it."""
    pts = [tuple(float(v) for v in p) for p in points]
    out = []
    for i, p in enumerate(pts):
        dominated = False
        for j, q in enumerate(pts):
            if j != i and all(a <= b for a, b in zip(q, p, strict=True)) and any(
                    a < b for a, b in zip(q, p, strict=True)):
                dominated = True
                break
        out.append(not dominated)
    return out


def objectives(row: BenchRow) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(objectives of ``pareto``, objectives of ``pareto_et``) for a row."""
    if row.tiling is None:  # TSPLIB
        return ("cost", "compute_time_s"), ("cost",)
    if number(row.motion_energy_J) is not None and number(row.time_s) is not None:
        return (("motion_energy_J", "time_s", "compute_time_s"),
                ("motion_energy_J", "time_s"))
    if number(row.energy_J) is not None and number(row.time_s) is not None:
        return ("energy_J", "time_s", "compute_time_s"), ("energy_J", "time_s")
    return ("cost", "compute_time_s"), ("cost",)


def _flag(value) -> bool:
    return value is True or str(value).lower() == "true"


def flag_rows(rows: Sequence[BenchRow]) -> list[BenchRow]:
    """``rows`` with ``pareto``, ``pareto_et`` and ``pareto_objectives`` set; failed rows get
    False (and no objectives)."""
    flags: dict[int, dict] = {i: {"pareto": False, "pareto_et": False,
                                  "pareto_objectives": None} for i in range(len(rows))}
    groups: dict[tuple, list[int]] = {}
    for i, row in enumerate(rows):
        if row.ok:
            groups.setdefault((row.suite, row.map, row.seed), []).append(i)
    for members in groups.values():
        full, two = objectives(rows[members[0]])
        if any(objectives(rows[i])[0] != full for i in members):  # mixed: fall back for all
            full, two = ("cost", "compute_time_s"), ("cost",)
        for names, column in ((full, "pareto"), (two, "pareto_et")):
            usable = [i for i in members
                      if all(number(getattr(rows[i], k)) is not None for k in names)]
            mask = pareto_mask([[number(getattr(rows[i], k)) for k in names] for i in usable])
            for i, m in zip(usable, mask, strict=True):
                flags[i][column] = bool(m)
        for i in members:
            flags[i]["pareto_objectives"] = ",".join(full)
    return [replace(row, **flags[i]) for i, row in enumerate(rows)]


def mean_sd(values: Sequence[float]) -> tuple[float, float] | None:
    """Mean and sample standard deviation (0 for one value); None when empty."""
    vals = [v for v in (number(x) for x in values) if v is not None]
    if not vals:
        return None
    return statistics.fmean(vals), (statistics.stdev(vals) if len(vals) > 1 else 0.0)


def aggregate(rows: Sequence[BenchRow], keys: Sequence[str]) -> list[Summary]:
    """One :class:`~.records.Summary` per (suite, map, label: the solver and its objective) in
    first-seen order (``solver`` holds the label): per key its mean and sd over the successful
    seeds, ``ok``/``runs`` counts, ``pareto`` (seeds where the run was Pareto-optimal) and the
    errors of failed runs."""
    groups: dict[tuple, list[BenchRow]] = {}
    for row in rows:
        groups.setdefault((row.suite, row.map, row.name), []).append(row)
    out = []
    for (suite, map_name, label), members in groups.items():
        ok = [r for r in members if r.ok]
        out.append(Summary(
            suite=suite, map=map_name, solver=label, runs=len(members), ok=len(ok),
            pareto=sum(_flag(r.pareto) for r in ok),
            pareto_et=sum(_flag(r.pareto_et) for r in ok),
            errors=tuple(str(r.error) for r in members if not r.ok and r.error),
            n=next((r.n for r in ok if r.n is not None), None),
            bound_source=",".join(sorted({r.bound_source for r in ok if r.bound_source})),
            stats={k: mean_sd([getattr(r, k) for r in ok]) for k in keys}))
    return out
