"""The ``htetran-opt`` command line: one module per command (``plan``, ``export``, ``bench``,
``tsp``, ``train``) and ``main`` (the parser, the dispatch, the error boundary: a user's mistake
is one line and exit 2). May import everything in ``htetran_opt``.
"""

from htetran_opt.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
