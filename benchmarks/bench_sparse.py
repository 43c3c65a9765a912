"""Sparse solvers at scale: wall time and peak memory of sparse chains, dense beside them.

Random points in a square of side sqrt(n) metres (one node per m^2); arc i -> j costs the
distance times (1 + asym * w[j]) for a fixed random w in [0, 1) (asym = 0: symmetric
Euclidean; asym > 0: asymmetric). Candidate lists: the k nearest points (scipy cKDTree).
Every case runs in a fresh child process, so ``peak RSS`` is that process's high-water mark
(``resource.getrusage``: interpreter, numpy and scipy included; ``base`` is the RSS before
the problem was built). ``lists s`` is building the lists and the ``SparseProblem``;
``dense`` rows price all n^2 arcs (``SparseProblem.to_dense``) and run the same chain on the
matrix. Costs are the tours' exact costs; the gap column is against the best cost of the same
instance in the table; ``pair_cost calls`` counts the pairs the solve priced (dense: the
final cost check only).

    python benchmarks/bench_sparse.py --out benchmarks/results/sparse.md

A ``## Notes`` section already in the output file is kept below the new table.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_case(case: dict) -> dict:
    """One case, in this process: build the instance, solve, report."""
    import numpy as np
    from scipy.spatial import cKDTree

    from solvers import SparseProblem, solve

    base = _rss_mb()
    n, k, asym = case["n"], case["k"], case["asym"]
    rng = np.random.default_rng(case["seed"])
    xy = rng.random((n, 2)) * np.sqrt(n)
    w = rng.random(n)

    calls = [0]

    def pair_cost(src, dst):
        calls[0] += len(src)
        d = np.hypot(xy[src, 0] - xy[dst, 0], xy[src, 1] - xy[dst, 1])
        return d * (1.0 + asym * w[dst]) if asym else d

    t0 = time.perf_counter()
    _, nb = cKDTree(xy).query(xy, k=k + 1)
    nb = nb[:, 1:]
    nc = pair_cost(np.repeat(np.arange(n), k), nb.ravel()).reshape(n, k)
    sp = SparseProblem(nb, nc, pair_cost, closed=case["closed"], start=0, features=xy)
    t_lists = time.perf_counter() - t0
    problem = sp
    t_dense = 0.0
    if case["dense"]:
        t0 = time.perf_counter()
        problem = sp.to_dense()
        t_dense = time.perf_counter() - t0
    opts = {}
    if case.get("time_limit"):
        opts["time_limit"] = case["time_limit"]
    calls[0] = 0
    t0 = time.perf_counter()
    res = solve(problem, case["chain"], seed=0, **opts)
    t_solve = time.perf_counter() - t0
    pairs = calls[0]
    assert abs(sp.cost_of(res.order) - res.cost) <= 1e-9 * res.cost
    return {**case, "cost": res.cost, "lists_s": t_lists, "dense_s": t_dense,
            "solve_s": t_solve, "pairs": pairs, "peak_mb": _rss_mb(), "base_mb": base,
            "status": res.status.value}


def child(case: dict) -> dict:
    out = subprocess.run([sys.executable, __file__, "--case", json.dumps(case)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2500, 10000])
    ap.add_argument("--ks", type=int, nargs="+", default=[10, 16])
    ap.add_argument("--asym", type=float, nargs="+", default=[0.0, 0.3])
    ap.add_argument("--dense-max", type=int, default=2500,
                    help="also run the dense chain up to this n")
    ap.add_argument("--ortools", type=float, default=30.0,
                    help="seconds of sparse OR-Tools after nearest+oropt at the largest n, "
                         "smallest k, first asym (0: skip)")
    ap.add_argument("--ils", type=float, default=10.0,
                    help="seconds of the compiled ILS on every sparse instance (0: skip); its "
                         "solve time includes pricing its arc table and numba's start-up in "
                         "the fresh process")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--open", action="store_true", help="open paths from node 0 (default: "
                                                        "closed tours from node 0)")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--case", type=str, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.case:
        print(json.dumps(run_case(json.loads(args.case))))
        return

    rows = []
    for n in args.sizes:
        for asym in args.asym:
            cases = []
            for k in args.ks:
                for chain in ("nearest+oropt", "nearest+2opt+oropt"):
                    cases.append(dict(n=n, k=k, asym=asym, chain=chain, dense=False))
                if args.ils:
                    cases.append(dict(n=n, k=k, asym=asym, chain="ils", dense=False,
                                      time_limit=args.ils))
            if n <= args.dense_max:
                for chain in ("nearest+oropt", "nearest+2opt+oropt"):
                    cases.append(dict(n=n, k=None, asym=asym, chain=chain, dense=True))
            if args.ortools and n == max(args.sizes) and asym == args.asym[0]:
                cases.append(dict(n=n, k=min(args.ks), asym=asym, dense=False,
                                  chain="nearest+oropt+ortools", time_limit=args.ortools))
            done = []
            for c in cases:
                c.update(seed=args.seed, closed=not args.open)
                if c["dense"]:
                    c["k"] = min(args.ks)  # lists are built (and unused) for the same instance
                r = child(c)
                done.append(r)
                print(f"n={n} asym={asym} {'dense' if c['dense'] else 'k=' + str(c['k'])} "
                      f"{c['chain']}: cost {r['cost']:.2f}, solve {r['solve_s']:.2f} s, peak "
                      f"{r['peak_mb']:.0f} MB", flush=True)
            best = min(r["cost"] for r in done)
            for r in done:
                r["gap"] = 100.0 * (r["cost"] - best) / best
            rows += done

    lines = ["# Sparse solvers benchmark", "",
             f"Command: `python benchmarks/bench_sparse.py {' '.join(argv or sys.argv[1:])}`",
             "",
             f"Machine: shared 2-core CPU, no GPU, Python {platform.python_version()}; wall "
             f"times are from a loaded machine (+-25 %). Instances: random points, one per m^2, "
             f"{'open paths' if args.open else 'closed tours'} from node 0, seed {args.seed}; "
             f"arc i -> j = distance x (1 + asym w[j]). Each row is a fresh process: peak RSS is "
             f"its high-water mark, base its RSS before the instance was built.", "",
             "| n | asym | problem | chain | cost | gap % | lists s | dense matrix s | solve s "
             "| total s | pair_cost calls (M pairs) | peak RSS MB | base MB |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        kind = "dense" if r["dense"] else f"sparse k={r['k']}"
        chain = r["chain"] + (f" ({r['time_limit']:.0f} s)" if r.get("time_limit") else "")
        total = r["lists_s"] + r["dense_s"] + r["solve_s"]
        lines.append(
            f"| {r['n']} | {r['asym']} | {kind} | {chain} | {r['cost']:.2f} | {r['gap']:.2f} | "
            f"{r['lists_s']:.2f} | {r['dense_s']:.2f} | {r['solve_s']:.2f} | {total:.2f} | "
            f"{r['pairs'] / 1e6:.2f} | {r['peak_mb']:.0f} | {r['base_mb']:.0f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        if args.out.exists() and "\n## Notes" in args.out.read_text():  # keep hand notes
            text += "\n## Notes" + args.out.read_text().split("\n## Notes", 1)[1]
        args.out.write_text(text)


if __name__ == "__main__":
    main()
