"""``-v`` / ``--verbose``: the library's log records (``htetran_opt``, ``solvers``,
``trajectories`` loggers) on stderr — ``-v`` INFO, ``-vv`` DEBUG. The library itself only logs;
the command line decides where the records go."""

from __future__ import annotations

import logging
import sys

LOGGERS = ("htetran_opt", "solvers", "trajectories")

_handler: logging.Handler | None = None


def configure(verbosity: int, stream=None) -> None:
    """Send the library loggers to ``stream`` (stderr) at the level ``verbosity`` asks for;
    0 leaves logging as it is. Calling it again replaces the earlier set-up."""
    global _handler
    for name in LOGGERS:
        if _handler is not None:
            logging.getLogger(name).removeHandler(_handler)
    _handler = None
    if not verbosity:
        return
    _handler = logging.StreamHandler(stream or sys.stderr)
    _handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    level = logging.INFO if verbosity == 1 else logging.DEBUG
    for name in LOGGERS:
        logger = logging.getLogger(name)
        logger.setLevel(level)
        logger.addHandler(_handler)
