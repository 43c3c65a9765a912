"""The solver registry: every solver described as data, imported only when used.

Insertion order of ``SPECS`` is the listing order. A spec names a lazy ``"module:function"``
entry point; the function is called as ``fn(problem, *, init, time_limit, rng, **options)``
and returns an ``Outcome`` (see ``solvers.result``). ``init`` is the previous stage's order in
a chain (None for the first stage).
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import MissingDependencyError, OptionError, UnknownSolverError

_KINDS = ("int", "float", "bool", "choice", "str", "path")


@dataclass(frozen=True)
class Option:
    """One option a solver declares, as checked data.

    name, default, doc: the key, its default and a one-line meaning.
    kind: "int" (an integer, not a bool), "float" (a finite real number), "bool", "choice"
        (one of ``choices``), "str" or "path" (a string or ``os.PathLike``).
    low, high: inclusive bounds of an int or float (None: unbounded); ``low_open``: the
        lower bound itself is excluded (``low=0, low_open=True`` means > 0).
    none_ok: None is accepted too (it means what ``doc`` says).
    """

    name: str
    default: Any
    doc: str
    kind: str = "str"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[Any, ...] = ()
    none_ok: bool = False

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"option '{self.name}': kind must be one of {_KINDS}")
        if self.kind == "choice" and not self.choices:
            raise ValueError(f"option '{self.name}': a choice needs choices")
        if self.default is not None or not self.none_ok:
            self.check(self.default, "default")

    def describe(self) -> str:
        """What the option accepts, in words (``"an integer >= 1 or None"``)."""
        if self.kind == "choice":
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        else:
            text = {"int": "an integer", "float": "a number", "bool": "True or False",
                    "str": "a string", "path": "a file path"}[self.kind]
            if self.low is not None and self.high is not None and not self.low_open:
                text += f" in [{self.low:g}, {self.high:g}]"
            else:
                if self.low is not None:
                    text += f" {'>' if self.low_open else '>='} {self.low:g}"
                if self.high is not None:
                    text += f"{' and' if self.low is not None else ''} <= {self.high:g}"
        return text + (" or None" if self.none_ok else "")

    def check(self, value: Any, where: str = "") -> Any:
        """``value`` normalised (numpy scalars to Python ones), or an ``OptionError``."""
        if value is None and self.none_ok:
            return None
        ok = True
        out = value
        if self.kind == "int":
            ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
            out = int(value) if ok else value
        elif self.kind == "float":
            ok = (isinstance(value, (int, float, np.integer, np.floating))
                  and not isinstance(value, (bool, np.bool_)) and math.isfinite(value))
            out = float(value) if ok else value
        elif self.kind == "bool":
            ok = isinstance(value, (bool, np.bool_))
            out = bool(value) if ok else value
        elif self.kind == "choice":
            ok = any(type(value) is type(c) and value == c for c in self.choices)
        elif self.kind == "str":
            ok = isinstance(value, str)
        elif self.kind == "path":
            ok = isinstance(value, (str, os.PathLike))
        if ok and self.kind in ("int", "float"):
            if self.low is not None:
                ok = out > self.low if self.low_open else out >= self.low
            if ok and self.high is not None:
                ok = out <= self.high
        if not ok:
            at = f" ({where})" if where else ""
            raise OptionError(f"{self.name}{at}: expected {self.describe()}, got {value!r}")
        return out


@dataclass(frozen=True)
class SolverSpec:
    """What a solver is, needs and promises.

    name: the registry key.
    entry_point: ``"module:function"``, imported on first use.
    description: one line.
    scaling: how far it goes in practice (measured on this kind of 2-core machine).
    needs_coords: needs ``Problem.features`` (x, y columns).
    requires: the importable module it needs beyond the base install, or None.
    extra: the pip extra that installs ``requires`` (``pip install htetran-opt[extra]``).
    is_exact: proves optimality (reports OPTIMAL and a lower bound when it finishes).
    can_construct: may be the first stage of a chain (builds an order from nothing).
    can_improve: may be a later stage (starts from the previous stage's order).
    options: the options it declares, with defaults.
    default_time_limit: seconds used when ``solve`` gets ``time_limit=None`` (None: no limit).
    licence: a note when the back-end's licence is not the project's (MIT).
    sparse_entry_point: ``"module:function"`` run when ``solve`` is given a ``SparseProblem``
        (candidate lists + pair costs), or None when the solver needs a dense matrix.
    """

    name: str
    entry_point: str
    description: str
    scaling: str
    needs_coords: bool = False
    requires: str | None = None
    extra: str | None = None
    is_exact: bool = False
    can_construct: bool = True
    can_improve: bool = False
    options: tuple[Option, ...] = ()
    default_time_limit: float | None = None
    licence: str = ""
    sparse_entry_point: str | None = None

    @property
    def accepts_sparse(self) -> bool:
        """Whether this solver runs on a ``SparseProblem`` (see ``sparse_entry_point``)."""
        return self.sparse_entry_point is not None

    @property
    def defaults(self) -> dict[str, Any]:
        return {o.name: o.default for o in self.options}

    @property
    def installed(self) -> bool:
        """Whether ``requires`` can be imported here (checked without importing it)."""
        return self.requires is None or importlib.util.find_spec(self.requires) is not None

    def load(self, sparse: bool = False) -> Callable[..., Any]:
        """Import and return the solver function (raises when its package is missing);
        ``sparse``: the one for a ``SparseProblem`` (``sparse_entry_point``)."""
        if not self.installed:
            hint = f"pip install 'htetran-opt[{self.extra}]'" if self.extra else (
                f"install the '{self.requires}' package")
            raise MissingDependencyError(
                f"solver '{self.name}' needs the optional package '{self.requires}': {hint}"
            )
        entry = self.entry_point
        if sparse:
            if self.sparse_entry_point is None:
                raise ValueError(f"solver '{self.name}' has no sparse entry point")
            entry = self.sparse_entry_point
        module_name, func_name = entry.split(":")
        return getattr(importlib.import_module(module_name), func_name)


@dataclass(frozen=True)
class Availability:
    """A registered solver and whether it can run here (``missing`` says what to install)."""

    spec: SolverSpec
    available: bool
    missing: str | None = None

    @property
    def name(self) -> str:
        return self.spec.name


# OR-Tools routing enum names (routing_enums_pb2, ortools 9.10+), without UNSET.
_FIRST_SOLUTIONS = (
    "AUTOMATIC", "PATH_CHEAPEST_ARC", "PATH_MOST_CONSTRAINED_ARC", "EVALUATOR_STRATEGY",
    "SAVINGS", "PARALLEL_SAVINGS", "SWEEP", "CHRISTOFIDES", "ALL_UNPERFORMED", "BEST_INSERTION",
    "PARALLEL_CHEAPEST_INSERTION", "SEQUENTIAL_CHEAPEST_INSERTION", "LOCAL_CHEAPEST_INSERTION",
    "LOCAL_CHEAPEST_COST_INSERTION", "GLOBAL_CHEAPEST_ARC", "LOCAL_CHEAPEST_ARC",
    "FIRST_UNBOUND_MIN_VALUE")
_METAHEURISTICS = ("AUTOMATIC", "GREEDY_DESCENT", "GUIDED_LOCAL_SEARCH", "SIMULATED_ANNEALING",
                   "TABU_SEARCH", "GENERIC_TABU_SEARCH")

_LS_ROUNDS = Option("max_rounds", None,
                    "stop after this many improving rounds (None: to a local optimum)",
                    kind="int", low=0, none_ok=True)

SPECS: dict[str, SolverSpec] = {}


def register(spec: SolverSpec) -> SolverSpec:
    """Add a spec (names are unique)."""
    if spec.name in SPECS:
        raise ValueError(f"solver '{spec.name}' is already registered")
    SPECS[spec.name] = spec
    return spec


register(SolverSpec(
    name="nearest",
    entry_point="solvers.construct:nearest",
    description="nearest-neighbour construction, best of several start nodes",
    scaling="O(k n^2) for k starts; n = 5,000 in about a second with the default k; sparse: "
            "O(starts n k), n = 10,000 in about a second",
    sparse_entry_point="solvers.sparse_construct:nearest",
    options=(Option("starts", None,
                    "start nodes tried; None: all while starts * n^2 <= 1e8, else as many as "
                    "fit that budget (node 0 or the fixed start plus seeded random ones); "
                    "sparse: the budget is starts * n <= 1e5", kind="int", low=1, none_ok=True),),
))
register(SolverSpec(
    name="2opt",
    entry_point="solvers.local_search:two_opt",
    description="2-opt (segment reversal, asymmetric-exact deltas); alone it starts from 'nearest'",
    scaling="O(n^2) numpy per round, several moves per round; n = 1,000 in seconds; sparse: "
            "candidate lists + don't-look bits, O(active k) per round",
    can_improve=True,
    options=(_LS_ROUNDS,),
    sparse_entry_point="solvers.sparse_search:two_opt",
))
register(SolverSpec(
    name="oropt",
    entry_point="solvers.local_search:or_opt",
    description="Or-opt (move a segment of 1..segment_max nodes, no reversal); alone it starts "
                "from 'nearest'",
    scaling="O(segment_max n^2) numpy per round; n = 1,000 in seconds; sparse: candidate "
            "lists + don't-look bits, O(segment_max active k) per round",
    can_improve=True,
    options=(_LS_ROUNDS, Option("segment_max", 3, "longest segment moved (1..3 is Or-opt)",
                                kind="int", low=1, high=10)),
    sparse_entry_point="solvers.sparse_search:or_opt",
))


register(SolverSpec(
    name="ils",
    entry_point="solvers.ils:ils",
    description="iterated local search compiled with numba: 2-opt (asymmetric deltas), Or-opt, "
                "or-3opt on neighbour lists with don't-look bits, double-bridge kicks; seeded, "
                "anytime",
    scaling="TSPLIB <= 1,002 nodes within ~1 % in 10 s (benchmarks/results/tours.md); "
            "O(n k) memory beyond the matrix; sparse: candidate arcs only, n = 10,000+",
    requires="numba",
    can_improve=True,
    options=(Option("kicks", None, "kick + local search rounds; None: until the time limit, "
                                   "or 50 per node without one (then the same seed gives the "
                                   "same tour)", kind="int", low=0, none_ok=True),
             Option("neighbours", 10, "candidate successors and predecessors per node",
                    kind="int", low=1, high=100),
             Option("segment_max", 3, "longest segment moved by Or-opt", kind="int", low=1,
                    high=10),
             Option("window", 30, "longest block a kick moves", kind="int", low=1),
             Option("kick_swaps", 4, "double bridges per kick, near each other", kind="int",
                    low=1, high=20),
             Option("or3opt", True, "also try or-3opt segment insertion", kind="bool")),
    sparse_entry_point="solvers.ils:ils_sparse",
))

register(SolverSpec(
    name="auto",
    entry_point="solvers.auto:auto",
    description="the default: a declared portfolio in one budget: ils, then exact with its "
                "proof up to exact_max_n nodes, else a lower bound; every step in "
                "Result.steps",
    scaling="as ils and exact; 10 s by default",
    requires="numba",
    can_improve=True,
    default_time_limit=10.0,
    options=(Option("exact_max_n", 100, "largest closed-form size for which exact is tried",
                    kind="int", low=0),
             Option("kicks", None, "ILS rounds of the first step (None: 50 per node, cut by "
                                   "the budget)", kind="int", low=0, none_ok=True)),
    sparse_entry_point="solvers.auto:auto",
))


def known_names() -> list[str]:
    return list(SPECS)


def get_spec(name: str) -> SolverSpec:
    """The spec of one solver name (not a chain); unknown names list the known ones."""
    spec = SPECS.get(name)
    if spec is None:
        close = difflib.get_close_matches(name, list(SPECS), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise UnknownSolverError(
            f"unknown solver '{name}'{hint}; known solvers: {', '.join(SPECS)}"
        )
    return spec


def sparse_names() -> list[str]:
    """The solvers that accept a ``SparseProblem``, in registry order."""
    return [s.name for s in SPECS.values() if s.accepts_sparse]


def available() -> list[Availability]:
    """Every registered solver, in registry order, with whether it can run here."""
    out = []
    for spec in SPECS.values():
        ok = spec.installed
        missing = None
        if not ok:
            missing = f"htetran-opt[{spec.extra}]" if spec.extra else spec.requires
        out.append(Availability(spec, ok, missing))
    return out

register(SolverSpec(
    name="exact",
    entry_point="solvers.exact:exact",
    description="provably optimal: CP-SAT AddCircuit (max_lp subtour cuts) or DFJ cuts on HiGHS; "
                "on a time limit the best order with its proven bound",
    scaling="CP-SAT: energy-like ATSP n = 100 in ~10 s, n = 150 in ~70 s; random instances "
            "are easier; HiGHS DFJ: n <= ~75",
    is_exact=True,
    can_improve=True,
    options=(Option("backend", "cpsat", "'cpsat' (OR-Tools CP-SAT) or 'highs' (DFJ re-solve)",
                    kind="choice", choices=("cpsat", "highs")),
             Option("workers", 2, "CP-SAT worker threads (1 uses linearization_level 2)",
                    kind="int", low=1, high=64)),
))

register(SolverSpec(
    name="lkh",
    entry_point="solvers.lkh:lkh",
    description="LKH-3 via elkai (symmetric and asymmetric), in a child process by default",
    scaling="sym n = 1,000: ~4.5 s per run; ATSP n = 200: ~1 s per run (runs=1)",
    requires="elkai",
    extra="lkh",
    options=(Option("runs", 10, "independent LKH runs (LKH RUNS)", kind="int", low=1),
             Option("max_trials", None, "trials per run (LKH MAX_TRIALS; None: chosen by size, "
                                        "see solvers.lkh)", kind="int", low=1, none_ok=True),
             Option("isolate", True, "run LKH in a child process so a C abort cannot kill the "
                                     "caller", kind="bool")),
    licence="LKH-3: free for academic and non-commercial use only",
))

register(SolverSpec(
    name="ortools",
    entry_point="solvers.ortools_routing:ortools",
    description="OR-Tools routing: first-solution strategy + guided local search to the time "
                "limit (integer-scaled costs)",
    scaling="5 s: 0 % to n = 70, ~1-3 % at n = 100-300, ~9-10 % at n = 1,000; sparse "
            "(candidate domains, Python callback): n = 10,000 runs, 30 s gains ~0.4 %",
    can_improve=True,
    default_time_limit=5.0,
    options=(Option("first_solution", "PATH_CHEAPEST_ARC", "FirstSolutionStrategy name",
                    kind="choice", choices=_FIRST_SOLUTIONS),
             Option("metaheuristic", "GUIDED_LOCAL_SEARCH", "LocalSearchMetaheuristic name "
                                                             "(GREEDY_DESCENT stops at a local "
                                                             "optimum)",
                    kind="choice", choices=_METAHEURISTICS),
             Option("solution_limit", None, "stop after this many solutions (None: time only)",
                    kind="int", low=1, none_ok=True)),
    sparse_entry_point="solvers.ortools_routing:ortools_sparse",
))

register(SolverSpec(
    name="aco",
    entry_point="solvers.aco:aco",
    description="elitist Ant System on directed pheromone (the paper's ACO baseline), seeded",
    scaling="O(iterations x ants x n^2); n = 1,000: ~0.1 s per iteration with 20 ants",
    can_improve=True,
    options=(Option("ants", 20, "ants per iteration", kind="int", low=1),
             Option("iterations", 100, "iterations (the time limit may stop it sooner)",
                    kind="int", low=1),
             Option("alpha", 1.0, "pheromone exponent", kind="float", low=0, high=20),
             Option("beta", 3.0, "heuristic (1 / cost) exponent", kind="float", low=0, high=20),
             Option("rho", 0.1, "evaporation rate per iteration, 0..1", kind="float", low=0,
                    high=1),
             Option("elite", 5.0, "weight of the best-so-far tour's deposit (ants' units)",
                    kind="float", low=0)),
))

_SWEEP_OPTS = (
    Option("cell_m", None, "grid spacing in metres (None: median nearest-neighbour spacing)",
           kind="float", low=0, low_open=True, none_ok=True),
    Option("threshold_m", None, "the paper's rule: link to the next waypoint in sweep order "
                                "nearer than this (None: pure sweep)",
           kind="float", low=0, low_open=True, none_ok=True),
)
register(SolverSpec(
    name="zigzag",
    entry_point="solvers.sweep:zigzag",
    description="boustrophedon rows over the waypoint coordinates (paper baseline; costs unused)",
    scaling="O(n log n); O(n^2) with threshold_m",
    needs_coords=True,
    options=(Option("axis", "x", "'x': rows of constant y swept along x; 'y': columns",
                    kind="choice", choices=("x", "y")),
             *_SWEEP_OPTS),
))
register(SolverSpec(
    name="spiral",
    entry_point="solvers.sweep:spiral",
    description="outside-in spiral over the waypoint coordinates (paper baseline; costs unused)",
    scaling="O(n log n); O(n^2) with threshold_m",
    needs_coords=True,
    options=_SWEEP_OPTS,
))

register(SolverSpec(
    name="rl-ppo",
    entry_point="solvers.rl.infer:rl_ppo",
    description="the paper's RL-PPO pointer network (LSTM encoder/decoder, glimpse, pointer); "
                "the message gives the policy's own cost, '+oropt' polishes it",
    scaling="recurrent over the nodes, any n; time ~ rollouts x n^2; default decode (4 x 17 "
            "tours, 1 thread): n = 50 ~0.2 s, n = 100 ~0.5 s (benchmarks/results/rl.md)",
    needs_coords=True,
    requires="torch",
    extra="rl",
    options=(Option("decode", "sample", "'greedy' (one tour), 'sample' (greedy + `samples` "
                                        "sampled tours) or 'multistart' (greedy from every "
                                        "start tile when the start is free)",
                    kind="choice", choices=("greedy", "sample", "multistart")),
             Option("samples", 16, "sampled tours per quarter turn with decode='sample'",
                    kind="int", low=1),
             Option("temperature", 1.0, "sampling temperature (softmax(logits / T))",
                    kind="float", low=0, low_open=True),
             Option("augment", True, "also decode the 3 other quarter turns of the tileset "
                                     "(positions and headings; never mirrored)", kind="bool"),
             Option("weights", None, "checkpoint file (None: the shipped "
                                     "solvers/rl/weights/rl_ppo.pt)", kind="path",
                    none_ok=True),
             Option("threads", 1, "torch threads while decoding", kind="int", low=1, high=256)),
))
register(SolverSpec(
    name="rl-ppo-pure",
    entry_point="solvers.rl.infer:rl_ppo_pure",
    description="the paper's RL-PPO network as written: pointer net on the node features only "
                "(no cost prior), critic baseline b(O) (Eq. 8), critic on r(pi|O) (Eq. 9), "
                "greedy decoding",
    scaling="as rl-ppo; one greedy tour by default: n = 100 in well under a second",
    needs_coords=True,
    requires="torch",
    extra="rl",
    options=(Option("decode", "greedy", "'greedy' (one tour, the paper's), 'sample' or "
                                        "'multistart' (as rl-ppo)",
                    kind="choice", choices=("greedy", "sample", "multistart")),
             Option("samples", 16, "sampled tours per quarter turn with decode='sample'",
                    kind="int", low=1),
             Option("temperature", 1.0, "sampling temperature (softmax(logits / T))",
                    kind="float", low=0, low_open=True),
             Option("augment", False, "also decode the 3 other quarter turns", kind="bool"),
             Option("weights", None, "checkpoint file (None: the shipped "
                                     "solvers/rl/weights/rl_ppo_pure.pt)", kind="path",
                    none_ok=True),
             Option("threads", 1, "torch threads while decoding", kind="int", low=1, high=256)),
))
