"""Benchmark of the rl-ppo policy beside the other solvers on generated validation tilesets.

Instances: ``htetran_opt.instances.random_tileset(1_000_000 + 1_000 * n + i, n)`` with the
paper's energy matrix (closed tours), i = 0 .. count - 1 for each size n. These seeds are
disjoint from the training pool (seed 0 stream) and the training validation set (10_000 + i).

Reference cost per instance: ``exact`` (CP-SAT) where it proves optimality within its time
limit (sizes up to ``--exact-max``), else the best cost any method found ("best known").

Methods: rl-ppo greedy (one tour, no rotations), sample (greedy + 16 samples, no rotations),
sample+aug (the default: 4 quarter turns x (greedy + 16 samples)), multistart+aug (greedy from
every tile, 4 turns), rl-ppo+oropt (default decoding polished by Or-opt), and aco, ortools
(1 s), lkh, zigzag, spiral, nearest+oropt. The baselines are cached in ``--cache`` (JSON) so the
policy can be re-measured after more training without re-running them.

Usage::

    python benchmarks/bench_rl.py --sizes 20:100,50:60,100:30 \
        --cache benchmarks/results/rl_baselines.json --out benchmarks/results/rl.md
    python benchmarks/bench_rl.py ... --part baselines   # only fill the cache
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from htetran_opt.instances import random_tileset
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.robot import load_robot
from solvers import Problem, Status, solve

BASELINES = [  # (label, solver, time limit, options)
    ("aco", "aco", None, {}),
    ("ortools 1 s", "ortools", 1.0, {}),
    ("lkh", "lkh", None, {}),
    ("zigzag", "zigzag", None, {}),
    ("spiral", "spiral", None, {}),
    ("nearest+oropt", "nearest+oropt", None, {}),
]
RL = [  # (label, solver, options); --weights replaces the weights of the rl-ppo rows only;
    # "samples" is left at the solver's default (64 per quarter turn) unless a row says so
    ("rl greedy", "rl-ppo", {"decode": "greedy", "augment": False}),
    ("rl sample", "rl-ppo", {"decode": "sample", "augment": False}),
    ("rl sample+aug", "rl-ppo", {"decode": "sample", "augment": True}),
    ("rl sample16+aug", "rl-ppo", {"decode": "sample", "samples": 16, "augment": True}),
    ("rl multistart+aug", "rl-ppo", {"decode": "multistart", "augment": True}),
    ("rl sample+aug +oropt", "rl-ppo+oropt", {"decode": "sample", "augment": True}),
    ("rl short run sample+aug", "rl-ppo", {"weights": "benchmarks/weights/rl_ppo_short.pt"}),
    ("rl-ppo-pure greedy", "rl-ppo-pure", {}),
    ("rl-ppo-pure sample+aug", "rl-ppo-pure", {"decode": "sample", "augment": True}),
]


def instance(n: int, i: int, model: EnergyModel) -> Problem:
    seed = 1_000_000 + 1_000 * n + i
    tiles = random_tileset(seed, n)
    return Problem(model.matrix(tiles), features=tiles.features(), name=f"tiles{n}-{i}")


def run_one(p: Problem, solver: str, limit, opts) -> dict:
    r = solve(p, solver, time_limit=limit, seed=0, **opts)
    return {"cost": r.cost, "time_s": r.wall_time_s, "optimal": r.status is Status.OPTIMAL}


def baselines(sizes, cache: dict, model, exact_max: int, exact_limit: float,
              exact_workers: int, base_labels=tuple(b[0] for b in BASELINES)):
    exact_opts = {"workers": exact_workers}
    for n, count in sizes:
        rows = cache.setdefault(str(n), [])
        if n <= exact_max:  # rows cached before exact was run at this size
            for i, row in enumerate(rows[:count]):
                if "exact" not in row:
                    row["exact"] = run_one(instance(n, i, model), "exact", exact_limit,
                                           exact_opts)
                    print(f"n={n} #{i}: exact {row['exact']['cost']:.2f} "
                          f"(optimal {row['exact']['optimal']})", file=sys.stderr, flush=True)
                    yield
        for i in range(len(rows), count):
            p = instance(n, i, model)
            row = {}
            if n <= exact_max:
                row["exact"] = run_one(p, "exact", exact_limit, exact_opts)
            for label, solver, limit, opts in BASELINES:
                if label in base_labels:
                    row[label] = run_one(p, solver, limit, opts)
            rows.append(row)
            print(f"n={n} #{i}: " + ", ".join(f"{k} {v['cost']:.2f}" for k, v in row.items()),
                  file=sys.stderr, flush=True)
            yield


def rl_runs(sizes, cache, model, weights, labels) -> dict:
    out = {}
    for n, count in sizes:
        rows = []
        for i in range(count):
            p = instance(n, i, model)
            extra = {} if weights is None else {"weights": weights}
            rows.append({label: run_one(p, solver, None,
                                        opts | (extra if solver.startswith("rl-ppo")
                                                and solver != "rl-ppo-pure"
                                                and "weights" not in opts else {}))
                         for label, solver, opts in RL if label in labels})
            print(f"n={n} #{i}: " + ", ".join(f"{k} {v['cost']:.2f}"
                                              for k, v in rows[-1].items()),
                  file=sys.stderr, flush=True)
        out[str(n)] = rows
    return out


def table(sizes, cache, rl) -> list[str]:
    lines = []
    for n, count in sizes:
        base = cache[str(n)][:count]
        pol = rl[str(n)]
        merged = [b | r for b, r in zip(base, pol, strict=True)]
        proven = sum(1 for m in merged if m.get("exact", {}).get("optimal"))
        ref = np.array([min(v["cost"] for v in m.values()) for m in merged])
        if proven == count:
            ref_note = f"exact optimum (all {count} proven)"
        else:
            ref_note = (f"best known (exact proved {proven}/{count}; else the best cost of "
                        f"any method)")
        aco = np.array([m["aco"]["cost"] for m in merged])
        lines += [f"### {n} tiles, {count} instances; gap to the {ref_note}", "",
                  "| method | mean gap % | worst gap % | mean cost vs aco % | mean time s |",
                  "|---|---:|---:|---:|---:|"]
        labels = sorted(merged[0], key=lambda k: k != "exact")  # exact first, then as run
        for label in labels:
            c = np.array([m[label]["cost"] for m in merged])
            t = np.array([m[label]["time_s"] for m in merged])
            g = 100 * (c / ref - 1)
            vs = 100 * np.mean(c / aco - 1)
            lines.append(f"| {label} | {g.mean():.2f} | {g.max():.2f} | {vs:+.2f} | "
                         f"{t.mean():.3f} |")
        lines.append("")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="20:100,50:60,100:30", help="n:count,...")
    ap.add_argument("--cache", default="benchmarks/results/rl_baselines.json")
    ap.add_argument("--out", default="benchmarks/results/rl.md")
    ap.add_argument("--part", choices=("all", "baselines"), default="all")
    ap.add_argument("--weights", default=None, help="rl-ppo checkpoint (default: shipped)")
    ap.add_argument("--exact-max", type=int, default=50, help="largest n given to exact")
    ap.add_argument("--exact-limit", type=float, default=60.0, help="exact time limit [s]")
    ap.add_argument("--exact-workers", type=int, default=2, help="exact's CP-SAT workers")
    ap.add_argument("--baselines", default=",".join(b[0] for b in BASELINES),
                    help="baseline labels to run (comma-separated; default all)")
    ap.add_argument("--rl", default=",".join(r[0] for r in RL),
                    help="RL rows to run (labels, comma-separated; default all)")
    args = ap.parse_args(argv)
    base_labels = tuple(v.strip() for v in args.baselines.split(",") if v.strip())
    rl_labels = tuple(v.strip() for v in args.rl.split(",") if v.strip())
    unknown = sorted(set(base_labels) - {b[0] for b in BASELINES}
                     | set(rl_labels) - {r[0] for r in RL})
    if unknown:
        ap.error(f"unknown labels: {', '.join(unknown)}")
    sizes = [tuple(int(v) for v in s.split(":")) for s in args.sizes.split(",")]
    model = EnergyModel.build(load_robot(), "paper")
    cache_path = Path(args.cache)
    cache = json.loads(cache_path.read_text()) if cache_path.is_file() else {}
    t0 = time.perf_counter()
    for _ in baselines(sizes, cache, model, args.exact_max, args.exact_limit,
                       args.exact_workers, base_labels):
        cache_path.parent.mkdir(parents=True, exist_ok=True)
        cache_path.write_text(json.dumps(cache))
    if args.part == "baselines":
        return 0
    rl = rl_runs(sizes, cache, model, args.weights, rl_labels)
    cmd = "python benchmarks/bench_rl.py " + " ".join(argv if argv is not None else sys.argv[1:])
    head = [
        "# rl-ppo benchmark",
        "",
        f"Command: `{cmd}` ({time.perf_counter() - t0:.0f} s; baselines from the cache).",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} shared "
        "CPU cores, torch on 1 thread; times are wall-clock under whatever else ran.",
        "",
    ]
    Path(args.out).write_text("\n".join(head + table(sizes, cache, rl)) + "\n")
    print(Path(args.out).read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
