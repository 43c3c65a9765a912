"""TSP / ATSP solver portfolio over a cost matrix, behind one API.

>>> import numpy as np
>>> from solvers import Problem, solve
>>> cost = np.array([[0, 1, 2, 1], [1, 0, 1, 2], [2, 1, 0, 1], [1, 2, 1, 0]], float)
>>> solve(Problem(cost), "nearest+oropt", seed=0).cost
4.0

``solve(problem, name, *, time_limit=None, seed=0, **options)`` runs a registered solver or a
chain of them (``"aco+oropt"``); ``available()`` lists the registry. This package knows
nothing of robots or tiles and never imports ``htetran_opt`` or ``trajectories``; heavy
back-ends are imported only by the solver that uses them.
"""

from .api import solve
from .errors import (
    MissingDependencyError,
    OptionError,
    ProblemError,
    SolverError,
    TSPLIBError,
    UnknownSolverError,
)
from .problem import Problem, tour_cost
from .registry import SPECS, Availability, Option, SolverSpec, available
from .result import Result, Status

__all__ = [
    "Availability",
    "MissingDependencyError",
    "Option",
    "OptionError",
    "Problem",
    "ProblemError",
    "Result",
    "SPECS",
    "SolverError",
    "SolverSpec",
    "Status",
    "TSPLIBError",
    "UnknownSolverError",
    "available",
    "solve",
    "tour_cost",
]
