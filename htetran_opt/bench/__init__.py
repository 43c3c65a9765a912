"""``htetran-opt bench``: suites of maps × solvers × seeds, Pareto tables and plots.

>>> from htetran_opt.bench import resolve_suite, run_bench      # doctest: +SKIP
>>> suite = resolve_suite("paper", seeds=1, solver_names=["zigzag", "aco"])
>>> rows = run_bench(suite, "bench_out", jobs=2)

Modules: :mod:`.suites` (what to run), :mod:`.runner` (the tasks and the driver),
:mod:`.executors` (in-process, process pool, Ray), :mod:`.pareto` (flags, aggregates),
:mod:`.report` (CSV, Markdown, plots).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

from ..errors import HtetranError
from .executors import make_executor
from .pareto import flag_rows
from .report import csv_text, markdown, pareto_png, plan_png_name
from .runner import COLUMNS, TIMING_COLUMNS, run_suite
from .suites import Suite, SuiteError, resolve_suite

__all__ = ["COLUMNS", "TIMING_COLUMNS", "Suite", "SuiteError", "machine_line", "resolve_suite",
           "run_bench"]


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
              progress: bool = True, command: str | None = None) -> list[dict]:
    """Run ``suite`` and write pareto.csv, pareto.md, pareto.png and plans/*.png into
    ``out_dir`` (all at once at the end; an existing folder keeps its other files).
    Returns the rows (one per run, :data:`COLUMNS`)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HtetranError(f"{out}: cannot create output folder ({exc.strerror})") from None
    if not out.is_dir():
        raise HtetranError(f"{out}: not a folder")
    ex = make_executor(executor, jobs, ray_address)
    started = _dt.datetime.now(_dt.UTC)
    try:
        rows, pngs = run_suite(suite, ex, render_dpi=plan_dpi if plots else None,
                               progress=progress)
        workers = ex.jobs
    finally:
        ex.close()
    flag_rows(rows)
    for row in rows:
        if row["run"] in pngs:
            row["plan_png"] = plan_png_name(row)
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
    scratch = Path(tempfile.mkdtemp(prefix=".bench-", dir=out))
    try:
        for name, data in files.items():
            (scratch / name).write_bytes(data)
        if plots:
            pareto_png(rows, scratch / "pareto.png")
            for row in rows:
                if row["run"] in pngs:
                    p = scratch / row["plan_png"]
                    p.parent.mkdir(parents=True, exist_ok=True)
                    p.write_bytes(pngs[row["run"]])
        for p in sorted(scratch.rglob("*")):
            if p.is_file():
                dest = out / p.relative_to(scratch)
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(p, dest)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return rows


def summary_lines(rows: Sequence[dict]) -> list[str]:
    failed = [r for r in rows if r.get("status") != "ok"]
    lines = [f"{len(rows) - len(failed)} of {len(rows)} runs ok"]
    if failed:
        lines[0] += f", {len(failed)} failed (errors in pareto.csv and pareto.md)"
    return lines
