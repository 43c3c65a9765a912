"""``htetran-opt bench``: suites of maps × solvers × seeds, Pareto tables and plots.

>>> from htetran_opt.bench import resolve_suite, run_bench      # doctest: +SKIP
>>> suite = resolve_suite("paper", seeds=1, solver_names=["zigzag", "aco"])
>>> rows = run_bench(suite, "bench_out", jobs=2)

Modules: :mod:`.suites` and :mod:`.suite_file` (what to run; a run's configuration is a
:class:`~htetran_opt.planning.params.PlanParams`), :mod:`.runner` (the tasks and the driver),
:mod:`.records` (what the tasks return, the typed CSV rows and per-solver summaries),
:mod:`.metrics` (energy, time, distance, tiling id), :mod:`.gaps` (optima and bounds),
:mod:`.executors` (in-process, process pool, Ray), :mod:`.pareto` (flags, aggregates),
:mod:`.report` (CSV, Markdown, plots), :mod:`.replication` (REPLICATION.md, the paper's
tables beside ours) and :mod:`.measure` (what the scripts under ``benchmarks/`` share).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from htetran_opt.bench.executors import make_executor
from htetran_opt.bench.pareto import flag_rows
from htetran_opt.bench.records import COLUMNS, BenchRow
from htetran_opt.bench.report import csv_text, markdown, pareto_png, plan_png_name
from htetran_opt.bench.runner import TIMING_COLUMNS, run_suite
from htetran_opt.bench.suite_file import resolve_suite
from htetran_opt.bench.suites import Suite, SuiteError
from htetran_opt.files.outdir import ensure_dir, write_all

__all__ = ["COLUMNS", "TIMING_COLUMNS", "BenchRow", "Suite", "SuiteError", "machine_line",
           "resolve_suite", "run_bench"]


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPU(s) ({cpu}), "
            f"Python {platform.python_version()}")


def run_bench(suite: Suite, out_dir: str | Path, *, executor: str = "local", jobs: int = 1,
              ray_address: str | None = None, plots: bool = True, plan_dpi: int = 80,
              progress: bool = True, command: str | None = None) -> list[BenchRow]:
    """Run ``suite`` and write pareto.csv, pareto.md, pareto.png and plans/*.png into
    ``out_dir`` (all at once at the end, through
    ``outdir.write_all``: earlier results of the same names, the plans/ folder included, are
    replaced only if everything was written).
    Returns the rows (one :class:`BenchRow` per run, the columns :data:`COLUMNS`)."""
    out = ensure_dir(out_dir)
    ex = make_executor(executor, jobs, ray_address)
    started = _dt.datetime.now(_dt.UTC)
    try:
        rows, pngs = run_suite(suite, ex, render_dpi=plan_dpi if plots else None,
                               progress=progress)
        workers = ex.jobs
    finally:
        ex.close()
    rows = [replace(row, plan_png=plan_png_name(row)) if row.run in pngs else row
            for row in flag_rows(rows)]
    header = [
        f"Suite `{suite.name}` ({suite.source}); {len(suite.runs)} runs: "
        f"{len(suite.maps)} map(s) × {len(suite.solvers)} solver(s) × {len(suite.seeds)} "
        "seed(s).",
        "",
        f"Command: `{command}`" if command else "Command: (library call)",
        "",
        f"Ran {started:%Y-%m-%d %H:%M} UTC on {machine_line()}; executor {executor}, "
        f"{workers} worker(s).",
        "",
    ]
    files = {"pareto.csv": csv_text(rows).encode(),
             "pareto.md": markdown(rows, title=f"Benchmark: {suite.name}",
                                   header=header).encode()}
    if suite.name == "paper":  # the paper's Tables 3 and 4 beside ours
        from htetran_opt.bench.replication import replication_markdown, tiles_per_map

        files["REPLICATION.md"] = replication_markdown(
            rows, header=header,
            tiles_of=tiles_per_map([m.source for m in suite.maps])).encode()
    writers = {name: (lambda p, data=data: p.write_bytes(data)) for name, data in files.items()}
    if plots:
        writers["pareto.png"] = lambda p: pareto_png(rows, p)
        plan_rows = [row for row in rows if row.run in pngs]
        if plan_rows:
            writers["plans"] = lambda p: _write_plans(p, plan_rows, pngs)
    write_all(out, writers)
    return rows


def _write_plans(folder: Path, rows, pngs) -> None:
    """The plan images, at ``plans/<map>__<solver>.png`` (``row.plan_png``)."""
    for row in rows:
        p = folder.parent / row.plan_png
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(pngs[row.run])


def summary_lines(rows: Sequence[BenchRow]) -> list[str]:
    failed = [r for r in rows if not r.ok]
    lines = [f"{len(rows) - len(failed)} of {len(rows)} runs ok"]
    if failed:
        lines[0] += f", {len(failed)} failed (errors in pareto.csv and pareto.md)"
    return lines
