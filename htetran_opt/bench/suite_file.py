"""Suite files (TOML; format in the README, "Benchmarks"; an example is
``benchmarks/suites/example.toml``) and :func:`resolve_suite`, which finds a suite by name:
a built-in (:func:`~htetran_opt.bench.suites.builtin_suite`) or a file.

A file's keys are the suite's (maps, solvers, seeds, groups, per-solver option tables) and
the :class:`~htetran_opt.bench.suites.Config` fields it may set; the values are checked by
``Config.from_mapping`` (:class:`~htetran_opt.planning.params.PlanParams`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from htetran_opt.bench.suites import (
    DEFAULT_MAX_N,
    DEFAULT_SEEDS,
    GENERATORS,
    MapSpec,
    RunSpec,
    Suite,
    SuiteError,
    builtin_suite,
    check_generator,
    check_solver,
    expand,
    map_label,
    seed_list,
    tsplib_maps,
)
from htetran_opt.maps.builtin import DEFAULT_MAPS

_TOP_KEYS = {"name", "kind", "maps", "tsplib_dir", "max_n", "solvers", "seeds", "time_limit",
             "profile", "tiling", "tiling_time_limit", "tiling_seed", "travel", "closed",
             "robot", "motion", "bound_time_limit", "options", "group"}
_GROUP_KEYS = _TOP_KEYS - {"name", "kind", "group", "tsplib_dir", "max_n"}
#: Suite keys that are :class:`Config` fields (the rest say what to run).
_CONFIG_KEYS = ("time_limit", "profile", "tiling", "tiling_time_limit", "tiling_seed", "travel",
                "closed", "robot", "motion", "bound_time_limit")


def load_suite_file(path: str | Path, *, solver_names: list[str] | None = None,
                    seeds: int | None = None, time_limit: float | None | str = "default"
                    ) -> Suite:
    """Read a suite TOML file; command-line ``solver_names``/``seeds``/``time_limit`` override
    the file's top-level values (and every group's)."""
    path = Path(path)
    where = str(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SuiteError(f"unknown suite '{path}' (built-in suites: paper, generated, "
                         "tsplib:DIR; or a suite .toml file)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SuiteError(f"{where}: cannot read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{where}: not valid TOML ({exc})") from None
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        raise SuiteError(f"{where}: unknown key(s) {', '.join(unknown)}; expected "
                         f"{', '.join(sorted(_TOP_KEYS))}")
    kind = doc.get("kind", "maps")
    if kind not in ("maps", "tsplib"):
        raise SuiteError(f"{where}: kind: expected 'maps' or 'tsplib', got {kind!r}")
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise SuiteError(f"{where}: name: expected a non-empty string")
    overrides = {}
    if solver_names:
        overrides["solvers"] = solver_names
    if seeds is not None:
        overrides["seeds"] = seeds
    if time_limit != "default":
        overrides["time_limit"] = time_limit
    top = {k: v for k, v in doc.items() if k not in ("group", "name", "kind")}
    groups = doc.get("group", [])
    if not isinstance(groups, list) or not all(isinstance(g, dict) for g in groups):
        raise SuiteError(f"{where}: group: expected [[group]] tables")
    if kind == "tsplib":
        folder = doc.get("tsplib_dir")
        if not isinstance(folder, str):
            raise SuiteError(f"{where}: tsplib_dir: a suite of kind 'tsplib' needs the folder")
        folder_path = (path.parent / folder) if not Path(folder).is_absolute() else Path(folder)
        max_n = doc.get("max_n", DEFAULT_MAX_N)
        if isinstance(max_n, bool) or not isinstance(max_n, int) or max_n < 2:
            raise SuiteError(f"{where}: max_n: expected an integer >= 2, got {max_n!r}")
        top["maps"] = tsplib_maps(folder_path, max_n, where)
    specs: list[tuple[dict, int | None]] = [] if groups else [(top, None)]
    for k, g in enumerate(groups):
        bad = sorted(set(g) - _GROUP_KEYS)
        if bad:
            raise SuiteError(f"{where}: group {k + 1}: unknown key(s) {', '.join(bad)}; "
                             f"expected {', '.join(sorted(_GROUP_KEYS))}")
        merged = dict(top)
        merged.update(g)
        if "options" in g:  # per-solver option tables merge with the top-level ones
            merged["options"] = {**top.get("options", {}), **g["options"]}
        specs.append((merged, k + 1))
    _check_option_names(where, top, groups, [spec for spec, _ in specs])
    runs: list[RunSpec] = []
    for spec, gi in specs:
        spec = {**spec, **overrides}
        at = where if gi is None else f"{where}: group {gi}"
        runs += _expand_spec(spec, at, path.parent, kind, start=len(runs))
    if not runs:
        raise SuiteError(f"{where}: the suite has no runs")
    return Suite(name, kind, tuple(runs), where)


def _check_option_names(where: str, top: dict, groups: list[dict], specs: list[dict]) -> None:
    """Every [options.NAME] table must name a solver (or a chain stage) the suite runs: a
    misspelt name would be ignored silently."""
    used = set()
    for spec in specs:
        names = spec.get("solvers")
        for s in [names] if isinstance(names, str) else (names if isinstance(names, list) else []):
            if isinstance(s, str):
                used.add(s)
                used.update(stage.strip() for stage in s.split("+"))
    for table in [top.get("options")] + [g.get("options") for g in groups]:
        for name in table if isinstance(table, dict) else ():
            if name not in used:
                raise SuiteError(f"{where}: options.{name}: {name!r} is not a solver of this "
                                 f"suite (its solvers: {', '.join(sorted(used)) or 'none'})")


def _expand_spec(spec: dict, where: str, base_dir: Path, kind: str, start: int) -> list[RunSpec]:
    def get(key, types, default):
        value = spec.get(key, default)
        if value is not default and not isinstance(value, types):
            raise SuiteError(f"{where}: {key}: expected {_typename(types)}, got {value!r}")
        return value

    if kind == "tsplib":
        maps = spec["maps"]
    else:
        raw = spec.get("maps")
        if not isinstance(raw, list) or not raw or not all(isinstance(m, str) and m
                                                           for m in raw):
            raise SuiteError(f"{where}: maps: expected a non-empty list of map names or paths")
        maps = []
        for m in raw:
            check_generator(m, where)
            source = m
            if m not in DEFAULT_MAPS and m.split(":")[0] not in GENERATORS:
                p = Path(m)
                source = str(p if p.is_absolute() else (base_dir / p))
            maps.append(MapSpec(map_label(m), source))
        labels = [m.label for m in maps]
        if len(set(labels)) != len(labels):
            raise SuiteError(f"{where}: maps: two maps share the label (file stem) "
                             f"{next(x for x in labels if labels.count(x) > 1)!r}")
    names = spec.get("solvers")
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, list) or not names or not all(isinstance(s, str) for s in names):
        raise SuiteError(f"{where}: solvers: expected a non-empty list of solver names")
    for s in names:
        check_solver(s, where)
    seeds = seed_list(spec.get("seeds", DEFAULT_SEEDS), f"{where}: seeds")
    base = {k: spec[k] for k in _CONFIG_KEYS if k in spec}
    robot = base.get("robot")
    if isinstance(robot, str) and not Path(robot).is_absolute():
        base["robot"] = str(base_dir / robot)
    options = get("options", dict, {})
    for k, v in options.items():
        if not isinstance(v, dict):
            raise SuiteError(f"{where}: options.{k}: expected a table of solver options")
    return expand("", kind, maps, names, seeds, base, options, start=start, where=where)


def _typename(types) -> str:
    if isinstance(types, tuple):
        return " or ".join(t.__name__ for t in types)
    return {"str": "a string", "bool": "true or false", "dict": "a table"}.get(
        types.__name__, types.__name__)


def resolve_suite(name: str, **kw) -> Suite:
    """A built-in suite by name, else a suite file (``.toml``); unknown names raise
    :class:`SuiteError`."""
    base = name.split(":", 1)[0]
    if base in ("paper", "generated", "tsplib"):
        return builtin_suite(name, **kw)
    if name.endswith(".toml") or Path(name).is_file():
        file_kw = {k: kw[k] for k in ("solver_names", "seeds", "time_limit") if k in kw}
        return load_suite_file(name, **file_kw)
    raise SuiteError(f"unknown suite '{name}' (built-in suites: paper, generated, tsplib:DIR; "
                     "or a suite .toml file)")
