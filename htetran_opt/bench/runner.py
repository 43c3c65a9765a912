"""Running a suite: instances (tilings, TSPLIB problems), lower bounds, then the runs.

Three kinds of task, all module-level functions that never raise (a failure comes back as a
record with its error; the records are typed, :mod:`.records`), so any executor can run them:

* :func:`instance_task` per map × seed (one tiling shared by every solver of that seed, so
  the solvers compare on the same waypoints) or per TSPLIB file (its problem and the known
  optimum, from an ``OPTIMA.txt``-like file or a ``*.opt.tour`` beside it);
* :func:`bound_task` once per distinct instance without a known optimum: a lower bound from
  :func:`solvers.bounds.lower_bound` on exactly the region problems the pipeline builds;
* :func:`run_task` per map × solver × seed: the pipeline's
  :func:`~htetran_opt.planning.pipeline.plan` on the shared tiling, the trajectory report of
  :mod:`htetran_opt.motion`, the plan.png bytes.

:func:`run_suite` drives them on an executor and returns one :class:`~.records.BenchRow` (the
CSV columns) per run, in suite order whatever order they finished in. What a run measures
besides the solver's result is in :mod:`.metrics`, what its gap is measured against in
:mod:`.gaps`.
"""

from __future__ import annotations

import re
import sys
import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Any

import solvers
from htetran_opt.bench.gaps import fill_gap, tsplib_reference
from htetran_opt.bench.metrics import (
    path_length,
    png_bytes,
    tiling_capped,
    tiling_hash,
    trajectory_metrics,
    uncovered_share,
)
from htetran_opt.bench.records import COLUMNS, BenchRow, Bound, Instance, RunOutcome
from htetran_opt.bench.suites import GENERATORS, Config, RunSpec, Suite

__all__ = ["COLUMNS", "TIMING_COLUMNS", "BenchRow", "run_suite"]

#: Columns that depend on wall-clock measurements (they differ between repeats).
TIMING_COLUMNS = ("compute_time_s", "tiling_time_s", "tiling_capped", "motion_time_s", "pareto")


