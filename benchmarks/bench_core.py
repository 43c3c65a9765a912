"""Time tiling (backtracking, CP-SAT, coverage) and cost-matrix construction.

Instances: for each n, a random room (``instances.random_room``) and, for the exact tilers,
the same room restricted to the wedges its coverage tiling covers (tileable by construction).

    python benchmarks/bench_core.py --sizes 100,1000,5000 --seed 0 --out benchmarks/results/core.md
"""

from __future__ import annotations

import argparse
import platform
import sys
import time

import numpy as np

from htetran_opt.bench import measure
from htetran_opt.errors import TilingError
from htetran_opt.instances import random_room
from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.robot import load_robot
from htetran_opt.tiling import tile_backtrack, tile_coverage, tile_cpsat
from htetran_opt.tiling.waypoints import tiles_from_tiling


def timed(fn):
    return measure.timed(fn, catch=(TilingError,))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100,1000,5000")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpsat-limit", type=float, default=30.0)
    ap.add_argument("--backtrack-steps", type=int, default=200_000)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    robot = load_robot()
    model = {p: EnergyModel.build(robot, p) for p in ("paper", "kinematic")}
    rows = []
    for n in (int(s) for s in args.sizes.split(",")):
        ws = random_room(args.seed, n, robot.cell_size_m)
        cov, t_cov, _ = timed(lambda ws=ws: tile_coverage(ws))
        covered = np.zeros(ws.free.size, bool)
        covered[cov.wedges.ravel()] = True
        exact_ws = Workspace(covered.reshape(ws.free.shape), ws.cell_size_m)
        bt, t_bt, e_bt = timed(lambda w=exact_ws: tile_backtrack(w, max_steps=args.backtrack_steps))
        cp, t_cp, e_cp = timed(lambda w=exact_ws: tile_cpsat(
            w, time_limit=args.cpsat_limit, shape_weight=0, heading_weight=0))
        opt, t_opt, e_opt = (None, 0.0, "skipped (> 1000 tiles)") if n > 1000 else timed(
            lambda w=exact_ws: tile_cpsat(w, time_limit=args.cpsat_limit))
        tiles = tiles_from_tiling(cov)
        t0 = time.perf_counter()
        model["paper"].matrix(tiles)
        t_mat = time.perf_counter() - t0
        t0 = time.perf_counter()
        model["kinematic"].matrix(tiles)
        t_mat_k = time.perf_counter() - t0
        rows.append({
            "n": n, "free_wedges": ws.n_free, "coverage_tiles": len(cov),
            "coverage_share": cov.n_covered / ws.n_free, "t_coverage": t_cov,
            "exact_tiles": exact_ws.n_free // 4,
            "t_backtrack": t_bt, "backtrack": "ok" if bt else e_bt,
            "t_cpsat": t_cp, "cpsat": "ok" if cp else e_cp,
            "t_cpsat_opt": t_opt, "cpsat_opt": (
                f"ok, {opt.stats['status']}, shape/heading changes {opt.stats['objective']:.0f}"
                if opt else e_opt),
            "t_matrix_paper": t_mat, "t_matrix_kinematic": t_mat_k,
        })
        print(rows[-1], file=sys.stderr)
    lines = [
        "# Core timings: tiling and cost matrix",
        "",
        f"Command: `python benchmarks/bench_core.py --sizes {args.sizes} --seed {args.seed}`",
        f"Machine: {platform.machine()}, 2 cores shared with other work, Python "
        f"{platform.python_version()}. CP-SAT limits are deterministic time (--cpsat-limit "
        f"{args.cpsat_limit}); the optimising tiler minimises shape and heading changes.",
        "",
        "| n (room size) | free wedges | coverage tiles (share) | coverage [s] | exact tiles "
        "| backtrack [s] | CP-SAT exact cover [s] | CP-SAT optimising [s] | matrix paper [s] "
        "| matrix kinematic [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        bt = f"{r['t_backtrack']:.2f}" + ("" if r["backtrack"] == "ok" else " (failed)")
        cp = f"{r['t_cpsat']:.2f}" + ("" if r["cpsat"] == "ok" else " (failed)")
        op = f"{r['t_cpsat_opt']:.2f} ({r['cpsat_opt']})"
        lines.append(
            f"| {r['n']} | {r['free_wedges']} | {r['coverage_tiles']} "
            f"({100 * r['coverage_share']:.1f} %) | {r['t_coverage']:.2f} | {r['exact_tiles']} "
            f"| {bt} | {cp} | {op} | {r['t_matrix_paper']:.2f} | {r['t_matrix_kinematic']:.2f} |")
    fails = [(r["n"], k, r[k]) for r in rows for k in ("backtrack", "cpsat") if r[k] != "ok"]
    if fails:
        lines += ["", "Failures:"] + [f"- n={n} {k}: {msg}" for n, k, msg in fails]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
