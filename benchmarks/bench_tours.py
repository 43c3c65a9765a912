"""Tour quality and time of the default solver (``auto``) and the compiled ILS.

Sections (``--parts``, comma-separated):

* ``rooms``: region problems shaped like the project's (``htetran_opt.instances.random_tileset``
  priced by the paper-profile energy model, closed tours): ``auto`` at its default budget and
  the old default ``nearest+oropt`` against the optimum ``exact`` proves (``--exact-limit``).
* ``exact``: ``exact`` alone on the structured energy-like ATSPs of ANCHORS.md
  (``instances.structured_atsp``): time to prove optimality.
* ``large``: tilesets of 1,500-3,000 tiles: ``auto`` (default budget), ``ils`` alone (20 s)
  and LKH (runs=1, size-chosen parameters, ``--lkh-limit`` s, when elkai is installed); gaps
  to the best known tour (``results/best_known.json``, made by ``best_known.py``).
* ``sparse``: 10,000-tile tilesets as sparse problems (16 candidates): ``auto`` (which runs
  ``ils`` on sparse problems) at two budgets; gaps to the best known tour.
* ``tsplib``: ``ils`` alone and OR-Tools routing, each given ``--tsplib-limit`` s, on every
  instance up to 1,002 nodes in ``--tsplib-dir`` (gaps to the proven optima in OPTIMA.txt).

    python benchmarks/bench_tours.py --parts rooms,exact,large,sparse,tsplib \\
        --tsplib-dir TSPLIB_DIR --out benchmarks/results/tours.md

Wall times on a shared 2-core machine vary by +-15 % or more under load; the tables give
CPU time beside them. numba's start-up (loading, or on a machine's first run compiling, the
ILS kernels) is done once before any measurement and reported in the header: ``auto`` records
it as a step outside its budget.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import solvers
from htetran_opt.instances import random_tileset, structured_atsp
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.robot import load_robot
from solvers import Problem, solve
from solvers.tsplib import read_tsplib


def room_problem(n: int, seed: int) -> Problem:
    """A region problem of exactly n tiles as the pipeline prices it (straight-line travel)."""
    robot = load_robot()
    tiles = random_tileset(seed, n, robot.cell_size_m)
    cost = EnergyModel.build(robot, "paper").matrix(tiles)
    return Problem(cost, closed=True, features=tiles.features(), name=f"room{n}-s{seed}")


def timed(problem, name, **kw):
    t0 = time.perf_counter()
    res = solve(problem, name, **kw)
    return res, time.perf_counter() - t0


def pct(cost, ref):
    return f"{100 * (cost / ref - 1):+.3f} %"


def part_rooms(sizes, seeds, exact_limit) -> list[str]:
    out = ["## Rooms: default `auto` (10 s budget) vs the proven optimum", "",
           "| instance | n | optimum (exact) | exact s | auto gap | auto s | auto steps | "
           "nearest+oropt gap |", "|---|---|---|---|---|---|---|---|"]
    for n in sizes:
        for seed in seeds:
            p = room_problem(n, seed)
            ex, t_ex = timed(p, "exact", time_limit=exact_limit)
            au, t_au = timed(p, "auto", seed=seed)
            no, _ = timed(p, "nearest+oropt", seed=seed)
            ref = ex.cost if ex.is_optimal else min(ex.cost, au.cost)
            label = f"{ex.cost:.6g}" if ex.is_optimal else f"not proven ({ex.cost:.6g})"
            steps = " -> ".join(f"{s['solver']} {s['status']}" for s in au.steps)
            out.append(f"| {p.name} | {n} | {label} | {t_ex:.1f} | {pct(au.cost, ref)} | "
                       f"{t_au:.1f} | {steps} | {pct(no.cost, ref)} |")
            print(out[-1], file=sys.stderr, flush=True)
    return out + [""]


def part_exact(sizes, seeds, limit) -> list[str]:
    out = ["## `exact` on structured energy-like ATSPs (ANCHORS.md instances)", "",
           "| instance | n | status | time s | gap |", "|---|---|---|---|---|"]
    for n in sizes:
        for seed in seeds:
            p = structured_atsp(n, seed)
            r, t = timed(p, "exact", time_limit=limit)
            gap = "" if r.gap is None else f"{100 * r.gap:.3f} %"
            out.append(f"| {p.name}-s{seed} | {n} | {r.status.value} | {t:.1f} | {gap} |")
            print(out[-1], file=sys.stderr, flush=True)
    return out + [""]


def best_known(problem, *costs: float) -> tuple[float, str]:
    """The reference of a large instance: the best of ``results/best_known.json`` (long LKH
    and ILS runs, ``benchmarks/best_known.py``) and the costs measured in this run."""
    from best_known import best

    rec = best(problem)
    found = [c for c in costs if c is not None]
    if rec is not None and rec <= min(found):
        return rec, "recorded"
    return min(found), "this run" if rec is None else "this run (beats the recorded one)"


def lkh_gap(problem, cost: float) -> str:
    """``cost`` against the best recorded LKH run of ``problem`` (independent of ``ils``)."""
    from best_known import best_lkh

    ref = best_lkh(problem)
    return "n/a" if ref is None else f"{pct(cost, ref)} ({ref:.6g})"


def timed_cpu(problem, name, **kw):
    """``timed`` with the process's CPU time too (the machine may be loaded)."""
    c0 = time.process_time()
    res, wall = timed(problem, name, **kw)
    return res, wall, time.process_time() - c0