def _err(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


# --------------------------------------------------------------------------- maps and plans


def build_workspace(source: str, seed: int, cell_size_m: float):
    """The workspace of a map source (see :mod:`htetran_opt.bench.suites`)."""
    from htetran_opt import instances
    from htetran_opt.maps.builtin import load_map

    parts = source.split(":")
    if parts[0] in GENERATORS and len(parts) in (2, 3):
        n = int(parts[1])
        wseed = int(parts[2]) if len(parts) == 3 else seed
        ws = getattr(instances, parts[0])(wseed, n, cell_size_m)
        return replace(ws, name=f"{parts[0]}-{n}-s{wseed}")
    return load_map(source, cell_size_m)


def plan_on_tiling(tiling, robot, config: Config, seed: int, *, solver: str | None = None,
                   capture: list | None = None):
    """:func:`htetran_opt.planning.pipeline.plan` on a given tiling with the run's parameters
    (``config.plan_params(seed)``; ``solver`` replaces its solver and options); each region's
    solver problem is appended to ``capture`` when given (for lower bounds)."""
    from htetran_opt.planning.pipeline import plan

    return plan(tiling.workspace, robot, config.plan_params(seed, solver), tiling=tiling,
                problem_hook=None if capture is None else capture.append)


# --------------------------------------------------------------------------- tasks


def instance_task(run: RunSpec) -> Instance:
    """The shared instance of ``run`` (its tiling, or its TSPLIB problem)."""
    t0 = time.perf_counter()
    try:
        if run.map.kind == "tsplib":
            from solvers.tsplib import read_tsplib

            inst = read_tsplib(run.map.source)
            ref = tsplib_reference(Path(run.map.source), inst.problem)
            return Instance(problem=inst.problem, reference=ref, hash=run.map.source)
        from htetran_opt.model.robot import load_robot
        from htetran_opt.tiling import tile

        robot = load_robot(run.config.robot)
        ws = build_workspace(run.map.source, run.workspace_seed, robot.cell_size_m)
        tiling = tile(ws, run.config.tiling, time_limit=run.config.tiling_time_limit,
                      seed=run.tiling_seed)
        wall = time.perf_counter() - t0
        return Instance(tiling=tiling, hash=tiling_hash(tiling), tiling_time_s=wall,
                        tiling_capped=tiling_capped(tiling, wall,
                                                    run.config.tiling_time_limit))
    except Exception as exc:  # noqa: BLE001 - recorded with the runs that needed it
        return Instance(error=_err(exc))


def bound_key(run: RunSpec, instance: Instance) -> tuple:
    c = run.config
    if run.map.kind == "tsplib":
        return ("tsplib", instance.hash)
    return ("map", instance.hash, c.robot, c.profile, c.closed, c.travel, c.objective)


def bound_task(run: RunSpec, instance: Instance) -> Bound:
    """A lower bound per region problem (``solvers.bounds.lower_bound``, method ``auto``)."""
    from solvers.bounds import lower_bound

    t0 = time.perf_counter()
    try:
        if run.map.kind == "tsplib":
            value, method = lower_bound(instance.problem,
                                        time_limit=run.config.bound_time_limit)
            return Bound({0: float(value)}, method, time.perf_counter() - t0)
        from htetran_opt.model.robot import load_robot

        robot = load_robot(run.config.robot)
        problems: list = []
        plan = plan_on_tiling(instance.tiling, robot, run.config, run.seed, solver="nearest",
                              capture=problems)
        regions = [t.region for t in plan.tours if t.result is not None]
        out, methods = {}, set()
        for region, problem in zip(regions, problems, strict=True):
            if not isinstance(problem, solvers.Problem):
                raise RuntimeError(f"no lower bound for a {type(problem).__name__} "
                                   f"({problem.n} tiles): solvers.bounds needs a dense matrix")
            value, method = lower_bound(problem, time_limit=run.config.bound_time_limit)
            out[int(region)] = float(value)
            methods.add(method)
        return Bound(out, "+".join(sorted(methods)) or "none", time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001
        return Bound(error=_err(exc))


def run_label(solver: str, objective: str | None) -> str:
    """How tables and plots name a run: the solver, and the objective unless the default."""
    return solver if objective in (None, "cost-weight") else f"{solver} [{objective}]"


def base_row(suite_name: str, run: RunSpec) -> BenchRow:
    """The run's configuration columns (a TSPLIB file has no map settings)."""
    c = run.config
    on_map = run.map.kind == "map"
    return BenchRow(
        run=run.index, suite=suite_name, map=run.map.label, map_source=run.map.source,
        seed=run.seed, solver=c.solver, objective=c.objective if on_map else None,
        label=run_label(c.solver, c.objective if on_map else None),
        options=c.options_json(), time_limit_s=c.time_limit,
        profile=c.profile if on_map else None, tiling=c.tiling if on_map else None,
        tiling_time_limit_s=c.tiling_time_limit if on_map else None,
        tiling_seed=run.tiling_seed if on_map else None, travel=c.travel if on_map else None,
        closed=c.closed, robot=c.robot or ("default" if on_map else None),
        motion=c.motion if on_map else None,
    )


def run_task(suite_name: str, run: RunSpec, instance: Instance,
             render_dpi: int | None) -> RunOutcome:
    """One run: its row of :data:`COLUMNS` (status ``ok`` or ``failed`` with its error), the
    plan.png bytes when ``render_dpi`` is given, and the solver's bounds per region."""
    row = base_row(suite_name, run)
    try:
        if not instance.ok:
            raise RuntimeError(f"instance: {instance.error}")
        if run.map.kind == "tsplib":
            values, png, bounds = _tsplib_run(run, instance)
        else:
            values, png, bounds = _map_run(run, instance, render_dpi)
        return RunOutcome(replace(row, **values, status="ok", error=None), png, bounds)
    except Exception as exc:  # noqa: BLE001 - a failing run is recorded and the rest go on
        return RunOutcome(replace(row, status="failed", error=_err(exc)),
                          traceback=traceback.format_exc(limit=6))


def _tsplib_run(run: RunSpec, instance: Instance):
    c = run.config
    problem = instance.problem
    res = solvers.solve(problem, c.solver, seed=run.seed, time_limit=c.time_limit,
                        **c.options_dict)
    if res.status is solvers.Status.FAILED:
        raise RuntimeError(f"solver failed: {res.message}")
    return {"n": problem.n, "regions": 1, "cost": res.cost, "tour_cost": res.cost,
            "effective_options": _effective(res),
            "compute_time_s": res.wall_time_s, "solver_status": res.status.value}, None, {
                0: res.lower_bound}


def _map_run(run: RunSpec, instance: Instance, render_dpi: int | None):
    from htetran_opt.model.robot import load_robot

    c = run.config
    robot = load_robot(c.robot)
    plan = plan_on_tiling(instance.tiling, robot, c, run.seed)
    results = [t.result for t in plan.tours if t.result is not None]
    failed = [r for r in results if r.status is solvers.Status.FAILED]
    if failed:
        raise RuntimeError(f"solver failed: {failed[0].message}")
    t0 = time.perf_counter()
    traj = trajectory_metrics(plan, c.motion, c.speed)
    motion_time = time.perf_counter() - t0 if traj is not None else None
    statuses = [r.status.value for r in results]
    rank = {"failed": 0, "time_limit": 1, "feasible": 2, "optimal": 3}
    out = {
        "n": len(plan.tiles), "regions": len(plan.tours), "tiling_id": instance.hash,
        "uncovered_share": uncovered_share(plan),
        "cost": plan.cost.total, "cost_translation": plan.cost.translation,
        "cost_transformation": plan.cost.transformation,
        "cost_orientation": plan.cost.orientation,
        "path_length_m": path_length(plan),
        "compute_time_s": float(sum(r.wall_time_s for r in results)),
        "tiling_time_s": instance.tiling_time_s,
        "tiling_capped": instance.tiling_capped,
        "motion_time_s": motion_time,
        "solver_status": min(statuses, key=rank.get) if statuses else "optimal",
        "tour_cost": float(sum(r.cost for r in results)),
        "effective_options": _effective(results[0]) if results else None,
    }
    out.update(traj or {})
    bounds = {int(t.region): (t.result.lower_bound if t.result is not None else 0.0)
              for t in plan.tours}
    return out, (png_bytes(plan, render_dpi) if render_dpi else None), bounds


def _effective(result) -> str:
    """The solver options in effect (defaults filled in), as JSON."""
    import json

    opts = {k: solvers.jsonable(v) for k, v in result.options.items()
            if k not in ("seed", "time_limit")}
    return json.dumps(opts, sort_keys=True)


# --------------------------------------------------------------------------- the driver


def first_seed_runs(suite: Suite) -> set[int]:
    """The runs whose plan.png is drawn: the first seed of every map × solver."""
    first: dict[tuple, int] = {}
    for r in suite.runs:
        k = (r.map.label, r.config.solver, r.config.objective)
        if k not in first or r.seed < suite.runs[first[k]].seed:
            first[k] = r.index
    return set(first.values())


def run_suite(suite: Suite, executor, *, render_dpi: int | None = 80, progress: bool = True,
              log=None) -> tuple[list[BenchRow], dict[int, bytes]]:
    """Run every run of ``suite`` on ``executor``; (rows in suite order, {run: png bytes})."""
    from tqdm import tqdm

    log = log or (lambda msg: print(msg, file=sys.stderr))
    render = first_seed_runs(suite) if render_dpi else set()
    by_key: dict[tuple, list[RunSpec]] = {}
    for r in suite.runs:
        by_key.setdefault(r.instance_key, []).append(r)
    pending: dict[Any, tuple] = {}
    for key, runs in by_key.items():
        pending[executor.submit(instance_task, runs[0])] = ("instance", key)
    instances: dict[tuple, Instance] = {}
    bounds: dict[tuple, Bound | None] = {}  # bound key -> None while running, then the bound
    run_bound: dict[int, tuple] = {}
    outcomes: dict[int, RunOutcome] = {}
    bar = tqdm(total=len(suite.runs), desc=f"bench {suite.name}", unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    try:
        while pending:
            done, _ = executor.wait(list(pending))
            for handle in done:
                what, key = pending.pop(handle)
                try:
                    value = executor.result(handle)
                    lost = None
                except Exception as exc:  # noqa: BLE001 - the task never ran to its end
                    value, lost = None, f"executor: {_err(exc)}"
                if what == "instance":
                    inst = value if lost is None else Instance(error=lost)
                    instances[key] = inst
                    for r in by_key[key]:
                        if inst.ok and inst.reference is None:
                            bk = bound_key(r, inst)
                            run_bound[r.index] = bk
                            if bk not in bounds:
                                bounds[bk] = None
                                pending[executor.submit(bound_task, r, inst)] = ("bound", bk)
                        dpi = render_dpi if r.index in render else None
                        pending[executor.submit(run_task, suite.name, r, inst, dpi)] = (
                            "run", r.index)
                elif what == "bound":
                    bounds[key] = value if lost is None else Bound(error=lost)
                    if not bounds[key].ok:
                        log(f"bench: lower bound for {key[1]} failed: {bounds[key].error}")
                else:
                    if lost is not None:
                        value = RunOutcome(replace(base_row(suite.name, suite.runs[key]),
                                                   status="failed", error=lost))
                    outcomes[key] = value
                    row = value.row
                    bar.update(1)
                    if row.status == "failed":
                        bar.write(f"bench: run {row.run} ({row.map}, {row.solver}, "
                                  f"seed {row.seed}) failed: {row.error}")
    finally:
        bar.close()
    out, pngs = [], {}
    for spec in suite.runs:
        outcome = outcomes[spec.index]
        if outcome.png:
            pngs[spec.index] = outcome.png
        inst = instances.get(spec.instance_key)
        bound = bounds.get(run_bound[spec.index]) if spec.index in run_bound else None
        out.append(fill_gap(outcome.row, outcome.solver_bounds, bound,
                            None if inst is None else inst.reference))
    return out, pngs


def safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", text).strip("_") or "x"
