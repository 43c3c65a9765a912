"""Errors of the solver package: every one is a ``SolverError`` (a ``ValueError``).

``solvers`` does not import ``htetran_opt``, so it keeps its own root; the CLI catches it.
Each message is one line naming what is wrong and what was expected.
"""


class SolverError(ValueError):
    """Root of every error raised by ``solvers`` for bad input or an impossible request."""


class ProblemError(SolverError):
    """A cost matrix, start node or feature array is malformed."""


class UnknownSolverError(SolverError):
    """A solver name is not in the registry."""


class OptionError(SolverError):
    """An option no stage of the chain declares, or an option value out of range."""


class MissingDependencyError(SolverError):
    """The solver needs an optional package that is not installed here."""


class TSPLIBError(SolverError):
    """A TSPLIB file is malformed or uses an unsupported feature."""


class SolverFailedError(SolverError):
    """A solver ended without a tour (time limit before any tour, a back-end crash, ...).

    ``solve`` raises it instead of returning an order-less result, so no caller can go on
    with an empty tour; the message is one line naming the solver and why.
    """
