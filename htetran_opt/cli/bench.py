"""``htetran-opt bench``: run a benchmark suite and write the Pareto tables and plots.

Suites: ``paper``, ``generated``, ``tsplib:DIR`` (or ``tsplib`` with ``--tsplib-dir``) or a
suite TOML file (format in the README, "Benchmarks"). Mistakes in the suite or the options
end with one line on stderr and exit code 2; a run that fails is recorded as failed in
pareto.csv and pareto.md and the others go on (exit code 0; ``--strict`` makes it 1).
"""

from __future__ import annotations

import shlex
import sys

from htetran_opt.bench.suites import DEFAULT_MAX_N, SuiteError, parse_solvers, tiling_seed_value
from htetran_opt.cli.options import add_command, add_quiet, add_time_limit
from htetran_opt.model.morphology import PROFILES


def add_parser(subparsers) -> None:
    """Add the ``bench`` subcommand to an argparse subparsers object."""
    p = add_command(subparsers, "bench", "run a benchmark suite: Pareto tables (md, csv) and plots",
                    "Run maps × solvers × seeds and write pareto.md (the paper's Tables 3 and "
                    "4 layout), pareto.csv (one row per run), pareto.png and plans/*.png.")
    p.add_argument("--suite", default="paper",
                   help="paper (default), generated, tsplib:DIR, or a suite .toml file")
    p.add_argument("--solvers", default=None,
                   help="comma-separated solvers or chains (default: the suite's)")
    p.add_argument("--objectives", default=None, metavar="NAMES",
                   help="comma-separated objectives to run every solver under (cost-weight, "
                        "time, energy, weighted:W; e.g. time,energy,weighted:0.25): the "
                        "energy-time front (default: the suite's, cost-weight)")
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds 0..N-1 (default: the suite's; built-in suites 3)")
    add_time_limit(p, None, "solver time limit per stage [s] (default: the suite's; built-in 10)")
    p.add_argument("--jobs", type=int, default=1, help="parallel workers (default 1)")
    p.add_argument("--executor", default="local", choices=("local", "ray"),
                   help="local process pool (default) or Ray")
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster address for --executor ray (default: start a local Ray)")
    p.add_argument("--out", default="bench_out", help="output folder (default: bench_out)")
    p.add_argument("--sizes", default=None,
                   help="generated suite: comma-separated tile counts (default 20,50,100)")
    p.add_argument("--tsplib-dir", default=None,
                   help="tsplib suite: folder of TSPLIB files (default: none)")
    p.add_argument("--max-n", type=int, default=DEFAULT_MAX_N,
                   help=f"tsplib suite: largest dimension taken (default {DEFAULT_MAX_N})")
    p.add_argument("--profile", default="paper", choices=PROFILES,
                   help="energy profile of the built-in map suites (default paper)")
    p.add_argument("--tiling-seed", default=None,
                   help="built-in map suites: 'run' (each run tiles with its own seed, as "
                        "'plan --seed'; the generated suite's default) or a fixed seed for "
                        "every run's tiling (the paper suite's default: 0, one tiling per map)")
    p.add_argument("--no-plots", action="store_true", help="skip pareto.png and plans/*.png")
    p.add_argument("--plan-dpi", type=int, default=80, help="plan png resolution (default 80)")
    p.add_argument("--strict", action="store_true", help="exit 1 when any run failed")
    add_quiet(p, "no progress bar")


def _sizes(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        sizes = [int(s) for s in text.split(",")]
    except ValueError:
        sizes = []
    if not sizes or any(s < 2 for s in sizes):
        raise SuiteError(f"--sizes: expected comma-separated tile counts >= 2, got {text!r}")
    return sizes


def run(args) -> int:
    """Run the ``bench`` subcommand; 0 on success, 2 on a user error (one line on stderr)."""
    from htetran_opt.bench import resolve_suite, run_bench, summary_lines
    from htetran_opt.errors import HtetranError

    try:
        if args.jobs < 1:
            raise SuiteError(f"--jobs: expected at least 1, got {args.jobs}")
        if args.time_limit is not None and not args.time_limit > 0:
            raise SuiteError(f"--time-limit: expected a positive number of seconds, "
                             f"got {args.time_limit}")
        if not 20 <= args.plan_dpi <= 300:
            raise SuiteError(f"--plan-dpi: expected 20..300, got {args.plan_dpi}")
        names = parse_solvers(args.solvers) if args.solvers is not None else None
        kw = {"solver_names": names, "seeds": args.seeds,
              "time_limit": args.time_limit if args.time_limit is not None else "default"}
        base = args.suite.split(":", 1)[0]
        if base in ("paper", "generated", "tsplib"):
            kw.update(sizes=_sizes(args.sizes), tsplib_dir=args.tsplib_dir, max_n=args.max_n,
                      profile=args.profile,
                      tiling_seed=("default" if args.tiling_seed is None else
                                   tiling_seed_value(args.tiling_seed, "--tiling-seed")))
        suite = resolve_suite(args.suite, **kw)
        if args.objectives is not None:
            from htetran_opt.bench.suites import with_objectives

            suite = with_objectives(suite, args.objectives.split(","))
        command = "htetran-opt " + " ".join(shlex.quote(a) for a in sys.argv[1:]) \
            if sys.argv and sys.argv[0].endswith("htetran-opt") else None
        command = getattr(args, "command_line", None) or command
        rows = run_bench(suite, args.out, executor=args.executor, jobs=args.jobs,
                         ray_address=args.ray_address, plots=not args.no_plots,
                         plan_dpi=args.plan_dpi, progress=not args.quiet, command=command)
    except HtetranError as exc:
        print(f"htetran-opt: error: {exc}", file=sys.stderr)
        return 2
    for line in summary_lines(rows):
        print(line)
    plans = any(r.plan_png for r in rows)
    print(f"wrote {args.out}/pareto.md, pareto.csv"
          + ("" if args.no_plots else ", pareto.png") + (", plans/*.png" if plans else ""))
    failed = any(not r.ok for r in rows)
    return 1 if (failed and args.strict) else 0
