"""Planning time of `htetran-opt plan` on generated office floors, wall and CPU per stage.

Each floor runs in a fresh child process, exactly as the command line runs it (the same
parser, defaults and writers; the lattice tables and compiled solvers are built in that
process, as a user's first run builds them): ``htetran-opt plan MAP --out DIR --quiet`` plus
``--export csv`` unless ``--no-export``. The floor is ``instances.office_floor(seed, N)``
saved as a ``.npy`` wedge mask. Each stage's wall and CPU time (user + system, all threads) is
taken at the command's own progress steps; the regions' steps are summed per kind.

    python benchmarks/bench_planning_time.py --sizes 1500,7500 --seed 0 \
        --out benchmarks/results/planning_time.md

The issue's targets: 1,500-2,500 tiles plan and export in < 60 s, 10,000 tiles < 180 s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from htetran_opt.bench import measure

#: Progress steps summed into one stage (the regions' steps), by their first word(s).
STAGES = (("reading map", "map"), ("tiling", "tiling"), ("motion lattice", "motion lattice"),
          ("costs", "costs"), ("tour", "tour"), ("moves", "tour moves"),
          ("trajectory", "trajectory"), ("writing", "plan.json, plan.png, export"))


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


class StageClock:
    """A stand-in for the command line's progress printer: wall and CPU time of each step."""

    def __init__(self):
        self.steps: list[tuple[str, float, float]] = []
        self._open = None

    def __call__(self, name: str) -> None:
        self.finish()
        self._open = (name, time.perf_counter(), _cpu())

    def finish(self, failed: bool = False) -> None:
        if self._open is not None:
            name, w, c = self._open
            self.steps.append((name, time.perf_counter() - w, _cpu() - c))
        self._open = None


def run_child(map_path: str, out_dir: str, export: bool) -> dict:
    """In this (child) process: the ``plan`` command on the map, timed per step."""
    from htetran_opt.cli import interrupts
    from htetran_opt.cli import plan as plan_cli
    from htetran_opt.cli.main import build_parser

    argv = ["plan", map_path, "--out", out_dir, "--quiet"] + (["--export", "csv"] if export
                                                               else [])
    w0, c0 = time.perf_counter(), _cpu()
    args = build_parser().parse_args(argv)
    args.progress = clock = StageClock()
    with interrupts.installed():
        rc = plan_cli.run(args)
    clock.finish()
    wall, cpu = time.perf_counter() - w0, _cpu() - c0
    doc = json.loads((Path(out_dir) / "plan.json").read_text())
    sizes = {p.name: p.stat().st_size for p in Path(out_dir).iterdir()}
    return {"rc": rc, "wall": wall, "cpu": cpu, "steps": clock.steps, "tiles": len(doc["tiles"]),
            "regions": len(doc["regions"]), "unreachable": len(doc["unreachable_tiles"]),
            "moves": len(doc["moves"]), "solver": doc["solver"], "files": sizes}


def stage_of(step: str) -> str:
    for prefix, stage in STAGES:
        if step.startswith(prefix):
            return stage
    return step


def measure_size(n: int, seed: int, export: bool) -> dict:
    """Generate the floor, then plan it in a child process."""
    import numpy as np

    from htetran_opt.instances import office_floor
    from htetran_opt.model.robot import load_robot

    ws = office_floor(seed, n, load_robot().cell_size_m)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"office{n}.npy"
        np.save(path, ws.free.astype(np.uint8))
        t0 = time.perf_counter()
        cmd = [sys.executable, __file__, "--child", str(path), str(Path(tmp) / "out"),
               "1" if export else "0"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        outer = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"office_floor({seed}, {n}): child failed: {proc.stderr.strip()}")
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    row.update(n=n, seed=seed, process_wall=outer, cells=int(ws.free.all(axis=2).sum()))
    return row


def table(rows: list[dict]) -> list[str]:
    stages = [s for _, s in STAGES]
    head = "| floor | tiles | " + " | ".join(stages) + " | total | process |"
    lines = [head, "|" + "---|" * (len(stages) + 4)]
    for r in rows:
        per = {}
        for name, w, c in r["steps"]:
            a, b = per.get(stage_of(name), (0.0, 0.0))
            per[stage_of(name)] = (a + w, b + c)
        cells = [f"{per[s][0]:.1f} / {per[s][1]:.1f}" if s in per else "-" for s in stages]
        lines.append(f"| office_floor({r['seed']}, {r['n']}) | {r['tiles']} | " + " | ".join(cells)
                     + f" | **{r['wall']:.1f}** / {r['cpu']:.1f} | {r['process_wall']:.1f} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1500,7500",
                    help="office_floor sizes (its n_tiles argument), comma-separated")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-export", action="store_true", help="plan.json and plan.png only")
    ap.add_argument("--out", default=None, help="write the result (Markdown) here")
    args = ap.parse_args()
    export = not args.no_export
    rows = []
    for n in (int(s) for s in args.sizes.split(",") if s):
        rows.append(measure_size(n, args.seed, export))
        print(table(rows[-1:])[-1], file=sys.stderr, flush=True)
    load = os.getloadavg()
    lines = [
        "# Planning time on office floors (issue 10)", "",
        "    " + measure.recorded_command("bench_planning_time.py", sys.argv[1:]), "",
        f"`htetran-opt plan MAP{' --export csv' if export else ''}` with the default settings "
        f"in a fresh process per floor, MAP = `instances.office_floor({args.seed}, N)` as a "
        "`.npy` wedge mask. Each cell: **wall / CPU** seconds (CPU = user + system of all "
        "threads); `total`: the command from parsing to the last file written; `process`: the "
        "child process's wall time including Python's start-up and imports.", "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores, Python "
        f"{platform.python_version()}; load average after the run {load[0]:.1f} / {load[1]:.1f} "
        f"/ {load[2]:.1f} (1 / 5 / 15 min): with a load above the core count the wall times "
        "include waiting for a core; the CPU times do not.", "",
        *table(rows), "",
        "| floor | tiles (unreachable) | regions | moves | solver | files [MB] |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        files = ", ".join(f"{k} {v / 1e6:.1f}" for k, v in sorted(r["files"].items()))
        lines.append(f"| office_floor({args.seed}, {r['n']}) | {r['tiles']} ({r['unreachable']}) "
                     f"| {r['regions']} | {r['moves']} | {r['solver']} | {files} |")
    measure.emit(lines, args.out)


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        print(json.dumps(run_child(sys.argv[2], sys.argv[3], sys.argv[4] == "1")))
    else:
        main()
