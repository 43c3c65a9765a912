"""TSP / ATSP solver portfolio over a cost matrix, behind one API.

>>> import numpy as np
>>> from solvers import Problem, solve
>>> cost = np.array([[0, 1, 2, 1], [1, 0, 1, 2], [2, 1, 0, 1], [1, 2, 1, 0]], float)
>>> solve(Problem(cost), "nearest+oropt", seed=0).cost
4.0

``solve(problem, name, *, time_limit=None, seed=0, **options)`` runs a registered solver or a
chain of them (``"aco+oropt"``); ``available()`` lists the registry. ``"auto"`` is the
declared default portfolio (``solvers.auto``: exact with its proof where the problem is
small, else the compiled iterated local search ``"ils"``), and ``check(name, **options)``
validates a name and its options against the registry before any long work (``solve`` runs
the same check). A solver that ends without a tour raises ``SolverFailedError``.
``parse_chain`` gives a chain's specs; ``jsonable`` turns option values into JSON data.
The registry (``registry``: ``SPECS``, ``register``, the look-ups) holds the built-in solvers
declared as data in ``catalogue`` (a ``spec.SolverSpec`` each, its options ``spec.Option``).

Large problems (thousands of nodes) are given sparse: k candidate successors per node and a
vectorised function pricing any arc, O(n k) memory (``SparseProblem``; ``nearest``, ``2opt``,
``oropt`` and ``ortools`` accept it, ``registry.sparse_names()``; the others raise):

>>> from scipy.spatial import cKDTree
>>> xy = np.random.default_rng(0).random((10_000, 2)) * 100.0      # node x, y in metres
>>> def pair_cost(src, dst):                                        # any arcs, vectorised
...     return np.hypot(*(xy[src] - xy[dst]).T)
>>> k = 12
>>> _, nb = cKDTree(xy).query(xy, k=k + 1)                          # column 0 is the node
>>> nb = nb[:, 1:]
>>> nc = pair_cost(np.repeat(np.arange(len(xy)), k), nb.ravel()).reshape(nb.shape)
>>> sp = SparseProblem(nb, nc, pair_cost, closed=False, start=0, features=xy)
>>> res = solve(sp, "nearest+2opt+oropt")                           # seconds at n = 10,000
>>> res.cost == sp.cost_of(res.order)
True

The lists may hold -1 in empty slots; ``SparseProblem.to_dense()`` (small n) and
``SparseProblem.from_dense(problem, k)`` convert. This package knows
nothing of robots or tiles and never imports ``htetran_opt`` or ``trajectories``; heavy
back-ends are imported only by the solver that uses them.
"""

from .api import check, parse_chain, solve
from .errors import (
    MissingDependencyError,
    OptionError,
    ProblemError,
    SolverError,
    SolverFailedError,
    TSPLIBError,
    UnknownSolverError,
)
from .problem import Problem, tour_cost
from .registry import SPECS, Availability, Option, SolverSpec, available
from .result import Result, Status, jsonable
from .sparse import SparseProblem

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
    "SolverFailedError",
    "SolverSpec",
    "SparseProblem",
    "Status",
    "TSPLIBError",
    "UnknownSolverError",
    "available",
    "check",
    "jsonable",
    "parse_chain",
    "solve",
    "tour_cost",
]
