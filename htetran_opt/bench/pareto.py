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

import math
import statistics
from collections.abc import Sequence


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


def objectives(row: dict) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(objectives of ``pareto``, objectives of ``pareto_et``) for a row."""
    if row.get("tiling") is None:  # TSPLIB
        return ("cost", "compute_time_s"), ("cost",)
    if _num(row.get("motion_energy_J")) is not None and _num(row.get("time_s")) is not None:
        return (("motion_energy_J", "time_s", "compute_time_s"),
                ("motion_energy_J", "time_s"))
    if _num(row.get("energy_J")) is not None and _num(row.get("time_s")) is not None:
        return ("energy_J", "time_s", "compute_time_s"), ("energy_J", "time_s")
    return ("cost", "compute_time_s"), ("cost",)


def _num(value) -> float | None:
    if value is None or value == "":
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _flag(value) -> bool:
    return value is True or str(value).lower() == "true"


def flag_rows(rows: list[dict]) -> None:
    """Set ``pareto``, ``pareto_et`` and ``pareto_objectives`` on every row (in place);
    failed rows get False."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        row["pareto"], row["pareto_et"], row["pareto_objectives"] = False, False, None
        if row.get("status") == "ok":
            groups.setdefault((row["suite"], row["map"], row["seed"]), []).append(row)
    for members in groups.values():
        full, two = objectives(members[0])
        if any(objectives(r)[0] != full for r in members):  # mixed: fall back for all
            full, two = ("cost", "compute_time_s"), ("cost",)
        for names, column in ((full, "pareto"), (two, "pareto_et")):
            usable = [r for r in members if all(_num(r.get(k)) is not None for k in names)]
            mask = pareto_mask([[_num(r[k]) for k in names] for r in usable])
            for r, m in zip(usable, mask, strict=True):
                r[column] = bool(m)
        for r in members:
            r["pareto_objectives"] = ",".join(full)


def mean_sd(values: Sequence[float]) -> tuple[float, float] | None:
    """Mean and sample standard deviation (0 for one value); None when empty."""
    vals = [v for v in (_num(x) for x in values) if v is not None]
    if not vals:
        return None
    return statistics.fmean(vals), (statistics.stdev(vals) if len(vals) > 1 else 0.0)


def aggregate(rows: list[dict], keys: Sequence[str]) -> list[dict]:
    """One record per (suite, map, label: the solver and its objective) in first-seen order
    (``solver`` holds the label): per key its mean and sd over
    the successful seeds, ``ok``/``runs`` counts, ``pareto`` (seeds where the run was
    Pareto-optimal) and the errors of failed runs."""
    out: dict[tuple, dict] = {}
    for row in rows:
        k = (row["suite"], row["map"], row.get("label") or row["solver"])
        rec = out.setdefault(k, {"suite": k[0], "map": k[1], "solver": k[2], "runs": 0,
                                 "ok": 0, "pareto": 0, "pareto_et": 0, "errors": [],
                                 "_rows": [], "n": None, "bound_source": set()})
        rec["runs"] += 1
        if row.get("status") == "ok":
            rec["ok"] += 1
            rec["_rows"].append(row)
            rec["pareto"] += _flag(row.get("pareto"))
            rec["pareto_et"] += _flag(row.get("pareto_et"))
            rec["n"] = rec["n"] if rec["n"] is not None else row.get("n")
            if row.get("bound_source"):
                rec["bound_source"].add(row["bound_source"])
        elif row.get("error"):
            rec["errors"].append(str(row["error"]))
    for rec in out.values():
        for key in keys:
            rec[key] = mean_sd([r.get(key) for r in rec["_rows"]])
        rec["bound_source"] = ",".join(sorted(rec["bound_source"]))
        del rec["_rows"]
    return list(out.values())