def part_large(sizes, seeds, lkh_limit) -> list[str]:
    out = ["## Large tilesets: default `auto` (10 s budget) against the best known tour", "",
           "Target: within 1 % of the best known with the tour stage <= 20 s. Best known: "
           "`results/best_known.json` (long LKH-3 and `ils` runs, `benchmarks/best_known.py`) "
           f"or a better tour of this run. LKH: runs=1, size-chosen parameters, "
           f"{lkh_limit:g} s (when elkai is installed). \"auto vs LKH ref\": `auto` against "
           "the best recorded LKH long run alone (independent of `ils`).", "",
           "| instance | n | best known | auto gap | auto s (CPU s) | ils 20 s gap | "
           "LKH gap | LKH s | auto vs LKH ref | target |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for n in sizes:
        for seed in seeds:
            p = room_problem(n, seed)
            au, t_au, c_au = timed_cpu(p, "auto", seed=seed)
            il, _ = timed(p, "ils", seed=seed, time_limit=20.0)
            lk, t_lk = None, None
            if solvers.SPECS["lkh"].installed:
                try:
                    lk, t_lk = timed(p, "lkh", runs=1, time_limit=lkh_limit, seed=seed)
                except solvers.SolverError as exc:
                    print(f"lkh on {p.name}: {exc}", file=sys.stderr)
            ref, how = best_known(p, au.cost, il.cost, lk.cost if lk else None)
            met = au.cost <= 1.01 * ref and t_au <= 20.0
            lkh_cells = ["n/a", "n/a"] if lk is None else [pct(lk.cost, ref), f"{t_lk:.1f}"]
            out.append(f"| {p.name} | {n} | {ref:.6g} ({how}) | {pct(au.cost, ref)} | "
                       f"{t_au:.1f} ({c_au:.1f}) | {pct(il.cost, ref)} | "
                       + " | ".join(lkh_cells) + f" | {lkh_gap(p, au.cost)} | "
                       f"{'met' if met else 'not met'} |")
            print(out[-1], file=sys.stderr, flush=True)
    return out + [""]


def sparse_room(n: int, seed: int, k: int = 16) -> solvers.SparseProblem:
    """A tileset of n tiles as a sparse problem: the k nearest tiles are each tile's
    candidates, every arc priced by the energy model on demand (as the pipeline's sparse
    regions, with straight-line travel)."""
    from scipy.spatial import cKDTree

    robot = load_robot()
    tiles = random_tileset(seed, n, robot.cell_size_m)
    model = EnergyModel.build(robot, "paper")

    def pair_cost(src, dst):
        return model.terms(tiles, src, dst).sum(axis=0)

    _, nb = cKDTree(tiles.xy).query(tiles.xy, k=k + 1)
    nb = nb[:, 1:]
    nc = pair_cost(np.repeat(np.arange(len(tiles)), k), nb.ravel()).reshape(nb.shape)
    return solvers.SparseProblem(nb, nc, pair_cost, closed=True, features=tiles.features(),
                                 name=f"sparse{n}-s{seed}")


def part_sparse(sizes, seeds, limits) -> list[str]:
    out = ["## Sparse tilesets (k = 16 candidates): `auto` (= `ils` there) by budget", "",
           "Target at 10,000 tiles: within 3 % of the best known with the tour stage <= 60 s "
           "(the solver's set-up, pricing its arc table, counts against its limit; building "
           "the candidate lists is the pipeline's and is timed apart). Best known as above; "
           "\"vs LKH ref\": the last budget's tour against the best recorded LKH run alone.",
           "", "| instance | n | lists s | best known | "
           + " | ".join(f"auto {t:g} s gap | s (CPU s)" for t in limits)
           + " | vs LKH ref | target |",
           "|---|---|---|---|" + "---|---|" * len(limits) + "---|---|"]
    for n in sizes:
        for seed in seeds:
            t0 = time.perf_counter()
            p = sparse_room(n, seed)
            t_lists = time.perf_counter() - t0
            runs = [timed_cpu(p, "auto", seed=seed, time_limit=t) for t in limits]
            ref, how = best_known(p, *[r.cost for r, _, _ in runs])
            cells = []
            met = False
            for r, t, c in runs:
                cells += [pct(r.cost, ref), f"{t:.1f} ({c:.1f})"]
                met = met or (r.cost <= 1.03 * ref and t <= 60.0)
            out.append(f"| {p.name} | {n} | {t_lists:.1f} | {ref:.6g} ({how}) | "
                       + " | ".join(cells) + f" | {lkh_gap(p, runs[-1][0].cost)} | "
                       f"{'met' if met else 'not met'} |")
            print(out[-1], file=sys.stderr, flush=True)
    return out + [""]


def optima(folder: Path) -> dict[str, float]:
    out = {}
    for line in (folder / "OPTIMA.txt").read_text().splitlines():
        parts = line.split("#")[0].split()
        if len(parts) >= 5:
            out[parts[0]] = float(parts[4])
    return out


def part_tsplib(folder: Path, limit: float, max_n: int) -> list[str]:
    opt = optima(folder)
    out = [f"## TSPLIB: `ils` alone vs OR-Tools routing, {limit:g} s each", "",
           "| instance | type | n | optimum | ils gap | ils s (CPU s) | ortools gap | "
           "ortools s (CPU s) |",
           "|---|---|---|---|---|---|---|---|"]
    rows = []
    for name, best in opt.items():
        files = [f for f in (folder / f"{name}.tsp", folder / f"{name}.atsp") if f.exists()]
        if not files:
            continue
        inst = read_tsplib(files[0])
        if inst.dimension > max_n:
            continue
        rows.append((inst.dimension, name, inst, best))
    for n, name, inst, best in sorted(rows, key=lambda r: (r[0], r[1])):
        p = inst.problem
        il, t_il, c_il = timed_cpu(p, "ils", time_limit=limit, seed=0)
        ot, t_ot, c_ot = timed_cpu(p, "ortools", time_limit=limit, seed=0)
        out.append(f"| {name} | {inst.type} | {n} | {best:.0f} | {pct(il.cost, best)} | "
                   f"{t_il:.1f} ({c_il:.1f}) | {pct(ot.cost, best)} | {t_ot:.1f} ({c_ot:.1f}) |")
        print(out[-1], file=sys.stderr, flush=True)
    return out + [""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--parts", default="rooms,exact,large,sparse,tsplib")
    ap.add_argument("--room-sizes", default="30,60,100")
    ap.add_argument("--room-seeds", default="0,1,2")
    ap.add_argument("--exact-limit", type=float, default=120.0)
    ap.add_argument("--exact-sizes", default="100,150")
    ap.add_argument("--large-sizes", default="1500,3000")
    ap.add_argument("--large-seeds", default="0")
    ap.add_argument("--lkh-limit", type=float, default=60.0)
    ap.add_argument("--sparse-sizes", default="10000")
    ap.add_argument("--sparse-limits", default="10,60")
    ap.add_argument("--tsplib-dir", default=None,
                    help="folder of TSPLIB files with an OPTIMA.txt (needed by the tsplib part)")
    ap.add_argument("--tsplib-limit", type=float, default=10.0)
    ap.add_argument("--tsplib-max-n", type=int, default=1002)
    ap.add_argument("--out", default=None, help="write the Markdown here too")
    args = ap.parse_args(argv)
    ints = lambda s: [int(v) for v in s.split(",") if v]  # noqa: E731
    parts = args.parts.split(",")
    from solvers.ils import warm

    t_warm = warm()
    lines = ["# Tours: the default solver and the compiled ILS", "",
             f"Command: `python benchmarks/bench_tours.py {' '.join(argv or sys.argv[1:])}`",
             f"Machine: {platform.machine()}, {platform.python_version()}, numpy "
             f"{np.__version__}; measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"load average at the start {os.getloadavg()[0]:.1f}; numba start-up "
             f"{t_warm:.1f} s (before any measurement)", ""]
    if "rooms" in parts:
        lines += part_rooms(ints(args.room_sizes), ints(args.room_seeds), args.exact_limit)
    if "exact" in parts:
        lines += part_exact(ints(args.exact_sizes), [0], args.exact_limit)
    if "large" in parts:
        lines += part_large(ints(args.large_sizes), ints(args.large_seeds), args.lkh_limit)
    if "sparse" in parts:
        lines += part_sparse(ints(args.sparse_sizes), [0], [float(v) for v in
                                                          args.sparse_limits.split(",")])
    if "tsplib" in parts:
        if args.tsplib_dir is None:
            ap.error("the tsplib part needs --tsplib-dir DIR (TSPLIB files with OPTIMA.txt)")
        lines += part_tsplib(Path(args.tsplib_dir), args.tsplib_limit, args.tsplib_max_n)
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
