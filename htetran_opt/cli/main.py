"""The ``htetran-opt`` command line: a thin layer over the library.

User mistakes (bad maps, files, names, values) end with one line on stderr and exit code 2.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from typing import TYPE_CHECKING

from htetran_opt import __version__  # the package imports its names on first use: light

if TYPE_CHECKING:
    import argparse

#: The signals a command stops on (``interrupts`` handles them once it is imported).
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _user_errors() -> tuple[type[BaseException], ...]:
    import solvers
    from htetran_opt.errors import HtetranError

    errors: tuple[type[BaseException], ...] = (HtetranError, solvers.SolverError)
    try:  # the trajectory package has its own root exception
        from trajectories.errors import TrajectoryError

        errors += (TrajectoryError,)
    except ImportError:  # pragma: no cover - the package ships with this one
        pass
    return errors


class _StartUp:
    """Records SIGINT / SIGTERM from the first line of :func:`main` until the command's
    handlers are in place (``interrupts`` and what it imports take tens of ms), so that a
    signal there ends as any interrupt does (:meth:`raise_pending`), not as a traceback.

    Only records, never raises: nothing is cut off half-way through an import. Off the main
    thread it changes nothing (as ``interrupts.installed``). On exit the handlers found are
    put back; a signal that comes after the command's own handlers came down, when the
    command is over, is dropped."""

    def __enter__(self) -> _StartUp:
        self.pending: list[int] = []
        self.old = {}
        if threading.current_thread() is threading.main_thread():
            self.old = {s: signal.getsignal(s) for s in SIGNALS}
            for s in SIGNALS:
                signal.signal(s, self._record)
        return self

    def _record(self, signum, frame) -> None:
        self.pending.append(signum)

    def raise_pending(self) -> None:
        if self.pending:
            from solvers import stop

            raise stop.Interrupted(self.pending[0])

    def __exit__(self, *exc) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)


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
    import argparse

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
    progress = None
    try:
        with _StartUp() as start_up:  # from here on a signal is the interrupted line
            from htetran_opt.cli import interrupts

            with interrupts.installed():
                start_up.raise_pending()  # one that came during the imports above
                args = build_parser().parse_args(argv)
                args.progress = progress = Progress(getattr(args, "quiet", False))
                from htetran_opt.cli import logs
                from solvers import stop

                logs.configure(args.verbose)
                user_errors = _user_errors()
                try:
                    return _command_module(args.command).run(args)
                except user_errors as exc:
                    if stop.requested() is not None:  # a search cut short by the interrupt
                        raise stop.Interrupted(stop.requested()) from None
                    progress.finish(failed=True)
                    print(f"htetran-opt: error: {exc}", file=sys.stderr)
                    return 2
    except KeyboardInterrupt as exc:
        from htetran_opt.cli import interrupts  # imported already: no signal can come before
        from solvers import stop

        signum = getattr(exc, "signum", None) or stop.requested() or signal.SIGINT
        if progress is not None:
            progress.finish(failed=True)
        print(f"htetran-opt: interrupted ({signal.Signals(signum).name}); earlier outputs "
              "are left as they were", file=sys.stderr)
        return interrupts.exit_code(signum)


if __name__ == "__main__":
    sys.exit(main())
