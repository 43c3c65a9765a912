"""Benchmark suites: what to run (maps or TSPLIB files × solvers × seeds, and the limits).

A suite expands into :class:`RunSpec` items, one per map × solver × seed, each carrying its
fully resolved configuration, so that a run can be repeated from its CSV row alone.

Built-in suites: ``paper`` (the scenario1 and scenario2 maps; the paper's testbed is the
scenario-1 room; the backtracking tiler as the paper; zigzag and spiral with the paper's
linking threshold), ``generated`` (random
rooms and office floors of given tile counts; the run seed picks the workspace), ``tsplib``
(the ``.tsp``/``.atsp`` files of a folder, pure tour quality). Any other name is read as a suite
TOML file (:mod:`.suite_file`; :func:`~.suite_file.resolve_suite` finds either).

Map sources: a built-in map name, a map file (``.txt``, ``.yaml``, ``.npy``; relative paths in a
suite file are relative to that file), or a generator ``random_room:N`` / ``office_floor:N``
(about N tiles; the workspace is drawn from the run's seed) or ``random_room:N:K`` (from seed K,
the same workspace for every run seed).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import solvers
from htetran_opt.errors import HtetranError
from htetran_opt.limits import MAX_BENCH_SEEDS
from htetran_opt.maps.builtin import DEFAULT_MAPS
from htetran_opt.planning.params import ParamsError, PlanParams, check_objective
from htetran_opt.planning.params import check_solver as _check_solver_name

PAPER_MAPS = ("scenario1", "scenario2")  # "testbed" is the scenario1 room: not run twice
#: Solvers of the recorded paper suite (rl-ppo is added when it is registered and runs here).
PAPER_SOLVERS = ("zigzag", "spiral", "nearest+oropt", "auto", "aco", "ortools", "lkh", "exact")
DEFAULT_SEEDS = 3
#: The paper suite tiles every map once, with this seed; the run seeds vary the solvers.
PAPER_TILING_SEED = 0
DEFAULT_TIME_LIMIT = 10.0
GENERATED_SIZES = (20, 50, 100)
GENERATORS = ("random_room", "office_floor")
DEFAULT_MAX_N = 200


class SuiteError(HtetranError):
    """A suite that cannot be read or does not make sense (exit code 2 at the command line)."""


@dataclass(frozen=True)
class Config(PlanParams):
    """Everything a run needs besides its map and seed (the resolved configuration): the plan
    parameters (:class:`PlanParams`; the run's seed replaces ``seed``) and what the bench adds.
    A suite file's keys are these field names (``Config.from_mapping``)."""

    time_limit: float | None = DEFAULT_TIME_LIMIT  # per solver stage [s]
    tiling_seed: int | None = None  # None: the run's seed (as ``htetran-opt plan --seed``)
    robot: str | None = None  # robot TOML path, None = built-in
    bound_time_limit: float = 60.0  # for the lower bound from solvers.bounds

    def __post_init__(self):
        super().__post_init__()
        try:
            value = tiling_seed_value(self.tiling_seed, "tiling_seed")
        except SuiteError as exc:
            raise ParamsError("tiling_seed", str(exc).split(": ", 1)[1]) from None
        object.__setattr__(self, "tiling_seed", value)
        if self.robot is not None and not isinstance(self.robot, str):
            raise ParamsError("robot", f"expected a robot TOML path, got {self.robot!r}")
        b = self.bound_time_limit
        if isinstance(b, bool) or not isinstance(b, int | float) or not (
                math.isfinite(b) and b > 0):
            raise ParamsError("bound_time_limit",
                              f"expected a positive number of seconds, got {b!r}")
        object.__setattr__(self, "bound_time_limit", float(b))

    def plan_params(self, seed: int, solver: str | None = None) -> PlanParams:
        """The :class:`PlanParams` of a run with this seed (``solver`` replaces the run's
        solver and drops its options)."""
        values = {f.name: getattr(self, f.name) for f in fields(PlanParams)}
        values["seed"] = seed
        if solver is not None:
            values.update(solver=solver, options=())
        return PlanParams(**values)

    @property
    def options_dict(self) -> dict[str, Any]:
        return self.solver_options

    def options_json(self) -> str:
        return json.dumps(self.options_dict, sort_keys=True)


@dataclass(frozen=True)
class MapSpec:
    """A map (or TSPLIB file) of a suite: ``label`` names it in the tables, ``source`` says
    where it comes from (see the module docstring)."""

    label: str
    source: str
    kind: str = "map"  # "map" or "tsplib"


@dataclass(frozen=True)
class RunSpec:
    index: int
    map: MapSpec
    seed: int
    config: Config

    @property
    def instance_key(self) -> tuple:
        """Runs with the same key share one instance (tiling or TSPLIB problem)."""
        c = self.config
        if self.map.kind == "tsplib":
            return ("tsplib", self.map.source)
        return ("map", self.map.source, self.workspace_seed, self.tiling_seed, c.robot,
                c.tiling, c.tiling_time_limit)

    @property
    def workspace_seed(self) -> int | None:
        """The seed a generated workspace is drawn from (None for maps that are given)."""
        if self.map.source.split(":")[0] not in GENERATORS:
            return None
        fixed = _generator_fixed_seed(self.map.source)
        return self.seed if fixed is None else fixed

    @property
    def tiling_seed(self) -> int:
        return self.seed if self.config.tiling_seed is None else self.config.tiling_seed


@dataclass(frozen=True)
class Suite:
    name: str
    kind: str  # "maps" or "tsplib"
    runs: tuple[RunSpec, ...]
    source: str = ""  # the file or the built-in's description
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def maps(self) -> list[MapSpec]:
        seen: dict[str, MapSpec] = {}
        for r in self.runs:
            seen.setdefault(r.map.label, r.map)
        return list(seen.values())

    @property
    def solvers(self) -> list[str]:
        return list(dict.fromkeys(r.config.solver for r in self.runs))

    @property
    def seeds(self) -> list[int]:
        return sorted({r.seed for r in self.runs})


# --------------------------------------------------------------------------- helpers


def _generator_fixed_seed(source: str) -> int | None:
    parts = source.split(":")
    if parts[0] in GENERATORS and len(parts) == 3:
        return int(parts[2])
    return None


def check_generator(source: str, where: str) -> None:
    parts = source.split(":")
    if parts[0] not in GENERATORS:
        return
    ok = len(parts) in (2, 3) and all(p.isdigit() for p in parts[1:]) and int(parts[1]) >= 2
    if not ok:
        raise SuiteError(f"{where}: map '{source}': expected {parts[0]}:N or {parts[0]}:N:SEED "
                         "with N >= 2 tiles")


def check_solver(name: str, where: str) -> None:
    try:
        _check_solver_name(name)
    except solvers.SolverError as exc:
        raise SuiteError(f"{where}: {exc}") from None


def parse_solvers(text: str, where: str = "--solvers") -> list[str]:
    names = [s.strip() for s in text.split(",")]
    if not text.strip() or any(not s for s in names):
        raise SuiteError(f"{where}: expected a comma-separated list of solvers, got {text!r}")
    for s in names:
        check_solver(s, where)
    return names


def seed_list(value, where: str) -> list[int]:
    """``N`` means seeds 0..N-1; a list is taken as given."""
    if isinstance(value, bool):
        raise SuiteError(f"{where}: expected a count or a list of seeds, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise SuiteError(f"{where}: expected at least 1 seed, got {value}")
        if value > MAX_BENCH_SEEDS:
            raise SuiteError(f"{where}: {value:,} seeds is above the limit of "
                             f"{MAX_BENCH_SEEDS:,}")
        return list(range(value))
    if isinstance(value, list) and len(value) > MAX_BENCH_SEEDS:
        raise SuiteError(f"{where}: {len(value):,} seeds is above the limit of "
                         f"{MAX_BENCH_SEEDS:,}")
    if isinstance(value, list) and value and all(
            isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value):
        if len(set(value)) != len(value):
            raise SuiteError(f"{where}: repeated seeds in {value}")
        return list(value)
    raise SuiteError(f"{where}: expected a count or a list of non-negative seeds, got {value!r}")


def tiling_seed_value(value, where: str) -> int | None:
    """``"run"`` (None: each run tiles with its own seed) or a fixed non-negative seed."""
    if value is None or value == "run":
        return None
    if isinstance(value, str) and value.isdigit():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise SuiteError(f"{where}: expected 'run' or a non-negative integer, got {value!r}")
    return value


def _time_limit(value, where: str) -> float | None:
    if value is None or value == "none":
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            value > 0 and math.isfinite(value)):
        raise SuiteError(f"{where}: expected a positive number of seconds, got {value!r}")
    return float(value)


def map_label(source: str) -> str:
    if source in DEFAULT_MAPS or source.split(":")[0] in GENERATORS:
        return source.replace(":", "-")
    return Path(source).stem


def expand(name: str, kind: str, maps: list[MapSpec], solver_names: list[str],
           seeds: list[int], base: dict[str, Any], options: dict[str, dict] | None = None,
           source: str = "", start: int = 0, where: str = "") -> list[RunSpec]:
    """Map × solver × seed runs (in that nesting order); ``base`` holds the :class:`Config`
    keys every run shares (checked here, errors name ``where``)."""
    options = options or {}
    configs = []
    for s in solver_names:
        opts = {}
        for stage in s.split("+"):  # per-solver options apply to every chain containing it
            opts.update(options.get(stage.strip(), {}))
        opts.update(options.get(s, {}))
        try:
            configs.append(Config.from_mapping({**base, "solver": s, "options": opts},
                                               where or name or "suite"))
        except ParamsError as exc:
            raise SuiteError(str(exc)) from None
    runs = []
    for m in maps:
        for cfg in configs:
            for seed in seeds:
                runs.append(RunSpec(start + len(runs), m, int(seed), cfg))
    return runs


# --------------------------------------------------------------------------- built-in suites


def builtin_suite(name: str, *, solver_names: list[str] | None = None, seeds: int | None = None,
                  time_limit: float | None | str = "default", sizes: list[int] | None = None,
                  tsplib_dir: str | None = None, max_n: int = DEFAULT_MAX_N,
                  profile: str = "paper", tiling_seed: int | None | str = "default") -> Suite:
    """``paper``, ``generated`` or ``tsplib`` (``tsplib:DIR`` is ``tsplib`` with ``tsplib_dir``)."""
    if name.startswith("tsplib:"):
        name, tsplib_dir = "tsplib", name.split(":", 1)[1]
    seeds_l = seed_list(DEFAULT_SEEDS if seeds is None else seeds, "--seeds")
    tl = DEFAULT_TIME_LIMIT if time_limit == "default" else _time_limit(time_limit,
                                                                          "--time-limit")
    if tiling_seed == "default":  # paper: one tiling per map (as the paper); else per run
        tiling_seed = PAPER_TILING_SEED if name == "paper" else None
    base = {"time_limit": tl, "profile": profile, "tiling_seed": tiling_seed}
    if name == "paper":  # the paper's tiler: backtracking, shapes in a seeded arbitrary order
        base["tiling"] = "backtrack"
        names = solver_names or default_paper_solvers()
        maps = [MapSpec(m, m) for m in PAPER_MAPS]
        return Suite("paper", "maps", tuple(expand("paper", "maps", maps, names, seeds_l, base,
                                                   paper_sweep_options())),
                     "built-in: the paper's scenario1 (also its testbed) and scenario2 maps, "
                     "zigzag/spiral with the paper's threshold rule")
    if name == "generated":
        names = solver_names or ["zigzag", "spiral", "nearest+oropt", "auto", "aco", "ortools"]
        maps = [MapSpec(f"{g}-{n}", f"{g}:{n}") for n in (sizes or GENERATED_SIZES)
                for g in GENERATORS]
        return Suite("generated", "maps",
                     tuple(expand("generated", "maps", maps, names, seeds_l, base)),
                     "built-in: random rooms and office floors (workspace drawn from the seed)")
    if name == "tsplib":
        if not tsplib_dir:
            raise SuiteError("suite tsplib: give the folder as --suite tsplib:DIR or "
                             "--tsplib-dir DIR")
        names = solver_names or ["nearest+2opt+oropt", "aco", "ortools", "lkh"]
        maps = tsplib_maps(tsplib_dir, max_n, "suite tsplib")
        return Suite("tsplib", "tsplib",
                     tuple(expand("tsplib", "tsplib", maps, names, seeds_l, base)),
                     f"built-in: TSPLIB files in {tsplib_dir} with n <= {max_n}")
    raise SuiteError(f"unknown suite '{name}' (built-in suites: paper, generated, tsplib:DIR; "
                     "or a suite .toml file)")


def default_paper_solvers() -> list[str]:
    names = list(PAPER_SOLVERS)
    for rl in ("rl-ppo", "rl-ppo-pure"):
        spec = solvers.SPECS.get(rl)
        if spec is not None and spec.installed:
            names.append(rl)
    return names


def paper_sweep_options() -> dict[str, dict]:
    """zigzag and spiral with the paper's linking rule: the next waypoint nearer than 5 grid
    cells when there is one (``paper_tables.SWEEP_THRESHOLD_CELLS`` x the built-in robot's
    cell side, 5 x 0.297 m = 1.485 m)."""
    from htetran_opt.model.paper_tables import SWEEP_THRESHOLD_CELLS
    from htetran_opt.model.robot import load_robot

    threshold = SWEEP_THRESHOLD_CELLS * load_robot().cell_size_m
    return {"zigzag": {"threshold_m": threshold}, "spiral": {"threshold_m": threshold}}


def tsplib_maps(folder: str | Path, max_n: int, where: str) -> list[MapSpec]:
    from solvers.tsplib import read_tsplib

    if isinstance(max_n, bool) or not isinstance(max_n, int) or max_n < 2:
        raise SuiteError(f"{where}: the largest TSPLIB dimension (--max-n) must be an "
                         f"integer >= 2, got {max_n!r}")
    folder = Path(folder)
    if not folder.is_dir():
        raise SuiteError(f"{where}: {folder}: no such folder")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".tsp", ".atsp"))
    out = []
    for p in files:
        n = _tsplib_dimension(p)
        if n is None:
            try:
                n = read_tsplib(p).dimension
            except solvers.SolverError:
                n = 0  # unreadable: keep it, the run records the error
        if n <= max_n:
            out.append(MapSpec(p.stem, str(p.resolve()), "tsplib"))
    if not out:
        raise SuiteError(f"{where}: {folder}: no .tsp/.atsp files with n <= {max_n}")
    return out


