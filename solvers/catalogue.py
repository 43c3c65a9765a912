"""The built-in solvers, as data: one :class:`~solvers.spec.SolverSpec` per solver, in listing
order, with the options it declares (kind, range or choices, default, doc).

To add a solver, or an option to one, edit its entry here; :mod:`solvers.registry` registers
``BUILTIN`` in this order, and ``solvers.check`` / ``solvers.solve`` validate options against
these declarations. Nothing here imports a solver's module: entry points load on first use.
"""

from __future__ import annotations

from .spec import Option, SolverSpec

_specs: list[SolverSpec] = []
_add = _specs.append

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

_add(SolverSpec(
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
_add(SolverSpec(
    name="2opt",
    entry_point="solvers.local_search:two_opt",
    description="2-opt (segment reversal, asymmetric-exact deltas); alone it starts from 'nearest'",
    scaling="O(n^2) numpy per round, several moves per round; n = 1,000 in seconds; sparse: "
            "candidate lists + don't-look bits, O(active k) per round",
    can_improve=True,
    options=(_LS_ROUNDS,),
    sparse_entry_point="solvers.sparse_search:two_opt",
))
_add(SolverSpec(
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


_add(SolverSpec(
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

_add(SolverSpec(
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

_add(SolverSpec(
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

_add(SolverSpec(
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
                                     "caller", kind="bool"),
             Option("part_size", 1000, "sparse problems: most nodes per part of the "
                                       "decomposition (a sparse problem this small is solved "
                                       "densely; see solvers.lkh_parts)", kind="int", low=4,
                    high=5000),
             Option("polish", True, "sparse problems: polish the stitched tour by the sparse "
                                    "ils (False: the parts get the whole budget and the "
                                    "stitched LKH tour is returned, no ils)", kind="bool")),
    licence="LKH-3: free for academic and non-commercial use only",
    sparse_entry_point="solvers.lkh_parts:lkh_sparse",
))

_add(SolverSpec(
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

_add(SolverSpec(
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
_add(SolverSpec(
    name="zigzag",
    entry_point="solvers.sweep:zigzag",
    description="boustrophedon rows over the waypoint coordinates (paper baseline; costs unused)",
    scaling="O(n log n); O(n^2) with threshold_m",
    needs_coords=True,
    options=(Option("axis", "x", "'x': rows of constant y swept along x; 'y': columns",
                    kind="choice", choices=("x", "y")),
             *_SWEEP_OPTS),
))
_add(SolverSpec(
    name="spiral",
    entry_point="solvers.sweep:spiral",
    description="outside-in spiral over the waypoint coordinates (paper baseline; costs unused)",
    scaling="O(n log n); O(n^2) with threshold_m",
    needs_coords=True,
    options=_SWEEP_OPTS,
))

# options the two RL policies share
_RL_SAMPLES = Option("samples", 64, "sampled tours per quarter turn with decode='sample'",
                     kind="int", low=1)
_RL_TEMPERATURE = Option("temperature", 1.0, "sampling temperature (softmax(logits / T))",
                         kind="float", low=0, low_open=True)
_RL_THREADS = Option("threads", 1, "torch threads while decoding", kind="int", low=1, high=256)
_add(SolverSpec(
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
             _RL_SAMPLES, _RL_TEMPERATURE,
             Option("augment", True, "also decode the 3 other quarter turns of the tileset "
                                     "(positions and headings; never mirrored)", kind="bool"),
             Option("weights", None, "checkpoint file (None: the shipped "
                                     "solvers/rl/weights/rl_ppo.pt)", kind="path",
                    none_ok=True),
             _RL_THREADS),
))
_add(SolverSpec(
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
             _RL_SAMPLES, _RL_TEMPERATURE,
             Option("augment", False, "also decode the 3 other quarter turns", kind="bool"),
             Option("weights", None, "checkpoint file (None: the shipped "
                                     "solvers/rl/weights/rl_ppo_pure.pt)", kind="path",
                    none_ok=True),
             _RL_THREADS),
))

BUILTIN: tuple[SolverSpec, ...] = tuple(_specs)
