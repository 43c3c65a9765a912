"""``htetran-opt tsp FILE``: solve a TSPLIB file with any registered solver or chain.

``--json`` prints one object with ``cost``, ``order``, ``status``, ``lower_bound`` (or null)
and ``wall_time_s`` (plus ``solver``, ``gap`` and ``message``). Solver options go through
``--option KEY=VALUE`` (the value is read as JSON when it parses, else as a string).
``--out FILE.tour`` writes the order as a TSPLIB TOUR file (``solvers.tsplib.format_tour``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import solvers
from htetran_opt.cli.options import add_command, add_seed, add_time_limit, parse_pairs
from htetran_opt.files.outdir import write_all
from solvers.tsplib import format_tour, read_tsplib

DEFAULT_SOLVER = "nearest+2opt+oropt"


def add_parser(subparsers) -> None:
    """Add the ``tsp`` subcommand to an argparse subparsers object."""
    p = add_command(subparsers, "tsp", "solve a TSPLIB .tsp/.atsp file",
                    "Solve a TSPLIB TSP or ATSP file with a registered solver or chain "
                    "(see 'htetran-opt solvers').")
    p.add_argument("file", help="TSPLIB file (TSP or ATSP)")
    p.add_argument("--solver", default=DEFAULT_SOLVER,
                   help=f"solver or chain like 'aco+oropt' (default {DEFAULT_SOLVER})")
    add_time_limit(p, None, "time limit per stage [s] (default: each solver's own)")
    add_seed(p)
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="solver option, repeatable (e.g. --option runs=1)")
    p.add_argument("--open", action="store_true", help="open path instead of a closed tour")
    p.add_argument("--start", type=int, default=None,
                   help="fixed first node (0-based; default: none)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", default=None, metavar="FILE.tour",
                   help="write the tour as a TSPLIB TOUR file (1-based nodes; default: none)")


def _options(pairs: list[str]) -> dict:
    return parse_pairs(pairs, "--option")


def run(args) -> int:
    """Run the ``tsp`` subcommand; 0 on success, 2 on a user error (one line on stderr)."""
    try:
        inst = read_tsplib(args.file)
        problem = inst.problem
        if args.open or args.start is not None:
            problem = solvers.Problem(problem.cost, closed=not args.open, start=args.start,
                                      features=problem.features, name=problem.name)
        result = solvers.solve(problem, args.solver, time_limit=args.time_limit,
                               seed=args.seed, **_options(args.option))
        if args.out is not None:
            text = format_tour(result.order, Path(args.out).name,
                               f"{inst.name} by {result.solver}, cost {result.cost:.10g}")
            out = Path(args.out)
            write_all(out.parent, {out.name: lambda p: p.write_text(text)})
    except solvers.SolverError as exc:
        print(f"htetran-opt: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        d = result.to_dict()
        keys = ("cost", "order", "status", "lower_bound", "wall_time_s", "gap", "solver",
                "message")
        print(json.dumps({k: d[k] for k in keys}))
        return 0
    lb = "none" if result.lower_bound is None else f"{result.lower_bound:.10g}"
    gap = "" if result.gap is None else f" (gap {100 * result.gap:.3f} %)"
    print(f"{inst.name}: {inst.type}, n = {inst.dimension}, {inst.edge_weight_type}")
    print(f"solver       {result.solver}")
    print(f"status       {result.status.value}")
    print(f"cost         {result.cost:.10g}")
    print(f"lower bound  {lb}{gap}")
    print(f"wall time    {result.wall_time_s:.3f} s")
    if result.message:
        print(f"message      {result.message}")
    print("order        " + " ".join(str(v) for v in result.order))
    return 0
