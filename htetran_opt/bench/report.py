"""The benchmark's outputs: pareto.csv, pareto.md (the paper's Tables 3 and 4 layout),
pareto.png (energy against time per map, Pareto front drawn) and the plan pngs."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from htetran_opt.bench.pareto import aggregate, pareto_mask
from htetran_opt.bench.records import COLUMNS, BenchRow, Summary, number
from htetran_opt.bench.runner import safe_name

MAP_KEYS = ("path_length_m", "cost", "cost_translation", "cost_transformation",
            "cost_orientation", "compute_time_s", "gap", "energy_J", "energy_translation_J",
            "energy_transformation_J", "energy_orientation_J", "time_s", "uncovered_share",
            "motion_energy_J")
TSP_KEYS = ("cost", "compute_time_s", "gap")


# --------------------------------------------------------------------------- CSV


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def csv_text(rows: Sequence[BenchRow]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for row in rows:
        w.writerow([_cell(v) for v in row.as_row().values()])
    return buf.getvalue()


def read_csv(path: str | Path) -> list[BenchRow]:
    """The rows of a pareto.csv (``BenchRow.from_csv``; a bad cell names the file)."""
    with open(path, newline="") as fh:
        return [BenchRow.from_csv(r, str(path)) for r in csv.DictReader(fh)]


# --------------------------------------------------------------------------- Markdown


def _fmt(ms, digits: int = 2, scale: float = 1.0, spread: bool = True) -> str:
    if ms is None:
        return "–"
    mean, sd = ms
    text = f"{mean * scale:.{digits}f}"
    if spread and sd * scale >= 0.5 * 10 ** (-digits):
        text += f" ± {sd * scale:.{digits}f}"
    return text


def _fmt_time(ms) -> str:
    if ms is None:
        return "–"
    mean, sd = ms
    digits = 3 if mean < 0.1 else (2 if mean < 10 else 1)
    text = f"{mean:.{digits}f}"
    if sd >= 0.5 * 10 ** (-digits):
        text += f" ± {sd:.{digits}f}"
    return text


def _pareto_cell(rec: Summary) -> str:
    if not rec.ok:
        return "failed"
    return f"{rec.pareto}/{rec.ok}"


def _status(rec: Summary) -> str:
    return "" if rec.ok == rec.runs else f" ({rec.runs - rec.ok} failed)"


def markdown(rows: Sequence[BenchRow], *, title: str, header: Sequence[str] = ()) -> str:
    """pareto.md: per map, a Table 3-like and a Table 4-like table, then failed runs."""
    lines = [f"# {title}", ""]
    lines += list(header)
    seeds = sorted({int(r.seed) for r in rows})
    lines += [f"Values are mean ± sample standard deviation over {len(seeds)} seed(s) "
              f"({', '.join(map(str, seeds))}) of the successful runs (no ± when the spread "
              "rounds to zero). \"Pareto k/m\": the run was Pareto-optimal on its map and seed "
              "in k of its m successful seeds.", ""]
    maps = list(dict.fromkeys(r.map for r in rows))
    is_tsp = {r.map: r.tiling in (None, "") for r in rows}
    tsp_maps = [m for m in maps if is_tsp[m]]
    map_maps = [m for m in maps if not is_tsp[m]]
    if map_maps:
        recs = aggregate([r for r in rows if r.map in map_maps], MAP_KEYS)
        has_energy = any(number(r.energy_J) is not None for r in rows if r.map in map_maps)
        lines += _map_notes(rows, map_maps, has_energy)
        for m in map_maps:
            ns = sorted({int(r.n) for r in rows if r.map == m and number(r.n)})
            lines += _map_tables(m, [r for r in recs if r.map == m], has_energy, ns)
    if tsp_maps:
        recs = aggregate([r for r in rows if r.map in tsp_maps], TSP_KEYS)
        lines += _tsp_table(tsp_maps, recs)
    failed = [r for r in rows if not r.ok]
    if failed:
        lines += ["## Failed runs", "", "| map | solver | seed | error |", "|---|---|---|---|"]
        for r in failed:
            err = str(r.error or "").replace("|", "\\|")
            lines.append(f"| {r.map} | {r.solver} | {r.seed} | {err} |")
        lines.append("")
    return "\n".join(lines)


def _map_notes(rows, maps, has_energy) -> list[str]:
    objs = sorted({r.pareto_objectives for r in rows
                   if r.map in maps and r.pareto_objectives})
    out = ["Columns: *2-D distance* — the waypoint path driven (routed moves, closed tour); "
           "*cost weight* — the paper's Σ m·d + T + K·|Δφ| of the tour in kg·m (the paper "
           "prints Nm) with its translation / transformation / orientation terms; *running "
           "time* — the solver's wall time for the tour (tiling excluded, shared by all "
           "solvers of a seed); *gap* — tour cost above the best lower bound (*bound*: "
           "`solver` = the solver's own proven bound, `lp`/`1tree`/`assignment` = "
           "`solvers.bounds.lower_bound` on the same region problems, computed once per "
           "instance); *energy*, *travel time* — the trajectory report of "
           "`htetran_opt.motion` (sequential phases, power model of `robot.toml`).", ""]
    per_map = {}
    for r in rows:
        if r.map in maps and r.tiling_seed not in (None, ""):
            per_map.setdefault(r.map, set()).add(str(r.tiling_seed))
    if per_map and all(len(v) == 1 for v in per_map.values()):
        seeds = sorted({next(iter(v)) for v in per_map.values()})
        out += [f"Each map is tiled once (tiling seed {', '.join(seeds)}) and every solver "
                "tours the same tiles; the run seeds vary only the solvers.", ""]
    elif per_map:
        out += ["Each run tiles its map with its own seed (as `htetran-opt plan --seed`), so "
                "the spreads include the tiling's; Pareto flags compare runs on the same "
                "tiling.", ""]
    capped = sorted({r.map for r in rows if r.map in maps
                     and str(r.tiling_capped).lower() == "true"})
    if capped:
        out += [f"**Tiling not reproducible for {', '.join(capped)}**: the tiling took longer "
                "than CP-SAT's wall-clock cap (3 × tiling time limit + 10 s; a loaded machine), "
                "so a rerun may tile differently (column `tiling_capped`); rerun with fewer "
                "`--jobs` for reproducible tilings.", ""]
    if not has_energy:
        out += ["**Trajectory energy and time are missing**: `htetran_opt.motion` was not "
                "available when this ran; they are left empty, not estimated.", ""]
    if objs:
        out += [f"Pareto objectives: {'; '.join(o.replace(',', ', ') for o in objs)} "
                "(all minimised).", ""]
    return out


def _map_tables(m, recs: Sequence[Summary], has_energy, ns=()) -> list[str]:
    n = (f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}–{ns[-1]}") if ns else None
    unc = next((r.mean_sd("uncovered_share") for r in recs
                if r.mean_sd("uncovered_share") is not None), None)
    head = f"## {m}" + (f" ({n} tiles" if n is not None else "")
    if unc is not None and unc[0] > 0:
        head += f", {100 * unc[0]:.1f} % of the free area uncovered on average"
    head += ")" if n is not None else ""
    out = [head, "", "Table 3 layout — cost weight and running time", "",
           "| approach | 2-D distance (m) | total cost weight (kg·m) | translation / "
           "transformation / orientation (kg·m) | running time (s) | gap (%) | bound |",
           "|---|---|---|---|---|---|---|"]
    for r in recs:
        ms = r.mean_sd
        terms = " / ".join(_fmt(ms(k), 2, spread=False) for k in
                           ("cost_translation", "cost_transformation", "cost_orientation"))
        out.append(f"| {r.solver}{_status(r)} | {_fmt(ms('path_length_m'))} | "
                   f"{_fmt(ms('cost'))} | {terms} | {_fmt_time(ms('compute_time_s'))} | "
                   f"{_fmt(ms('gap'), 2, 100.0)} | {r.bound_source or '–'} |")
    out += ["", "Table 4 layout — trajectory energy and travel time", "",
            "| method | cost weight (kg·m) | energy (J) | translation (J) | transformation (J) "
            "| orientation (J) | motion energy (J) | travel time (s) | Pareto |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in recs:
        ms = r.mean_sd
        out.append(f"| {r.solver}{_status(r)} | {_fmt(ms('cost'))} | {_fmt(ms('energy_J'))} | "
                   f"{_fmt(ms('energy_translation_J'))} | "
                   f"{_fmt(ms('energy_transformation_J'))} | "
                   f"{_fmt(ms('energy_orientation_J'))} | {_fmt(ms('motion_energy_J'))} | "
                   f"{_fmt(ms('time_s'), 1)} | {_pareto_cell(r)} |")
    out.append("")
    return out


def _tsp_table(maps, recs: Sequence[Summary]) -> list[str]:
    out = ["## TSPLIB", "", "Tour length in TSPLIB units; gap to the proven optimum where "
           "known (`optimum (...)` says from where), else to the best lower bound.", "",
           "| instance | n | solver | cost | gap (%) | bound | running time (s) | Pareto |",
           "|---|---|---|---|---|---|---|---|"]
    for m in maps:
        for r in (x for x in recs if x.map == m):
            out.append(f"| {m} | {r.n if r.n is not None else '–'} | "
                       f"{r.solver}{_status(r)} | {_fmt(r.mean_sd('cost'), 1)} | "
                       f"{_fmt(r.mean_sd('gap'), 2, 100.0)} | {r.bound_source or '–'} | "
                       f"{_fmt_time(r.mean_sd('compute_time_s'))} | {_pareto_cell(r)} |")
    out.append("")
    return out


# --------------------------------------------------------------------------- plot


#: One marker per solver (with its colour), so that solvers stay apart in print and in grey.
MARKERS = ("o", "s", "D", "^", "v", "P", "X", "*", "p", "h", "<", ">")


def overlap_offsets(points, radius_pt: float = 6.0, rel: float = 0.015) -> list[tuple]:
    """Display offsets [points] that set apart markers drawn (nearly) on top of each other:
    points within ``rel`` of the spread of all points on both axes form a group, and a group
    of g > 1 is laid on a ring of ``radius_pt`` (one point per angle 2 pi i / g); others stay.
    The data stay true (the offset is only in the drawing; the legend says so)."""
    import math

    pts = list(points)
    if not pts:
        return []
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    sx = (max(xs) - min(xs)) or abs(xs[0]) or 1.0
    sy = (max(ys) - min(ys)) or abs(ys[0]) or 1.0
    group = list(range(len(pts)))
    for i in range(len(pts)):
        for j in range(i):
            if abs(xs[i] - xs[j]) <= rel * sx and abs(ys[i] - ys[j]) <= rel * sy:
                group[i] = group[j]
                break
    out = []
    for i, g in enumerate(group):
        members = [k for k, h in enumerate(group) if h == g]
        if len(members) == 1:
            out.append((0.0, 0.0))
            continue
        a = 2 * math.pi * members.index(i) / len(members) + math.pi / 2
        out.append((radius_pt * math.cos(a), radius_pt * math.sin(a)))
    return out


def pareto_png(rows: Sequence[BenchRow], path: Path, dpi: int = 80) -> None:
    """Energy against time per map (cost against compute time where those are missing):
    every run a small point, each solver's mean a marker, the (x, y) Pareto front of the
    solver means dashed. Top row: all solvers; bottom row: a zoom on the means near the
    front (within 12 % of the best on both axes), labels set out at the right. Each solver has
    its own colour and marker; means that coincide (e.g. several solvers reaching the same
    optimum) are drawn on a small ring around their common point (:func:`overlap_offsets`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.ok]
    maps = list(dict.fromkeys(r.map for r in rows))
    cols = max(1, len(maps))
    fig, axes = plt.subplots(2, cols, figsize=(4.4 * cols, 7.4), squeeze=False)
    label = {id(r): r.name for r in rows}
    solver_names = list(dict.fromkeys(label[id(r)] for r in rows))
    cmap = plt.get_cmap("tab10" if len(solver_names) <= 10 else "tab20")
    colour = {s: cmap(i % cmap.N) for i, s in enumerate(solver_names)}
    marker = {s: MARKERS[i % len(MARKERS)] for i, s in enumerate(solver_names)}
    from matplotlib.transforms import offset_copy
    for k, m in enumerate(maps):
        top, zoom = axes[0, k], axes[1, k]
        mine = [r for r in ok if r.map == m]
        energy = bool(mine) and all(number(r.energy_J) is not None for r in mine)
        motion = energy and all(number(r.motion_energy_J) is not None for r in mine)
        xk, yk = ("time_s", "motion_energy_J" if motion else "energy_J") if energy else (
            "compute_time_s", "cost")
        xl, yl = (("trajectory time [s]", "motion energy [J] (idle excluded)" if motion else
                   "trajectory energy [J]") if energy else
                  ("compute time [s]", "cost" if mine and mine[0].tiling in (None, "")
                   else "cost weight [kg·m]"))
        runs, means = {}, []
        for s in solver_names:
            pts = [(number(getattr(r, xk)), number(getattr(r, yk))) for r in mine
                   if label[id(r)] == s]
            pts = [p for p in pts if None not in p]
            if pts:
                runs[s] = pts
                means.append((sum(x for x, _ in pts) / len(pts),
                              sum(y for _, y in pts) / len(pts), s))
        front = []
        if means:
            mask = pareto_mask([(x, y) for x, y, _ in means])
            front = sorted((x, y) for (x, y, _), f in zip(means, mask, strict=True) if f)
        bx = min((x for x, _, _ in means), default=0.0)
        by = min((y for _, y, _ in means), default=0.0)
        near = [t for t in means if t[0] <= 1.12 * bx + 1e-12 and t[1] <= 1.12 * by + 1e-12]
        for ax, subset in ((top, means), (zoom, near)):
            names = {s for _, _, s in subset}
            for s, pts in runs.items():
                if s not in names:
                    continue
                ax.scatter(*zip(*pts, strict=True), s=12, color=colour[s], alpha=0.35, lw=0)
            for (x, y, s), (ox, oy) in zip(subset, overlap_offsets(
                    [(x, y) for x, y, _ in subset]), strict=True):
                shift = offset_copy(ax.transData, fig=fig, x=ox, y=oy, units="points")
                ax.scatter([x], [y], s=44, color=colour[s], marker=marker[s],
                           edgecolors="black", lw=0.6, zorder=3, transform=shift,
                           label=s if ax is top else None)
            if front:
                fx, fy = zip(*front, strict=True)
                ax.step(fx, fy, where="post", color="black", lw=1.0, ls="--", zorder=2,
                        label="Pareto front (solver means)" if ax is top and k == 0 else None)
            ax.set_xlabel(xl, fontsize=8)
            ax.set_ylabel(yl, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        far = [t for t in means if t not in near]
        for x, y, s in far:
            top.annotate(s, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
        if near:
            xs = [x for x, _, _ in near] + [x for s in (n for _, _, n in near)
                                            for x, _ in runs[s]]
            ys = [y for _, y, _ in near] + [y for s in (n for _, _, n in near)
                                            for _, y in runs[s]]
            x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
            dx, dy = (x1 - x0) or abs(x0) * 0.02 or 1.0, (y1 - y0) or abs(y0) * 0.02 or 1.0
            zoom.set_xlim(x0 - 0.08 * dx, x1 + 0.6 * dx)
            zoom.set_ylim(y0 - 0.1 * dy, y1 + 0.1 * dy)
            order = sorted(near, key=lambda t: t[1])
            for i, (x, y, s) in enumerate(order):
                # spread over the zoom's height, also when the means share one y
                lo, hi = zoom.get_ylim()
                ty = lo + (i + 0.5) / len(order) * (hi - lo) if len(order) > 1 else y
                zoom.annotate(s, (x, y), xytext=(x1 + 0.15 * dx, ty), fontsize=7,
                              va="center", arrowprops={"arrowstyle": "-", "lw": 0.5,
                                                       "color": "0.4"})
        top.set_title(m, fontsize=9)
        zoom.set_title(f"{m}: near the front", fontsize=8)
    seen: dict[str, object] = {}
    for ax in axes[0]:  # every solver once, whichever map it ran on
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    labels, handles = list(seen), list(seen.values())
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(2 * cols + 1, len(labels)),
                   fontsize=7,
                   frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def plan_png_name(row: BenchRow) -> str:
    return f"plans/{safe_name(row.map)}__{safe_name(row.name)}.png"
