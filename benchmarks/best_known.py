"""Best-known tours of the large benchmark instances of ``bench_tours.py``: long runs.

``--by lkh`` (dense instances only): LKH-3 (through elkai, the optional ``[lkh]`` extra,
non-commercial licence) with its default parameters (subgradient ascent on, ``MAX_TRIALS`` =
nodes) for ``--runs`` runs, or with any LKH parameter set by ``--lkh-param KEY=VALUE``
(repeatable; e.g. ``INITIAL_PERIOD=300`` to shorten the ascent, ``SUBGRADIENT=NO``,
``MAX_CANDIDATES=6``, ``MAX_TRIALS=3000``); the exact parameter text is recorded.
``--by ils``: the project's ``ils`` for ``--time-limit`` seconds
(dense or sparse; at 10,000 tiles no dense LKH fits in memory); ``--by nearest+2opt+oropt``:
that chain to its local optimum (on a sparse problem it prices any arc it needs on demand,
which the ILS's fixed arc table does not); ``--by lkh-parts`` (sparse instances): the
project's ``lkh`` solver by decomposition (``solvers.lkh_parts``: an initial order --
``--init nearest``, the sparse nearest neighbour; ``--init zigzag``, boustrophedon rows over
the tiles' coordinates, whose consecutive parts are blocks of rows; or ``--init ushape``, a
closed boustrophedon, up the left half of the tiles and down the right half, whose
consecutive parts are compact blocks and whose closing arc is short -- cut into
consecutive parts of ``--part-size`` nodes, each solved by LKH with its ends fixed, stitched)
for ``--time-limit`` seconds a pass, ``--passes`` times (each pass after the first starts
from the last tour turned by 0.618 of a part, so the new parts straddle the old boundaries), with
``--no-polish`` returning the stitched LKH tour untouched by ``ils``. Each records the tour cost
(exact, in the problem's own units), how it was produced and the time in
``benchmarks/results/best_known.json``: every run is kept, and ``best`` is the lowest, which
``bench_tours.py`` reads for its gaps.

    python benchmarks/best_known.py --by lkh --instances room1500-s0,room3000-s0 --time-limit 1500
    python benchmarks/best_known.py --by ils --instances room1500-s0,sparse10000-s0 --time-limit 600
    python benchmarks/best_known.py --by lkh-parts --instances sparse10000-s0 --part-size 2500 \
        --init ushape --passes 2 --no-polish --runs 1 --max-trials 1000 --time-limit 900
    python benchmarks/best_known.py --by lkh --instances room3000-s0 --runs 3 --time-limit 1500 \
        --lkh-param INITIAL_PERIOD=300 --lkh-param MAX_CANDIDATES=6 --lkh-param MAX_TRIALS=3000
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
import weakref
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FILE = HERE / "results" / "best_known.json"


def load() -> dict:
    return json.loads(FILE.read_text()) if FILE.exists() else {}


_FINGERPRINTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_RECORDED: dict = {}  # the file's (path, mtime, size) -> its contents, for look-ups only


def fingerprint(problem) -> str:
    """A digest of the instance's costs: the generators (tiling, energy model) change with the
    project, and a recorded tour only counts for the very instance it was found on. Hashed
    once per problem object (its arrays are read-only)."""
    if problem in _FINGERPRINTS:
        return _FINGERPRINTS[problem]
    h = hashlib.sha256()
    if hasattr(problem, "cost"):  # a dense Problem
        h.update(np.ascontiguousarray(problem.cost, dtype=float).tobytes())
    else:
        h.update(np.ascontiguousarray(problem.neighbours).tobytes())
        h.update(np.ascontiguousarray(problem.neighbour_cost, dtype=float).tobytes())
    _FINGERPRINTS[problem] = h.hexdigest()[:16]
    return _FINGERPRINTS[problem]


def record(problem, cost: float, how: dict) -> float:
    """Add a run's tour cost for ``problem``; returns its best known cost now."""
    data = load()
    key = fingerprint(problem)
    entry = data.get(problem.name)
    if entry is None or entry.get("fingerprint") != key:  # a new instance of that name
        entry = data[problem.name] = {"fingerprint": key, "runs": []}
    entry["runs"].append({"cost": float(cost), **how,
                          "recorded": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())})
    entry["best"] = min(r["cost"] for r in entry["runs"])
    FILE.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    _RECORDED.clear()  # a rewrite within the clock's resolution keeps mtime and size
    return entry["best"]


