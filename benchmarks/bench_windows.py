"""Windowed CP-SAT tiling of large regions: the tiling objective and the driven plan, with and
without the window pass.

Per generated floor and size: ``tile(ws, windows=False)`` (the coverage tiler alone on regions
above ``exact_max_tiles``: the default ``auto``) against ``tile(ws, windows=True)`` (then the
window pass: the ``windows`` method), both with
``time_limit=--tiling-time-limit`` (120 s, not plan's 5 s: the coverage repair is then not cut
by its CPU cap, so both start from the same coverage tiling; "(capped)" marks a tiling that
was cut, by either cap). For each: the tiling objective (4 x shape + 1 x heading changes
between neighbouring wedges, as ``tile_cpsat`` counts it), the tiling's CPU and wall time;
then a plan of that tiling with the default solver (``--objectives``: cost-weight and/or
time) and its sequential trajectory: shape changes along the tour, straight same-shape runs
(>= 3 tiles in a row of one shape and heading, each step the same vector), trajectory time
[s] and motion energy [J].

Floors: ``warehouse`` (a square hall of shelving racks whose long sides end half a cell
into a cell, so the aisles are edged by lone wedges, as a shelf map read at any offset is),
``office`` (``instances.office_floor``), ``room`` (``instances.random_room``).

    nice -n 10 python benchmarks/bench_windows.py --maps warehouse,office --sizes 2500,10000 \\
        --out benchmarks/results/windows.md

Rows are also appended to ``<out>.jsonl`` as they finish, so a long run can be read early.
``--sweep 5:3:0.02:1,12:8:0.2:1`` compares window settings (span:stride:limit:passes) on the
coverage tiling of the first map and size instead.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np


def warehouse(n_tiles: int, cell_size_m: float = 0.297, *, shelf: int = 2, aisle: int = 3,
              rack_len: int = 12, cross: int = 3, margin: int = 3):
    """A square hall of about ``n_tiles`` free cells with racks of ``shelf`` + 1 cells (the
    two outer cells half shelf: their wedge facing the aisle stays free), ``rack_len`` long,
    ``aisle`` cells apart, cross aisles of ``cross`` cells."""
    from htetran_opt.maps.workspace import Workspace

    share = 1 - (shelf + 0.5) / (shelf + 1 + aisle) * rack_len / (rack_len + cross)
    n = max(2 * margin + shelf + 1, round(math.sqrt(n_tiles / share)))
    free = np.ones((n, n, 4), dtype=bool)
    for x in range(margin, n - margin - shelf, shelf + 1 + aisle):
        for y in range(margin, n - margin - rack_len + 1, rack_len + cross):
            free[y:y + rack_len, x:x + shelf + 1] = False
            free[y:y + rack_len, x, 3] = True  # W wedge of the first cell: aisle floor
            free[y:y + rack_len, x + shelf, 1] = True  # E wedge of the last cell
    return Workspace(free, cell_size_m, (0.0, 0.0), "warehouse")


def make_floor(kind: str, n: int, seed: int, cell: float):
    from htetran_opt.instances import office_floor, random_room

    if kind == "warehouse":
        return warehouse(n, cell)
    if kind == "office":
        return office_floor(seed, n, cell)
    if kind == "room":
        return random_room(seed, n, cell)
    raise SystemExit(f"bench_windows: unknown floor {kind!r} (warehouse, office, room)")


def tour_shape_stats(p) -> dict:
    """Shape changes along each region's visiting order and straight same-shape runs."""
    changes = runs = in_runs = 0
    for t in p.tours:
        order = np.asarray(t.order, dtype=np.int64)
        if len(order) < 2:
            continue
        morph, rot = p.tiles.morph[order], p.tiles.rot[order]
        step = np.round(np.diff(p.tiles.xy[order], axis=0), 6)
        same = (morph[1:] == morph[:-1]) & (rot[1:] == rot[:-1])
        changes += int((morph[1:] != morph[:-1]).sum())
        length = 1  # tiles in the current run
        for i in range(len(order) - 1):
            straight = same[i] and (length == 1 or np.array_equal(step[i], step[i - 1]))
            if straight:
                length += 1
                continue
            if length >= 3:
                runs, in_runs = runs + 1, in_runs + length
            length = 2 if same[i] else 1
        if length >= 3:
            runs, in_runs = runs + 1, in_runs + length
    return {"tour_shape_changes": changes, "straight_runs": runs, "tiles_in_runs": in_runs}


