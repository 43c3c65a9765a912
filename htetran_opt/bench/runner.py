"""Running a suite: instances (tilings, TSPLIB problems), lower bounds, then the runs.

Three kinds of task, all module-level functions that never raise (a failure comes back as a
record with its error), so any executor can run them:

* :func:`instance_task` per map × seed (one tiling shared by every solver of that seed, so
  the solvers compare on the same waypoints) or per TSPLIB file (its problem and the known
  optimum, from an ``OPTIMA.txt``-like file or a ``*.opt.tour`` beside it);
* :func:`bound_task` once per distinct instance without a known optimum: a lower bound from
  :func:`solvers.bounds.lower_bound` on exactly the region problems the pipeline builds;
* :func:`run_task` per map × solver × seed: the pipeline's
  :func:`~htetran_opt.planning.pipeline.plan` on the shared tiling, the trajectory report of
  :mod:`htetran_opt.motion`, the plan.png bytes.

:func:`run_suite` drives them on an executor and returns one row (a dict, the CSV columns) per
run, in suite order whatever order they finished in.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
import sys
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

import solvers
from htetran_opt.bench.suites import GENERATORS, Config, RunSpec, Suite

#: CSV columns, in order (see the README, "Benchmarks").
COLUMNS = (
    "run", "suite", "map", "map_source", "seed", "solver", "options", "effective_options",
    "time_limit_s", "profile",
    "tiling", "tiling_time_limit_s", "tiling_seed", "travel", "closed", "robot", "motion",
    "status", "error",
    "n", "regions", "uncovered_share", "tiling_id",
    "cost", "cost_translation", "cost_transformation", "cost_orientation",
    "energy_J", "energy_translation_J", "energy_transformation_J", "energy_orientation_J",
    "time_s", "path_length_m",
    "compute_time_s", "tiling_time_s", "tiling_capped", "motion_time_s",
    "solver_status", "tour_cost", "lower_bound", "bound_source", "gap",
    "pareto", "pareto_et", "pareto_objectives", "plan_png",
)
#: Columns that depend on wall-clock measurements (they differ between repeats).
TIMING_COLUMNS = ("compute_time_s", "tiling_time_s", "tiling_capped", "motion_time_s", "pareto")


def _err(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


# --------------------------------------------------------------------------- trajectory adapter


def trajectory_metrics(plan, mode: str = "sequential") -> dict[str, float] | None:
    """Energy [J], time [s] and the energy split of ``plan``'s trajectories, from
    :mod:`htetran_opt.motion` (``plan_motion(plan).totals()``); None when that module is
    not available (the columns are then left empty, never estimated)."""
    try:
        from htetran_opt.motion.assemble import plan_motion
    except ImportError:
        return None
    tot = plan_motion(plan, mode=mode).totals()
    return {
        "energy_J": tot["energy_J"],
        "energy_translation_J": tot["translation_J"],
        "energy_transformation_J": tot["transformation_J"],
        "energy_orientation_J": tot["orientation_J"],
        "time_s": tot["time_s"],
    }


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
        from dataclasses import replace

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


def tiling_hash(tiling) -> str:
    h = hashlib.sha1()
    for a in (tiling.workspace.free, tiling.morph, tiling.rot, tiling.offset, tiling.region,
              tiling.uncovered):
        arr = np.ascontiguousarray(a)
        h.update(str(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()[:16]


def path_length(plan) -> float:
    """2-D distance driven [m]: the routed move lengths (straight where not routed); a closed
    tour includes its return."""
    total = 0.0
    xy = plan.tiles.xy
    for tour in plan.tours:
        moves = getattr(tour, "moves", None)
        if moves:
            total += float(sum(m.length_m for m in moves))
            continue
        order = list(tour.order)
        if len(order) < 2:
            continue
        pts = xy[order + ([order[0]] if plan.closed and len(order) > 2 else [])]
        total += float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    return total


# --------------------------------------------------------------------------- TSPLIB references


def read_optima_file(path: Path) -> dict[str, float]:
    """``name ... value`` lines (comments after ``#``): the last number on a line is the
    optimum of the instance named by its first token (OPTIMA.txt, ``name : value``, ...)."""
    out = {}
    for line in path.read_text(errors="replace").splitlines():
        line = line.split("#", 1)[0].replace(":", " ").strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2:
            continue
        for tok in reversed(tokens[1:]):
            try:
                value = float(tok)
            except ValueError:
                continue
            if math.isfinite(value):
                out[tokens[0]] = value
            break
    return out


_OPTIMA_NAMES = ("OPTIMA.txt", "optima.txt", "solutions", "solutions.txt", "bestSolutions.txt")


def tsplib_reference(path: Path, problem) -> tuple[float, str] | None:
    """The proven optimum of a TSPLIB file: from an OPTIMA.txt-like file in its folder, else
    the cost of ``<name>.opt.tour`` beside it; None when neither exists."""
    from solvers.tsplib import read_tour

    for fname in _OPTIMA_NAMES:
        f = path.parent / fname
        if f.is_file():
            table = read_optima_file(f)
            if path.stem in table:
                return table[path.stem], f"optimum ({fname})"
    tour = path.with_name(path.stem + ".opt.tour")
    if tour.is_file():
        order = read_tour(tour)
        return float(problem.cost_of(problem.check_order(order))), f"optimum ({tour.name})"
    return None


# --------------------------------------------------------------------------- tasks


def instance_task(run: RunSpec) -> dict:
    """The shared instance of ``run`` (its tiling, or its TSPLIB problem)."""
    t0 = time.perf_counter()
    try:
        if run.map.kind == "tsplib":
            from solvers.tsplib import read_tsplib

            inst = read_tsplib(run.map.source)
            ref = tsplib_reference(Path(run.map.source), inst.problem)
            return {"ok": True, "problem": inst.problem, "reference": ref,
                    "hash": run.map.source, "tiling_time_s": None}
        from htetran_opt.model.robot import load_robot
        from htetran_opt.tiling import tile

        robot = load_robot(run.config.robot)
        ws = build_workspace(run.map.source, run.workspace_seed, robot.cell_size_m)
        tiling = tile(ws, run.config.tiling, time_limit=run.config.tiling_time_limit,
                      seed=run.tiling_seed)
        wall = time.perf_counter() - t0
        return {"ok": True, "tiling": tiling, "hash": tiling_hash(tiling), "reference": None,
                "tiling_time_s": wall,
                "tiling_capped": tiling_capped(tiling, wall, run.config.tiling_time_limit)}
    except Exception as exc:  # noqa: BLE001 - recorded with the runs that needed it
        return {"ok": False, "error": _err(exc)}


def _flag_in(stats) -> bool:
    if isinstance(stats, dict):
        return bool(stats.get("wall_capped")) or any(_flag_in(v) for v in stats.values())
    if isinstance(stats, (list, tuple)):
        return any(_flag_in(v) for v in stats)
    return False


def tiling_capped(tiling, wall_s: float, time_limit: float) -> bool:
    """Whether the tiling may have been cut by a wall-clock cap instead of CP-SAT's
    deterministic limit (then a rerun may tile differently): flagged in its stats, or it
    took longer than the CP-SAT cap of ``3 * time_limit + 10`` s."""
    return _flag_in(tiling.stats) or wall_s >= 0.98 * (3.0 * time_limit + 10.0)


def bound_key(run: RunSpec, instance: dict) -> tuple:
    c = run.config
    if run.map.kind == "tsplib":
        return ("tsplib", instance["hash"])
    return ("map", instance["hash"], c.robot, c.profile, c.closed, c.travel)


def bound_task(run: RunSpec, instance: dict) -> dict:
    """A lower bound per region problem (``solvers.bounds.lower_bound``, method ``auto``)."""
    from solvers.bounds import lower_bound

    t0 = time.perf_counter()
    try:
        if run.map.kind == "tsplib":
            value, method = lower_bound(instance["problem"],
                                        time_limit=run.config.bound_time_limit)
            return {"ok": True, "regions": {0: value}, "method": method,
                    "time_s": time.perf_counter() - t0}
        from htetran_opt.model.robot import load_robot

        robot = load_robot(run.config.robot)
        problems: list = []
        plan = plan_on_tiling(instance["tiling"], robot, run.config, run.seed, solver="nearest",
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
        return {"ok": True, "regions": out, "method": "+".join(sorted(methods)) or "none",
                "time_s": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001
        return {"ok": False, "error": _err(exc)}


def _png_bytes(plan, dpi: int) -> bytes:
    """render_plan's figure at about ``dpi`` (it draws at 120 dpi; scaled down here)."""
    import tempfile

    from PIL import Image

    from htetran_opt.files.render import render_plan

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "plan.png"
        render_plan(plan, p)
        img = Image.open(p)
        img.load()
    if dpi < 120:
        w, h = img.size
        img = img.resize((max(1, round(w * dpi / 120)), max(1, round(h * dpi / 120))),
                         Image.LANCZOS)
    img = img.convert("RGB").quantize(colors=128, method=Image.Quantize.FASTOCTREE)
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def base_row(suite_name: str, run: RunSpec) -> dict:
    c = run.config
    return {
        "run": run.index, "suite": suite_name, "map": run.map.label,
        "map_source": run.map.source, "seed": run.seed, "solver": c.solver,
        "options": c.options_json(), "time_limit_s": c.time_limit,
        "profile": c.profile if run.map.kind == "map" else None,
        "tiling": c.tiling if run.map.kind == "map" else None,
        "tiling_time_limit_s": c.tiling_time_limit if run.map.kind == "map" else None,
        "tiling_seed": run.tiling_seed if run.map.kind == "map" else None,
        "travel": c.travel if run.map.kind == "map" else None,
        "closed": c.closed, "robot": c.robot or ("default" if run.map.kind == "map" else None),
        "motion": c.motion if run.map.kind == "map" else None,
    }


def run_task(suite_name: str, run: RunSpec, instance: dict, render_dpi: int | None) -> dict:
    """One run: a row of :data:`COLUMNS` (status ``ok`` or ``failed`` with its error), plus
    ``_png`` (plan.png bytes) when ``render_dpi`` is given, and per-region solver bounds."""
    row = base_row(suite_name, run)
    try:
        if not instance.get("ok"):
            raise RuntimeError(f"instance: {instance.get('error')}")
        if run.map.kind == "tsplib":
            row.update(_tsplib_run(run, instance))
        else:
            row.update(_map_run(run, instance, render_dpi))
        row["status"], row["error"] = "ok", None
    except Exception as exc:  # noqa: BLE001 - a failing run is recorded and the rest go on
        row["status"], row["error"] = "failed", _err(exc)
        row["_traceback"] = traceback.format_exc(limit=6)
    return row


def _tsplib_run(run: RunSpec, instance: dict) -> dict:
    c = run.config
    problem = instance["problem"]
    res = solvers.solve(problem, c.solver, seed=run.seed, time_limit=c.time_limit,
                        **c.options_dict)
    if res.status is solvers.Status.FAILED:
        raise RuntimeError(f"solver failed: {res.message}")
    return {"n": problem.n, "regions": 1, "cost": res.cost, "tour_cost": res.cost,
            "effective_options": _effective(res),
            "compute_time_s": res.wall_time_s, "solver_status": res.status.value,
            "_solver_lb": {0: res.lower_bound}}


def _map_run(run: RunSpec, instance: dict, render_dpi: int | None) -> dict:
    from htetran_opt.model.robot import load_robot

    c = run.config
    robot = load_robot(c.robot)
    plan = plan_on_tiling(instance["tiling"], robot, c, run.seed)
    results = [t.result for t in plan.tours if t.result is not None]
    failed = [r for r in results if r.status is solvers.Status.FAILED]
    if failed:
        raise RuntimeError(f"solver failed: {failed[0].message}")
    t0 = time.perf_counter()
    traj = trajectory_metrics(plan, c.motion)
    motion_time = time.perf_counter() - t0 if traj is not None else None
    statuses = [r.status.value for r in results]
    rank = {"failed": 0, "time_limit": 1, "feasible": 2, "optimal": 3}
    out = {
        "n": len(plan.tiles), "regions": len(plan.tours), "tiling_id": instance.get("hash"),
        "uncovered_share": _uncovered_share(plan),
        "cost": plan.cost.total, "cost_translation": plan.cost.translation,
        "cost_transformation": plan.cost.transformation,
        "cost_orientation": plan.cost.orientation,
        "path_length_m": path_length(plan),
        "compute_time_s": float(sum(r.wall_time_s for r in results)),
        "tiling_time_s": instance.get("tiling_time_s"),
        "tiling_capped": instance.get("tiling_capped"),
        "motion_time_s": motion_time,
        "solver_status": min(statuses, key=rank.get) if statuses else "optimal",
        "tour_cost": float(sum(r.cost for r in results)),
        "effective_options": _effective(results[0]) if results else None,
        "_solver_lb": {int(t.region): (t.result.lower_bound if t.result is not None else 0.0)
                       for t in plan.tours},
    }
    out.update(traj or {})
    if render_dpi:
        out["_png"] = _png_bytes(plan, render_dpi)
    return out


def _effective(result) -> str:
    """The solver options in effect (defaults filled in), as JSON."""
    import json

    from solvers.result import _jsonable

    opts = {k: _jsonable(v) for k, v in result.options.items() if k not in ("seed", "time_limit")}
    return json.dumps(opts, sort_keys=True)


def _uncovered_share(plan) -> float:
    free = plan.workspace.n_free
    return float(len(plan.tiling.uncovered) / free) if free else 0.0


# --------------------------------------------------------------------------- gaps


def fill_gap(row: dict, solver_lb: dict, map_bound: dict | None, reference) -> None:
    """Set ``lower_bound``, ``bound_source`` and ``gap`` of an ok row.

    TSPLIB with a known optimum: gap to it. Otherwise per region the larger of the solver's
    own proven bound and the instance's bound from ``solvers.bounds``; ``bound_source`` says
    which gave the total (``solver``, the bound method such as ``lp``, or both joined by
    ``+`` when regions differ).
    """
    if row.get("status") != "ok":
        return
    if reference is not None:
        value, source = reference
        row["lower_bound"], row["bound_source"] = value, source
    else:
        mb = (map_bound or {}).get("regions") if map_bound and map_bound.get("ok") else None
        method = (map_bound or {}).get("method", "bound")
        total, sources = 0.0, set()
        for region, slb in solver_lb.items():
            cands = []
            if slb is not None:
                cands.append((float(slb), "solver"))
            if mb is not None and region in mb:
                cands.append((float(mb[region]), method))
            if not cands:
                total = None
                break
            value, src = max(cands, key=lambda t: t[0])
            total += value
            if value > 0 or len(solver_lb) == 1:
                sources.add(src)
        if total is None:
            row["lower_bound"], row["bound_source"] = None, None
            row["gap"] = None
            return
        row["lower_bound"], row["bound_source"] = total, "+".join(sorted(sources)) or "solver"
    lb, cost = row["lower_bound"], row["tour_cost"]
    row["gap"] = max(0.0, (cost - lb) / lb) if lb and lb > 0 else (0.0 if cost <= 0 else None)


# --------------------------------------------------------------------------- the driver


def first_seed_runs(suite: Suite) -> set[int]:
    """The runs whose plan.png is drawn: the first seed of every map × solver."""
    first: dict[tuple, int] = {}
    for r in suite.runs:
        k = (r.map.label, r.config.solver)
        if k not in first or r.seed < suite.runs[first[k]].seed:
            first[k] = r.index
    return set(first.values())


def run_suite(suite: Suite, executor, *, render_dpi: int | None = 80, progress: bool = True,
              log=None) -> tuple[list[dict], dict[int, bytes]]:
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
    instances: dict[tuple, dict] = {}
    bounds: dict[tuple, Any] = {}  # bound key -> handle, then result
    run_bound: dict[int, tuple] = {}
    rows: dict[int, dict] = {}
    pngs: dict[int, bytes] = {}
    bar = tqdm(total=len(suite.runs), desc=f"bench {suite.name}", unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    try:
        while pending:
            done, _ = executor.wait(list(pending))
            for handle in done:
                what, key = pending.pop(handle)
                try:
                    value = executor.result(handle)
                except Exception as exc:  # noqa: BLE001 - the task never ran to its end
                    value = {"ok": False, "error": f"executor: {_err(exc)}"}
                if what == "instance":
                    instances[key] = value
                    for r in by_key[key]:
                        if value.get("ok") and value.get("reference") is None:
                            bk = bound_key(r, value)
                            run_bound[r.index] = bk
                            if bk not in bounds:
                                bounds[bk] = None
                                pending[executor.submit(bound_task, r, value)] = ("bound", bk)
                        dpi = render_dpi if r.index in render else None
                        pending[executor.submit(run_task, suite.name, r, value, dpi)] = (
                            "run", r.index)
                elif what == "bound":
                    bounds[key] = value
                    if not value.get("ok"):
                        log(f"bench: lower bound for {key[1]} failed: {value.get('error')}")
                else:
                    if isinstance(value, dict) and "run" in value:
                        row = value
                    else:  # the executor lost the task
                        spec = suite.runs[key]
                        row = base_row(suite.name, spec)
                        row.update(status="failed", error=value.get("error"))
                    png = row.pop("_png", None)
                    if png:
                        pngs[row["run"]] = png
                    rows[row["run"]] = row
                    bar.update(1)
                    if row["status"] == "failed":
                        bar.write(f"bench: run {row['run']} ({row['map']}, {row['solver']}, "
                                  f"seed {row['seed']}) failed: {row['error']}")
    finally:
        bar.close()
    out = []
    for spec in suite.runs:
        row = rows[spec.index]
        slb = row.pop("_solver_lb", {}) or {}
        row.pop("_traceback", None)
        inst = instances.get(spec.instance_key, {})
        bound = bounds.get(run_bound.get(spec.index)) if spec.index in run_bound else None
        fill_gap(row, slb, bound, inst.get("reference"))
        out.append({k: row.get(k) for k in COLUMNS})
    return out, pngs


def safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", text).strip("_") or "x"
