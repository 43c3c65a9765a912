"""Benchmark of the solver portfolio: gap to the proven optimum (or best bound) and wall time.

Two suites:

* tsplib: every instance of ``OPTIMA.txt`` in the directory given by ``--tsplib`` (n <= 1,002),
  gap to the published proven optimum.
* energy: structured energy-like ATSP instances generated here as ANCHORS.md describes
  (0.3 m grid with holes; cost = 4 * distance + an asymmetric 5 x 5 shape-change table
  + 0.5 * |heading change|), n = 20, 50, 100, 150, 200, 1,000; gap to the optimum proven by
  ``exact`` where it finishes, else to the best lower bound (``solvers.bounds``); the
  generator is :func:`htetran_opt.instances.structured_atsp`, so the figures compare with
  ANCHORS.

Usage::

    python benchmarks/bench_solvers.py --tsplib TSPLIB_DIR \
        --out benchmarks/results/solvers.md

Each row: instance, n, solver (with time limit), cost, gap [%], status, wall time [s].
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from htetran_opt.bench import measure
from htetran_opt.instances import structured_atsp
from solvers import Problem, available, solve
from solvers.bounds import lower_bound
from solvers.tsplib import load_tsplib

# (label, solver, time limit, options) -- the heuristic portfolio run on every instance
TSPLIB_RUNS = [
    ("ils 10 s", "ils", 10.0, {}),
    ("nearest+2opt+oropt", "nearest+2opt+oropt", None, {}),
    ("lkh runs=1", "lkh", None, {"runs": 1}),
    ("lkh runs=10", "lkh", None, {"runs": 10}),
    ("ortools 1 s", "ortools", 1.0, {}),
    ("aco 1 s", "aco", 1.0, {"iterations": 10**9}),
    ("aco+2opt+oropt 1 s", "aco+2opt+oropt", 1.0, {"iterations": 10**9}),
]
TEN_SECOND_RUNS = [
    ("ortools 10 s", "ortools", 10.0, {}),
    ("aco 10 s", "aco", 10.0, {"iterations": 10**9}),
]


def read_optima(folder: Path) -> list[tuple[str, str, int, float]]:
    rows = []
    for line in (folder / "OPTIMA.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        name, kind, n, _ewt, opt = line.split()[:5]
        rows.append((name, kind, int(n), float(opt)))
    return rows


def run(problem: Problem, solver: str, limit, opts) -> tuple[float, str, float]:
    r = solve(problem, solver, time_limit=limit, seed=0, **opts)
    return r.cost, r.status.value, r.wall_time_s


def fmt_row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def bench_tsplib(folder: Path, max_n: int, ten_names: set[str], lines: list[str]) -> None:
    lines += ["", "## TSPLIB (gap to the published proven optimum)", "",
              fmt_row(["instance", "n", "solver", "cost", "gap %", "status", "time s"]),
              fmt_row(["---"] * 7)]
    best_gap: dict[str, float] = {}
    for name, kind, n, opt in read_optima(folder):
        if n > max_n:
            continue
        ext = "tsp" if kind == "TSP" else "atsp"
        p = load_tsplib(folder / f"{name}.{ext}")
        runs = list(TSPLIB_RUNS)
        if name in ten_names:
            runs += TEN_SECOND_RUNS
        if n <= 100:
            runs.append(("exact 60 s", "exact", 60.0, {}))
        for label, solver, limit, opts in runnable(runs):
            if solver == "lkh" and opts.get("runs") == 10 and n > 400:
                label, opts = "lkh runs=3", {"runs": 3}  # runs=10 would take minutes here
            cost, status, wall = run(p, solver, limit, opts)
            gap = 100.0 * (cost - opt) / opt
            if not label.startswith("exact"):
                best_gap[name] = min(best_gap.get(name, np.inf), gap)
            lines.append(fmt_row([name, n, label, f"{cost:.0f}", f"{gap:.3f}", status,
                                  f"{wall:.2f}"]))
            print(lines[-1], flush=True)
    worst = max(best_gap.values())
    lines += ["", f"Best heuristic per instance: worst gap over all instances {worst:.3f} %.",
              ""]


#: solvers that cannot run here (an optional extra not installed) -> what to install
MISSING = {a.name: a.missing for a in available() if not a.available}


def runnable(runs: list) -> list:
    """The rows whose solver (every stage of a chain) can run here."""
    return [r for r in runs if not any(s in MISSING for s in r[1].split("+"))]


def bench_energy(sizes: list[int], lines: list[str]) -> None:
    lines += ["", "## Energy-like instances (gap to the proven optimum, else to the best bound)",
              "", fmt_row(["instance", "n", "solver", "cost", "gap %", "status", "time s"]),
              fmt_row(["---"] * 7)]
    for n in sizes:
        p = structured_atsp(n, seed=n)
        ref, ref_kind = None, ""
        runs = [("auto (10 s budget)", "auto", None, {}),
                ("ils 10 s", "ils", 10.0, {}),
                ("nearest+2opt+oropt", "nearest+2opt+oropt", None, {}),
                ("lkh runs=1", "lkh", None, {"runs": 1}),
                ("ortools 1 s", "ortools", 1.0, {}),
                ("aco 1 s", "aco", 1.0, {"iterations": 10**9}),
                ("zigzag", "zigzag", None, {}),
                ("spiral", "spiral", None, {})]
        if n <= 200:
            runs.insert(0, ("exact 60 s", "exact", 60.0, {}))
        if n in (100, 200):
            runs += [("lkh runs=10", "lkh", None, {"runs": 10}),
                     ("ortools 10 s", "ortools", 10.0, {}),
                     ("aco 10 s", "aco", 10.0, {"iterations": 10**9})]
        results = []
        for label, solver, limit, opts in runnable(runs):
            r = solve(p, solver, time_limit=limit, seed=0, **opts)
            results.append((label, r))
            if solver == "exact":
                if r.status.value == "optimal":
                    ref, ref_kind = r.cost, "optimum"
                else:
                    ref, ref_kind = r.lower_bound, "exact's bound"
        if ref is None:
            t0 = time.perf_counter()
            ref, method = lower_bound(p)
            ref_kind = f"{method} bound ({time.perf_counter() - t0:.1f} s)"
        for label, r in results:
            gap = 100.0 * (r.cost - ref) / ref
            lines.append(fmt_row([p.name, n, label, f"{r.cost:.4f}", f"{gap:.3f}",
                                  r.status.value, f"{r.wall_time_s:.2f}"]))
            print(lines[-1], flush=True)
        lines.append(fmt_row([p.name, n, f"reference: {ref_kind}", f"{ref:.4f}", "", "", ""]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tsplib", type=Path, default=None, help="folder with OPTIMA.txt")
    ap.add_argument("--max-n", type=int, default=1002)
    ap.add_argument("--ten-second", default="kroA100,a280,pr1002,ftv70,rbg323",
                    help="TSPLIB instances that also get the 10 s ortools/aco rows")
    ap.add_argument("--energy", default="20,50,100,150,200,1000",
                    help="energy sizes ('' for none)")
    ap.add_argument("--out", type=Path, default=None, help="write the Markdown table here")
    args = ap.parse_args(argv)
    lines = ["# Solver benchmark", "", "Command: `"
             + measure.recorded_command("bench_solvers.py", sys.argv[1:]) + "`", "",
             "Machine: shared 2-core CPU (no GPU); wall times are +-15 %. Seed 0 everywhere."]
    for name, missing in sorted(MISSING.items()):
        lines += ["", f"Rows of `{name}` left out: it cannot run here ({missing})."]
        print(lines[-1], file=sys.stderr)
    t0 = time.perf_counter()
    if args.energy:
        bench_energy([int(v) for v in args.energy.split(",")], lines)
    if args.tsplib is not None:
        bench_tsplib(args.tsplib, args.max_n, set(args.ten_second.split(",")), lines)
    lines += ["", f"Total benchmark time: {time.perf_counter() - t0:.0f} s", ""]
    if args.out is not None:
        args.out.write_text("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