def _tsplib_dimension(path: Path) -> int | None:
    try:
        with path.open() as fh:
            for _, line in zip(range(40), fh, strict=False):
                key, sep, value = line.partition(":")
                if sep and key.strip().upper() == "DIMENSION":
                    return int(value.strip())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return None


def with_objectives(suite: Suite, objectives: list[str]) -> Suite:
    """The suite with every run repeated under each objective (``plan --objective`` names,
    e.g. ``time,energy,weighted:0.25``), map x solver x objective x seed; the runs of a map
    and seed still share one tiling. TSPLIB suites have no objectives but the tour cost."""
    if suite.kind != "maps":
        raise SuiteError("--objectives: only suites of maps have objectives (TSPLIB files are "
                         "toured on their own costs)")
    names = []
    for o in objectives:
        try:
            names.append(check_objective(o.strip()))
        except ParamsError as exc:
            raise SuiteError(f"--objectives: {exc.reason}") from None
    if not names:
        raise SuiteError("--objectives: expected at least one objective name")
    runs: list[RunSpec] = []
    groups: dict[tuple, list[RunSpec]] = {}
    for r in suite.runs:  # keep the suite's map x solver order, objectives inside it
        groups.setdefault((r.map.label, r.config.solver, r.config.options), []).append(r)
    for members in groups.values():
        for name in dict.fromkeys(names):
            for r in members:
                runs.append(RunSpec(len(runs), r.map, r.seed, replace(r.config, objective=name)))
    notes = (*suite.notes, f"objectives: {', '.join(dict.fromkeys(names))}")
    return Suite(suite.name, suite.kind, tuple(runs), suite.source, notes)