def one_case(kind: str, n: int, seed: int, windows: bool, objectives: list[str],
             time_limit: float) -> list[dict]:
    from htetran_opt.model.robot import load_robot
    from htetran_opt.motion.assemble import plan_motion
    from htetran_opt.planning.params import PlanParams
    from htetran_opt.planning.pipeline import plan
    from htetran_opt.tiling import tile
    from htetran_opt.tiling.windows import tiling_changes

    robot = load_robot()
    ws = make_floor(kind, n, seed, robot.cell_size_m)
    c0, t0 = time.process_time(), time.perf_counter()
    tiling = tile(ws, seed=seed, windows=windows, time_limit=time_limit)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    obj = tiling_changes(tiling)
    win = [r["windows"] for r in tiling.stats["regions"] if "windows" in r]
    base = {"floor": kind, "size": n, "windows": windows, "tiles": len(tiling),
            "uncovered": len(tiling.uncovered), **obj, "tiling_cpu_s": cpu,
            "tiling_wall_s": wall, "windows_solved": sum(w["windows"] for w in win),
            "windows_improved": sum(w["improved"] for w in win),
            "windows_capped": any(w["capped"] for w in win),
            "tiling_capped": any(r["wall_capped"] for r in tiling.stats["regions"])}
    rows = []
    for objective in objectives:
        t1 = time.perf_counter()
        p = plan(ws, robot, PlanParams(seed=seed, objective=objective), tiling=tiling)
        totals = plan_motion(p, mode="sequential").totals()
        rows.append({**base, "objective_plan": objective, **tour_shape_stats(p),
                     "time_s": float(totals.report.time_s),
                     "motion_energy_J": float(totals.motion_energy_J),
                     "plan_wall_s": time.perf_counter() - t1})
    return rows


def sweep(kind: str, n: int, seed: int, settings: list[str]) -> str:
    """Window sizes against each other on one coverage tiling: objective and CPU time."""
    from htetran_opt.tiling import tile_coverage
    from htetran_opt.tiling.windows import improve_windows, tiling_changes

    ws = make_floor(kind, n, seed, 0.297)
    base = tile_coverage(ws, seed=seed, time_limit=600.0)  # not cut short by the CPU cap
    before = tiling_changes(base)["objective"]
    out = [f"Window sweep on the coverage tiling of {kind} {n} (seed {seed}, {len(base)} tiles, "
           f"objective {before}):", "",
           "| span | stride | limit per window | passes | windows solved (optimal) / improved "
           "| objective | change | CPU [s] |", "|---|---|---|---|---|---|---|---|"]
    for item in settings:
        span, stride, limit, passes = item.split(":")
        c0 = time.process_time()
        res = improve_windows(base, span=int(span), stride=int(stride), passes=int(passes),
                              window_time_limit=float(limit), cap_s=600.0, seed=seed)
        cpu = time.process_time() - c0
        st = res.stats["windows"]
        out.append(f"| {span} | {stride} | {limit} | {passes} | {st['windows']} "
                   f"({st['optimal']}) / {st['improved']} | {st['objective_after']} | "
                   f"{100 * (st['objective_after'] - before) / before:+.1f} % | {cpu:.1f} |")
        print(out[-1], flush=True)
    return "\n".join(out) + "\n"


