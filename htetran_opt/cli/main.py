"""The ``htetran-opt`` command line: a thin layer over the library.

User mistakes (bad maps, files, names, values) end with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time

import solvers
from htetran_opt import __version__
from htetran_opt.cli import logs
from htetran_opt.errors import HtetranError
from solvers import stop

USER_ERRORS: tuple[type[BaseException], ...] = (HtetranError, solvers.SolverError)
try:  # the trajectory package has its own root exception
    from trajectories.errors import TrajectoryError

    USER_ERRORS += (TrajectoryError,)
except ImportError:  # pragma: no cover - the package ships with this one
    pass


class Progress:
    """Step lines on stderr with the time each step took (silenced by --quiet)."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.t = None
        self.name = None

    def __call__(self, name: str) -> None:
        self.finish()
        self.name, self.t = name, time.perf_counter()
        if not self.quiet:
            print(f"  {name} ...", end="", file=sys.stderr, flush=True)

    def finish(self, failed: bool = False) -> None:
        if self.name is not None and not self.quiet:
            end = "failed" if failed else f"{time.perf_counter() - self.t:.2f} s"
            print(f" {end}", file=sys.stderr, flush=True)
        self.name = None


VERBOSE_HELP = "log what the library does on stderr (-v info, -vv debug)"

#: Subcommands that live in their own modules: each has add_parser(sub) and run(args).
COMMAND_MODULES: dict[str, str] = {"plan": "plan", "solvers": "list_solvers", "tsp": "tsp",
                                   "train": "train", "export": "export", "bench": "bench",
                                   "animate": "animate"}


def _command_module(command: str):
    import importlib

    return importlib.import_module(f".{COMMAND_MODULES[command]}", __package__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="htetran-opt", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=__version__)
    parser.add_argument("-v", "--verbose", action="count", default=0, help=VERBOSE_HELP)
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMAND_MODULES:
        _command_module(command).add_parser(sub)
    for sp in sub.choices.values():  # also after the command: htetran-opt plan -v
        sp.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                        help=VERBOSE_HELP)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.progress = Progress(getattr(args, "quiet", False))
    logs.configure(args.verbose)
    from htetran_opt.cli import interrupts

    try:
        with interrupts.installed():
            try:
                return _command_module(args.command).run(args)
            except USER_ERRORS as exc:
                if stop.requested() is not None:  # a search cut short by the interrupt
                    raise stop.Interrupted(stop.requested()) from None
                args.progress.finish(failed=True)
                print(f"htetran-opt: error: {exc}", file=sys.stderr)
                return 2
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None) or stop.requested() or signal.SIGINT
        args.progress.finish(failed=True)
        print(f"htetran-opt: interrupted ({signal.Signals(signum).name}); earlier outputs "
              "are left as they were", file=sys.stderr)
        return interrupts.exit_code(signum)


if __name__ == "__main__":
    sys.exit(main())
