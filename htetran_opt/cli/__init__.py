"""The ``htetran-opt`` command line: one module per command (``plan``, ``export``,
``animate``, ``bench``, ``tsp``, ``train``, ``list_solvers``), ``main`` (the parser, the
dispatch, the error boundary: a user's mistake is one line and exit 2), ``options`` (what the
commands' parsers share), ``interrupts`` (SIGINT / SIGTERM) and ``logs`` (``-v``).

This package is the console script's entry point (``htetran_opt.cli:main``): importing it, and
``main``, must stay light (the standard library and ``htetran_opt.__version__`` only), so that
``main`` has its signal handlers in place before anything slow is loaded. Everything else (the
rest of ``htetran_opt``, numpy, the solvers) is imported lazily, inside the functions that use
it (tests/test_cli_startup_interrupt.py checks the entry point imports none of it).
"""

from htetran_opt.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
