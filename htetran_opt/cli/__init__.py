"""The ``htetran-opt`` command line: one module per command (``plan``, ``export``,
``animate``, ``bench``, ``tsp``, ``train``, ``list_solvers``), ``main`` (the parser, the
dispatch, the error boundary: a user's mistake is one line and exit 2), ``options`` (what the
commands' parsers share), ``interrupts`` (SIGINT / SIGTERM) and ``logs`` (``-v``). May import
everything in ``htetran_opt``.
"""

from htetran_opt.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
