"""Planning time of `htetran-opt plan` on generated office floors and built-in maps, wall and
CPU per stage.

Each map runs in a fresh child process, exactly as the command line runs it (the same parser,
defaults and writers; compiled solvers and the lattice tables come from their disk caches as
in a user's later runs; ``--cold`` gives the child an empty lattice cache folder, as a first
run on a machine): ``htetran-opt plan MAP --out DIR --quiet`` plus ``--export csv`` unless
``--no-export``. A floor is ``instances.office_floor(seed, N)`` for each seed and size, saved
as a ``.npy`` wedge mask; ``--maps`` adds built-in maps by name. Each stage's wall and CPU
time (user + system, all threads) is taken at the command's own progress steps; the regions'
steps are summed per kind. The second table gives what the plan is: tiles, the tiling's
shape/heading changes (the CP-SAT tiler's objective, recounted from the tiles: 4 per
neighbouring wedge pair of different shapes + 1 per pair of different headings) and the tour
cost with the solver's status.

    python benchmarks/bench_planning_time.py --sizes 1500,7500 --seed 0 \
        --out benchmarks/results/planning_time.md
    python benchmarks/bench_planning_time.py --maps scenario1,scenario2,testbed \
        --sizes 50,100 --seed 0,9,11 --no-export

The issue 10 targets: 1,500-2,500 tiles plan and export in < 60 s, 10,000 tiles < 180 s;
issue 12: the default plan of rooms of <= 100 tiles in <= 10 s.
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


def tiling_changes(tiling) -> int:
    """The CP-SAT tiler's objective of a tiling, recounted from its tiles."""
    import numpy as np

    from htetran_opt.tiling.cpsat import _neighbour_pairs

    ws = tiling.workspace
    owner = np.full(ws.free.size, -1, dtype=np.int64)
    owner[np.asarray(tiling.wedges, dtype=np.int64)] = np.arange(len(tiling))[:, None]
    a, b = _neighbour_pairs(ws.free, ws.free.shape[1])
    oa, ob = owner[a], owner[b]
    both = (oa >= 0) & (ob >= 0)
    oa, ob = oa[both], ob[both]
    heading = np.asarray(tiling.wedges, dtype=np.int64)[:, 1] % 4
    return int(4 * (tiling.morph[oa] != tiling.morph[ob]).sum()
               + (heading[oa] != heading[ob]).sum())


def run_child(map_path: str, out_dir: str, export: bool) -> dict:
    """In this (child) process: the ``plan`` command on the map, timed per step."""
    from htetran_opt.cli import interrupts
    from htetran_opt.cli import plan as plan_cli
    from htetran_opt.cli.main import build_parser
    from htetran_opt.planning import pipeline

    tilings = []
    tile = pipeline.tile

    def recorded_tile(*a, **k):  # the tiling as the pipeline made it (before any tile left out)
        tilings.append(tile(*a, **k))
        return tilings[-1]

    pipeline.tile = recorded_tile
    solves = []
    solve = pipeline.solvers.solve

    def recorded_solve(problem, spec, *a, **k):  # each default-solver run's status
        result = solve(problem, spec, *a, **k)
        if spec == "auto":
            solves.append(result.status)
        return result

    pipeline.solvers.solve = recorded_solve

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
    regions = [r.get("method", "?") for r in tilings[0].stats.get("regions", [])]
    status = sorted({r["solver_result"]["status"] for r in doc["regions"]})
    return {"rc": rc, "wall": wall, "cpu": cpu, "steps": clock.steps, "tiles": len(doc["tiles"]),
            "regions": len(doc["regions"]), "unreachable": len(doc["unreachable_tiles"]),
            "moves": len(doc["moves"]), "solver": doc["solver"], "files": sizes,
            "covered": doc["covered_wedges"], "free": doc["free_wedges"],
            "changes": tiling_changes(tilings[0]), "tilers": regions,
            "cost": doc["cost"]["total"], "tour_status": status, "auto_status": solves}


def stage_of(step: str) -> str:
    for prefix, stage in STAGES:
        if step.startswith(prefix):
            return stage
    return step