def _entry(problem) -> dict | None:
    """The recorded entry of ``problem`` (None when there is none, or it was found on another
    instance of the same name). The file is read again only when it changed on disk."""
    try:
        st = FILE.stat()
    except FileNotFoundError:
        return None
    stamp = (str(FILE), st.st_mtime_ns, st.st_size)
    if stamp not in _RECORDED:
        _RECORDED.clear()
        _RECORDED[stamp] = load()
    entry = _RECORDED[stamp].get(problem.name)
    if entry is None or entry.get("fingerprint") != fingerprint(problem):
        return None
    return entry


def best(problem) -> float | None:
    """The best known tour cost of ``problem`` (None when none is recorded for it, or the
    recorded one was found on another instance of the same name)."""
    entry = _entry(problem)
    return None if entry is None else entry["best"]


def _lkh_alone(run: dict) -> bool:
    """Whether a recorded run is LKH's own tour: ``by`` starting "LKH" (a long LKH-3 run, or
    LKH by decomposition) and not polished by ``ils``. The runs hold no structured field
    for this; ``by`` is the text :func:`main` writes."""
    return run["by"].startswith("LKH") and "polished by ils" not in run["by"]


def best_lkh(problem) -> float | None:
    """The best recorded cost of ``problem`` by an LKH run (:func:`_lkh_alone`), the
    reference independent of the project's ``ils``; None when there is none."""
    entry = _entry(problem)
    costs = [] if entry is None else [r["cost"] for r in entry["runs"] if _lkh_alone(r)]
    return min(costs) if costs else None


def instance(name: str):
    """``room<n>-s<seed>`` (dense, as ``bench_tours.room_problem``) or ``sparse<n>-s<seed>``
    (``bench_tours.sparse_room``)."""
    import bench_tours

    kind, seed = name.rsplit("-s", 1)
    if kind.startswith("room"):
        return bench_tours.room_problem(int(kind[4:]), int(seed))
    if kind.startswith("sparse"):
        return bench_tours.sparse_room(int(kind[6:]), int(seed))
    raise SystemExit(f"best_known: unknown instance {name!r} (expected room<n>-s<seed> or "
                     f"sparse<n>-s<seed>)")


def long_run(problem, solver: str, time_limit: float, seed: int):
    """``solver`` (``ils`` with ``time_limit``; a chain such as ``nearest+2opt+oropt`` runs to
    its local optimum)."""
    from solvers import solve
    from solvers.ils import warm

    warm()
    opts = {"time_limit": time_limit} if solver == "ils" else {}
    t0 = time.perf_counter()
    c0 = time.process_time()
    res = solve(problem, solver, seed=seed, **opts)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    limit = f" time_limit={time_limit:g}" if opts else ""
    return res.cost, f"{solver} seed={seed}{limit}", wall, cpu


