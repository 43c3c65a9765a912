"""Stopping long searches on an interrupt (Ctrl-C, SIGTERM), shared by every back-end.

Whoever handles the signals (the ``htetran-opt`` CLI) calls :func:`request`; code that runs a
C++ search which Python cannot interrupt (CP-SAT, OR-Tools routing) or that must not be cut
half-way (moving files into place) runs it inside :func:`shield`. While a shield is up, the
signal handler only records the request (and stops registered searches); when the outermost
shield comes down, :class:`Interrupted` is raised. Without a handler installed nothing here
changes how a search runs.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

_lock = threading.RLock()
_stoppers: list[Callable[[], None]] = []
_depth = 0
_requested: int | None = None


class Interrupted(KeyboardInterrupt):
    """An interrupt signal (SIGINT, SIGTERM) arrived; ``signum`` says which."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def name(self) -> str:
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"


def request(signum: int) -> None:
    """Record an interrupt and stop every search running under a shield (any thread)."""
    global _requested
    with _lock:
        if _requested is None:
            _requested = int(signum)
        stoppers = list(_stoppers)
    for stop in stoppers:
        try:
            stop()
        except Exception:  # noqa: BLE001 - a search that has already ended
            pass


def requested() -> int | None:
    """The signal number of a pending interrupt, or None."""
    return _requested


def shielded() -> bool:
    """Is a shield up (so a signal handler should record, not raise)?"""
    return _depth > 0


def reset() -> None:
    """Forget a recorded interrupt (a new command starts)."""
    global _requested
    with _lock:
        _requested = None


def check() -> None:
    """Raise :class:`Interrupted` if an interrupt is pending and no shield is up."""
    if _requested is not None and _depth == 0:
        raise Interrupted(_requested)


@contextmanager
def shield(stop: Callable[[], None] | None = None) -> Iterator[None]:
    """Run a block that must not be cut by an exception from a signal handler; ``stop`` (if
    given) ends the block's search early when an interrupt arrives. If one arrived, leaving
    the outermost shield raises :class:`Interrupted`."""
    global _depth
    with _lock:
        _depth += 1
        if stop is not None:
            _stoppers.append(stop)
        pending = _requested
    if pending is not None and stop is not None:
        stop()
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if stop is not None:
                _stoppers.remove(stop)
            outer = _depth == 0
        if outer and _requested is not None:
            raise Interrupted(_requested)


def stop_routing_on_interrupt(routing) -> None:
    """Make an OR-Tools routing search end at its next solution once an interrupt is pending
    (the routing search holds the GIL, so no other thread can stop it)."""

    def on_solution() -> None:
        if _requested is not None:
            routing.solver().FinishCurrentSearch()

    routing.AddAtSolutionCallback(on_solution)
