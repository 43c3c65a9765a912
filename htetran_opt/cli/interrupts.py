"""Ctrl-C and SIGTERM for the command line: stop within a second or two, whatever is running.

:func:`installed` puts handlers for SIGINT and SIGTERM in place for one command. A handler
raises :class:`solvers.stop.Interrupted` in the main thread, except while a shield is up
(``solvers.stop.shield``: a C++ search or files being moved into place), where it only
records the signal; the shield raises when it comes down. A C++ search that releases the GIL
(CP-SAT) keeps the main thread from running any handler, so a watcher thread wakes on the
signal (``signal.set_wakeup_fd``) and stops the registered searches at once.

An interrupt can also come back as another exception: a signal arriving while a pybind11
extension initialises (OR-Tools' ``cp_model_helper`` imports ``ortools.util`` from its C++
init) turns the handler's :class:`solvers.stop.Interrupted` into ``ImportError:
initialization failed``. So any exception that leaves a command while an interrupt is pending
is reported as that interrupt (:func:`installed`), never as a traceback.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from solvers import stop

SIGNALS = (signal.SIGINT, signal.SIGTERM)
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


def exit_code(signum: int) -> int:
    return EXIT_CODES.get(signum, 128 + int(signum))


def _handler(signum, frame) -> None:
    stop.request(signum)
    if not stop.shielded():
        raise stop.Interrupted(signum)


def _watch(fd: int) -> None:
    while True:
        try:
            data = os.read(fd, 64)
        except OSError:
            return
        if not data:
            return
        for signum in data:
            if signum in EXIT_CODES:
                stop.request(signum)


@contextmanager
def installed() -> Iterator[None]:
    """Install the handlers for the duration of one command (main thread only; elsewhere,
    e.g. a test calling ``main()`` from a thread, nothing is changed). An exception leaving
    the command while an interrupt is pending leaves as :class:`solvers.stop.Interrupted`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stop.reset()
    old = {s: signal.getsignal(s) for s in SIGNALS}
    r, w = os.pipe()
    os.set_blocking(w, False)
    try:
        old_fd = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except ValueError:  # pragma: no cover - not the main thread of the main interpreter
        os.close(r)
        os.close(w)
        yield
        return
    watcher = threading.Thread(target=_watch, args=(r,), name="htetran-signal-watch",
                               daemon=True)
    watcher.start()
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    except Exception as exc:
        signum = stop.requested()
        if signum is None:
            raise
        raise stop.Interrupted(signum) from exc  # the interrupt, wrapped by a library
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        signal.set_wakeup_fd(old_fd)
        os.close(w)  # the watcher's read returns empty and it ends
        watcher.join(timeout=1.0)
        os.close(r)
        stop.reset()  # the command is over: nothing pending for whatever runs next