def u_order(xy: np.ndarray, cell: float) -> np.ndarray:
    """A closed boustrophedon: the tiles left of the median x in rows along x from the lowest
    row up, then those right of it from the highest row down (``solvers.sweep.zigzag_rank``
    on each half), each half's first row swept in the direction (of the four) that makes the
    step between the halves plus the closing step shortest."""
    from solvers.sweep import zigzag_rank

    left = np.flatnonzero(xy[:, 0] < np.median(xy[:, 0]))
    right = np.setdiff1d(np.arange(len(xy)), left)
    best, best_gap = None, np.inf
    for fl in (1.0, -1.0):
        up = left[zigzag_rank(xy[left] * np.array([fl, 1.0]), cell)]
        for fr in (1.0, -1.0):  # y flipped: highest row first
            down = right[zigzag_rank(xy[right] * np.array([fr, -1.0]), cell)]
            gap = (np.hypot(*(xy[down[0]] - xy[up[-1]]))
                   + np.hypot(*(xy[up[0]] - xy[down[-1]])))
            if gap < best_gap:
                best, best_gap = np.concatenate([up, down]), gap
    return best


def long_lkh_parts(problem, time_limit: float, seed: int, init: str, passes: int = 1,
                   **opts):
    """The ``lkh`` solver by decomposition (``solvers.lkh_parts.lkh_sparse``) with ``opts``,
    from ``init`` (``nearest``: the solver's own sparse nearest; ``zigzag``: boustrophedon
    rows, grid spacing the median nearest-neighbour distance, as ``solvers.sweep``;
    ``ushape``: ``u_order``), for
    ``passes`` passes of ``time_limit`` seconds each: every pass after the first starts from
    the previous pass's tour turned by 0.618 of a part, so its parts straddle the previous
    boundaries (a closed tour only). The CPU time is this process's only (LKH runs in child
    processes)."""
    import solvers
    from solvers.ils import warm
    from solvers.lkh_parts import lkh_sparse
    from solvers.sweep import _cell, zigzag_rank

    solvers.check("lkh", time_limit=time_limit, seed=seed, **opts)
    if passes > 1 and (not problem.closed or problem.start is not None):
        raise SystemExit("best_known: --passes > 1 turns the tour, so needs a closed problem "
                         "without a fixed start")
    warm()
    t0 = time.perf_counter()
    c0 = time.process_time()
    order = None
    if init == "zigzag":
        order = tuple(int(v) for v in zigzag_rank(problem.coords, _cell(problem.coords, None)))
    elif init == "ushape":
        order = tuple(int(v) for v in u_order(problem.coords, _cell(problem.coords, None)))
    costs, messages = [], []
    n_parts = -(-problem.n // int(opts.get("part_size", 1000)))
    shift = round(0.618 * problem.n / n_parts)  # golden ratio: no two passes cut alike
    for k in range(passes):
        if k:
            order = tuple(int(v) for v in np.roll(np.asarray(order), -shift))
        # the solver itself: `solve` takes no init for lkh (its dense path would ignore it)
        res = lkh_sparse(problem, init=order, time_limit=time_limit,
                         rng=np.random.default_rng(seed + k), **opts)
        if not res.order:
            raise SystemExit(f"best_known: lkh-parts pass {k + 1} gave no tour: {res.message}")
        order = res.order
        costs.append(problem.cost_of(order))
        messages.append(f"pass {k + 1} ({time.perf_counter() - t0:.0f} s): {res.message}")
        print(f"  pass {k + 1}: {costs[-1]:.6g} ({time.perf_counter() - t0:.0f} s)", flush=True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    params = " ".join(f"{k}={v}" for k, v in {"seed": seed, "time_limit": time_limit,
                                               "init": init, "passes": passes,
                                               **opts}.items())
    return (costs[-1], f"lkh {params}; costs by pass {[round(c, 2) for c in costs]}; "
            + " | ".join(messages), wall, cpu)


def lkh_params(pairs: list[str]) -> str:
    """``KEY=VALUE`` strings as LKH parameter lines (``KEY = VALUE``); a pair without ``=``,
    or one setting what ``long_lkh`` sets itself, is refused."""
    own = {"RUNS", "SEED", "PROBLEM_FILE", "TOTAL_TIME_LIMIT"}
    lines = []
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key, value = key.strip().upper(), value.strip()
        if not sep or not key or not value:
            raise SystemExit(f"best_known: --lkh-param {pair!r} is not KEY=VALUE")
        if key in own:
            raise SystemExit(f"best_known: --lkh-param {key} is set by --runs/--seed/"
                             f"--time-limit, not here")
        lines.append(f"{key} = {value}\n")
    return "".join(lines)


def long_lkh(problem, runs: int, time_limit: float, seed: int, extra: str = ""):
    from solvers.closed_form import closed_form
    from solvers.lkh import MAX_INT_COST, lkh_problem_text, run_lkh
    from solvers.scaling import scale_to_int

    cf = closed_form(problem)
    sc = scale_to_int(cf.matrix, MAX_INT_COST)
    params = (f"RUNS = {runs}\nSEED = {seed}\nPROBLEM_FILE = :stdin:\n"
              f"TOTAL_TIME_LIMIT = {time_limit:.1f}\n" + extra)
    t0 = time.perf_counter()
    c0 = time.process_time()
    tour = run_lkh(params, lkh_problem_text(sc.ints, cf.symmetric))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    order = cf.decode(tour)
    return problem.cost_of(order), params.replace("\n", "; ").strip("; "), wall, cpu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--by", choices=("lkh", "lkh-parts", "ils", "nearest+2opt+oropt"),
                    default="lkh")
    ap.add_argument("--instances", default="room1500-s0,room3000-s0")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=1500.0,
                    help="lkh: its TOTAL_TIME_LIMIT (checked between trials, after the "
                         "ascent); lkh-parts: the solver's time limit per pass; ils: its "
                         "time limit")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--lkh-param", action="append", default=[], metavar="KEY=VALUE",
                    help="lkh: an extra LKH parameter (repeatable), e.g. INITIAL_PERIOD=300")
    ap.add_argument("--part-size", type=int, default=2500, help="lkh-parts: nodes per part")
    ap.add_argument("--max-trials", type=int, default=None, help="lkh-parts: LKH MAX_TRIALS "
                    "per part (default: the solver's size-chosen one)")
    ap.add_argument("--init", choices=("nearest", "zigzag", "ushape"), default="nearest",
                    help="lkh-parts: the order cut into parts")
    ap.add_argument("--passes", type=int, default=1,
                    help="lkh-parts: passes, each from the last tour turned by 0.618 of a part")
    ap.add_argument("--no-polish", action="store_true",
                    help="lkh-parts: return the stitched LKH tour, no ils polish")
    args = ap.parse_args(argv)
    extra = lkh_params(args.lkh_param)
    if extra and args.by != "lkh":
        ap.error("--lkh-param is for --by lkh only")
    for name in args.instances.split(","):
        p = instance(name)
        if args.by == "lkh":
            cost, params, wall, cpu = long_lkh(p, args.runs, args.time_limit, args.seed, extra)
            by = ("LKH-3 (elkai 2.0.1), " + ("default parameters but those in params"
                  if extra else "default parameters (subgradient ascent on)"))
        elif args.by == "lkh-parts":
            cost, params, wall, cpu = long_lkh_parts(
                p, args.time_limit, args.seed, args.init, args.passes, runs=args.runs,
                part_size=args.part_size, max_trials=args.max_trials,
                polish=not args.no_polish)
            by = ("LKH-3 (elkai 2.0.1) by the project's decomposition (solvers.lkh_parts), "
                  + ("no ils polish" if args.no_polish else "then polished by ils"))
        else:
            cost, params, wall, cpu = long_run(p, args.by, args.time_limit, args.seed)
            by = f"the project's {args.by}, one run"
        how = {"by": by,
               "params": params, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
               "command": "python benchmarks/best_known.py " + " ".join(argv or sys.argv[1:])}
        now = record(p, cost, how)
        print(f"{name}: {cost:.6g} in {wall:.0f} s wall / {cpu:.0f} s CPU (best known now "
              f"{now:.6g})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
