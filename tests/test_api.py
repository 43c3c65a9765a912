"""The Python façade: htetran_opt.plan from a name, a path, a grid, an occupancy grid or an
OccupancyGrid-like message, with the default robot and parameters; save() writes the files;
the README's Python example runs as written."""

import json
import re
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import htetran_opt as ht
from htetran_opt.planning import pipeline

README = Path(__file__).resolve().parent.parent / "README.md"


def test_plan_by_name_is_the_pipeline_with_defaults(robot):
    # the plan records the pose choice and the drive pace the objective resolved (None: off
    # and full pace for cost-weight)
    assert ht.plan("scenario2").params == replace(ht.PlanParams(), pose_choice=False, pace=1.0)
    # the same plan as the pipeline's (deterministic choices: a wall-clock-limited default
    # solver could differ between two runs on a loaded machine)
    fixed = {"solver": "zigzag", "tiling": "backtrack"}
    p = ht.plan("scenario2", **fixed)
    ref = pipeline.plan(ht.load_map("scenario2", robot.cell_size_m), robot,
                        ht.PlanParams(**fixed))
    assert p.order == ref.order
    assert p.cost == ref.cost and isinstance(p.cost, ht.CostBreakdown)
    assert p.cost.total == pytest.approx(p.cost.translation + p.cost.transformation
                                         + p.cost.orientation)


def test_keyword_changes_and_positional_pipeline_form(robot):
    ws = ht.from_text("....\n....\n", robot.cell_size_m)
    p = ht.plan(ws, solver="zigzag", seed=2, closed=False)
    assert (p.solver, p.seed, p.closed) == ("zigzag", 2, False)
    q = ht.plan(ws, robot, ht.PlanParams(solver="zigzag", seed=2, closed=False))
    assert q.order == p.order
    with pytest.raises(ht.ParamsError, match="did you mean 'solver'"):
        ht.plan(ws, solvr="aco")


def test_numpy_grid_occupancy_grid_and_message(robot):
    cells = np.ones((3, 4), dtype=int)
    cells[0, 0] = 0  # row 0 is the bottom
    p = ht.plan(cells)
    assert p.workspace.shape == (3, 4) and not p.workspace.free[0, 0].any()
    assert len(p.tiles) == 11
    # the same room as an occupancy grid at 1/6 of a cell per grid cell: 0 free, 100 wall
    res = robot.cell_size_m / 6
    occ = np.kron(1 - cells, np.ones((6, 6), dtype=int)) * 100
    g = ht.plan(occ, resolution_m=res)
    assert np.array_equal(g.workspace.free, p.workspace.free)
    unknown = occ.copy()
    unknown[-6:, -6:] = -1  # an unknown top-right cell is not floor
    assert ht.workspace(unknown, resolution_m=res).n_free == p.workspace.n_free - 4
    info = SimpleNamespace(width=occ.shape[1], height=occ.shape[0], resolution=res,
                           origin=SimpleNamespace(position=SimpleNamespace(x=1.0, y=-2.0)))
    msg = SimpleNamespace(info=info, data=occ.ravel().tolist())
    ws = ht.workspace(msg)
    assert np.array_equal(ws.free, p.workspace.free) and tuple(ws.origin) == (1.0, -2.0)
    with pytest.raises(ht.MapError, match="-1 \\(unknown\\) or 0..100"):
        ht.workspace(occ + 1000, resolution_m=res)
    with pytest.raises(ht.HtetranError, match="expected a map name"):
        ht.plan(3.5)


def test_save_writes_plan_and_trajectory_files(tmp_path):
    p = ht.plan("scenario2", solver="zigzag")
    written = ht.save(p, tmp_path / "out", export="csv,json")
    names = sorted(w.name for w in written)
    assert names == ["plan.json", "plan.png", "trajectory.csv", "trajectory.json"]
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["solver"] == "zigzag" and doc["cost"] == p.cost.to_dict()
    assert list(doc["cost"]) == ["translation", "transformation", "orientation", "total"]
    assert doc["trajectory"]["export"]["files"] == ["trajectory.csv", "trajectory.json"]
    with pytest.raises(ht.HtetranError, match="unknown format 'pdf'"):
        ht.save(p, tmp_path / "bad", export=("pdf",))
    assert not (tmp_path / "bad").exists()


def _readme_python_block() -> str:
    text = README.read_text()
    section = text.split("\n## Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "README's Python section has no python block"
    return blocks[0]


def test_readme_python_example_runs(tmp_path, monkeypatch):
    code = _readme_python_block()
    assert len([ln for ln in code.splitlines() if ln.strip() and not ln.startswith("#")]) <= 8
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "out" / "plan.json").is_file()
    assert (tmp_path / "out" / "trajectory.csv").is_file()


def test_public_names_never_shadow_a_subpackage():
    """``from htetran_opt import motion`` must give the package, not a façade function."""
    import importlib
    import pkgutil
    import types

    for info in pkgutil.iter_modules(ht.__path__):
        if info.name.startswith("_"):  # __main__ runs the command line
            continue
        importlib.import_module(f"htetran_opt.{info.name}")
        assert isinstance(getattr(ht, info.name), types.ModuleType), info.name