def measure_size(n: int, seed: int, export: bool, cold: bool = False) -> dict:
    """Generate the floor, then plan it in a child process."""
    import numpy as np

    from htetran_opt.instances import office_floor
    from htetran_opt.model.robot import load_robot

    ws = office_floor(seed, n, load_robot().cell_size_m)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"office{n}.npy"
        np.save(path, ws.free.astype(np.uint8))
        row = measure_map(str(path), f"office_floor({seed}, {n})", export, cold)
    row.update(cells=int(ws.free.all(axis=2).sum()))
    return row


def measure_map(spec: str, label: str, export: bool, cold: bool = False) -> dict:
    """Plan a map (a built-in name or a file) in a child process."""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ)
        if cold:  # an empty lattice table cache: the child builds the tables
            env["HTETRAN_OPT_CACHE_DIR"] = str(Path(tmp) / "cache")
        t0 = time.perf_counter()
        cmd = [sys.executable, __file__, "--child", spec, str(Path(tmp) / "out"),
               "1" if export else "0"]
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        outer = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{label}: child failed: {proc.stderr.strip()}")
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    row.update(label=label, process_wall=outer)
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
        lines.append(f"| {r['label']} | {r['tiles']} | " + " | ".join(cells)
                     + f" | **{r['wall']:.1f}** / {r['cpu']:.1f} | {r['process_wall']:.1f} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1500,7500",
                    help="office_floor sizes (its n_tiles argument), comma-separated ('' for "
                         "none)")
    ap.add_argument("--seed", default="0", help="office_floor seeds, comma-separated: every "
                    "size with every seed")
    ap.add_argument("--maps", default="", help="built-in maps (or map files) to plan too, "
                    "comma-separated")
    ap.add_argument("--cold", action="store_true",
                    help="each child starts with an empty lattice table cache")
    ap.add_argument("--no-export", action="store_true", help="plan.json and plan.png only")
    ap.add_argument("--out", default=None, help="write the result (Markdown) here")
    args = ap.parse_args()
    export = not args.no_export
    seeds = [int(v) for v in args.seed.split(",") if v]
    load0 = os.getloadavg()
    rows = []
    for spec in (m for m in args.maps.split(",") if m):
        rows.append(measure_map(spec, spec, export, args.cold))
        print(table(rows[-1:])[-1], file=sys.stderr, flush=True)
    for n in (int(s) for s in args.sizes.split(",") if s):
        for seed in seeds:
            rows.append(measure_size(n, seed, export, args.cold))
            print(table(rows[-1:])[-1], file=sys.stderr, flush=True)
    load = os.getloadavg()
    lines = [
        "# Planning time (issues 10 and 12)", "",
        "    " + measure.recorded_command("bench_planning_time.py", sys.argv[1:]), "",
        f"`htetran-opt plan MAP{' --export csv' if export else ''}` with the default settings "
        "in a fresh process per map, MAP a built-in map or `instances.office_floor(SEED, N)` "
        "as a `.npy` wedge mask; lattice tables "
        f"{'built in each process (empty cache)' if args.cold else 'from the disk cache'}. "
        "Each cell: **wall / CPU** seconds (CPU = user + system of all "
        "threads); `total`: the command from parsing to the last file written; `process`: the "
        "child process's wall time including Python's start-up and imports.", "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores, Python "
        f"{platform.python_version()}; load average before the run {load0[0]:.1f}, after it "
        f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min): with a load above the "
        "core count the wall times include waiting for a core; the CPU times do not.", "",
        *table(rows), "",
        "| map | tiles (unreachable) | covered / free wedges | tilers | tiling changes | "
        "regions | moves | auto on the matrix | tour cost as planned (status) | files [MB] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        files = ", ".join(f"{k} {v / 1e6:.1f}" for k, v in sorted(r["files"].items()))
        lines.append(f"| {r['label']} | {r['tiles']} ({r['unreachable']}) | {r['covered']} / "
                     f"{r['free']} | {', '.join(r['tilers'])} | {r['changes']} | {r['regions']} "
                     f"| {r['moves']} | {', '.join(r['auto_status'])} "
                     f"| {r['cost']:.3f} ({', '.join(r['tour_status'])}) "
                     f"| {files} |")
    measure.emit(lines, args.out)


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        print(json.dumps(run_child(sys.argv[2], sys.argv[3], sys.argv[4] == "1")))
    else:
        main()