def render(rows: list[dict], command: str) -> str:
    load = os.getloadavg()
    out = ["# Windowed CP-SAT tiling of large regions", "",
           f"Command: `{command}`", "",
           f"Machine: {platform.machine()}, Python {platform.python_version()}, "
           f"load average at the end {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (2 cores "
           "shared with other work: wall times are inflated, CPU times less so).", "",
           "Tiling objective: 4 x shape + 1 x heading changes between neighbouring wedges of "
           "different tiles. Plans: default solver, seed 0; trajectory `plan_motion(p, "
           "mode=\"sequential\")`. Runs: >= 3 consecutive tiles of one shape and heading, "
           "each step the same vector.", "",
           "| floor | size | windows | tiles | uncovered wedges | objective | shape ch. | "
           "heading ch. | tiling CPU [s] | tiling wall [s] | windows solved / improved | "
           "plan objective | tour shape ch. | straight runs (tiles) | time [s] | "
           "motion energy [J] |",
           "|" + "---|" * 16]
    for r in rows:
        out.append(
            f"| {r['floor']} | {r['size']} | {'on' if r['windows'] else 'off'} | {r['tiles']} "
            f"| {r['uncovered']} | {r['objective']} | {r['shape_changes']} | "
            f"{r['heading_changes']} | {r['tiling_cpu_s']:.1f} | {r['tiling_wall_s']:.1f} | "
            f"{r['windows_solved']} / {r['windows_improved']}"
            f"{' (capped)' if r['tiling_capped'] else ''} | {r['objective_plan']} | "
            f"{r['tour_shape_changes']} | {r['straight_runs']} ({r['tiles_in_runs']}) | "
            f"{r['time_s']:.1f} | {r['motion_energy_J']:.0f} |")
    out += ["", "Change with windows (on against off, same floor and plan objective):", "",
            "| floor | size | plan objective | tiling objective | tour shape changes | "
            "time | motion energy | tiling CPU [s] |", "|---|---|---|---|---|---|---|---|"]
    key = {(r["floor"], r["size"], r["objective_plan"], r["windows"]): r for r in rows}
    for (floor, size, objective, on), r in key.items():
        off = key.get((floor, size, objective, False))
        if not on or off is None:
            continue

        def pct(name, r=r, off=off):
            return f"{100 * (r[name] - off[name]) / off[name]:+.1f} %" if off[name] else "-"

        out.append(f"| {floor} | {size} | {objective} | {pct('objective')} | "
                   f"{pct('tour_shape_changes')} | {pct('time_s')} | "
                   f"{pct('motion_energy_J')} | {off['tiling_cpu_s']:.1f} -> "
                   f"{r['tiling_cpu_s']:.1f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="warehouse,office")
    ap.add_argument("--sizes", default="2500,10000")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objectives", default="cost-weight")
    ap.add_argument("--tiling-time-limit", type=float, default=120.0,
                    help="tile(time_limit=): 120 s keeps the coverage repair's CPU cap from "
                         "cutting it, so both rows of a floor start from the same tiling")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--sweep", default=None, metavar="SPAN:STRIDE:LIMIT:PASSES,...",
                    help="instead: window settings against each other on the first map and "
                         "size (coverage tiling, objective and CPU time)")
    args = ap.parse_args(argv)
    if args.sweep:
        text = sweep(args.maps.split(",")[0], int(args.sizes.split(",")[0]), args.seed,
                     args.sweep.split(","))
        print(text)
        if args.out:
            args.out.write_text(text)
        return 0
    objectives = args.objectives.split(",")
    rows = []
    log = Path(str(args.out) + ".jsonl") if args.out else None
    for kind in args.maps.split(","):
        for n in (int(s) for s in args.sizes.split(",")):
            for windows in (False, True):
                for row in one_case(kind, n, args.seed, windows, objectives,
                                    args.tiling_time_limit):
                    rows.append(row)
                    print(json.dumps(row), flush=True)
                    if log:
                        with log.open("a") as fh:
                            fh.write(json.dumps(row) + "\n")
    text = render(rows, "python benchmarks/bench_windows.py " + " ".join(
        sys.argv[1:] if argv is None else argv))
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
