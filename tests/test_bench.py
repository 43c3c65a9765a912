"""htetran-opt bench end to end: a tiny suite through the CLI, its CSV checked row by row
(Pareto flags recomputed here), failed runs recorded, Ray = local pool, bad suites exit 2."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from htetran_opt.bench import TIMING_COLUMNS
from htetran_opt.bench.runner import COLUMNS, plan_on_tiling
from htetran_opt.bench.suites import Config
from htetran_opt.cli import main

ROOM = "......\n......\n..#...\n......\n"  # 23 free cells: 23 tiles, exact tiling

SUITE = """
name = "tiny"
maps = ["room.txt"]
solvers = ["zigzag", "nearest+oropt"]
seeds = 2
time_limit = 2

[[group]]
maps = ["room.txt"]
solvers = ["zigzag", "nearest+oropt", "exact"]
[group.options.exact]   # one CP-SAT worker: the same optimal tour every time
workers = 1

[[group]]   # a solver given an option it does not take: both seeds fail, the rest go on
maps = ["room.txt"]
solvers = ["aco"]
seeds = [0]
[group.options.aco]
no_such_option = 1

[[group]]   # a map file that does not exist: its runs fail
maps = ["missing.txt"]
solvers = ["zigzag"]
seeds = [0]
"""
N_RUNS = 3 * 2 + 1 + 1


def _write_suite(folder):
    (folder / "room.txt").write_text(ROOM)
    (folder / "tiny.toml").write_text(SUITE)
    return folder / "tiny.toml"


def _read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny suite run once on the local process pool (2 workers)."""
    folder = tmp_path_factory.mktemp("bench")
    suite = _write_suite(folder)
    out = folder / "local"
    assert main(["bench", "--suite", str(suite), "--jobs", "2", "--out", str(out),
                 "--quiet"]) == 0
    return folder, suite, out


def _dominates(a, b):
    return all(x <= y for x, y in zip(a, b, strict=True)) and any(
        x < y for x, y in zip(a, b, strict=True))


def test_tiny_suite_csv(tiny):
    folder, _, out = tiny
    rows = _read(out / "pareto.csv")
    assert list(rows[0]) == list(COLUMNS)
    assert len(rows) == N_RUNS
    assert [int(r["run"]) for r in rows] == list(range(N_RUNS))
    seen = {(r["map"], r["solver"], r["seed"]) for r in rows}
    assert len(seen) == N_RUNS  # one row per map × solver × seed
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] == "failed"]
    assert {(r["map"], r["solver"]) for r in failed} == {("room", "aco"), ("missing", "zigzag")}
    for r in failed:
        assert r["error"] and r["pareto"] == "false" and r["cost"] == ""
    aco = next(r for r in failed if r["solver"] == "aco")
    assert "no_such_option" in aco["error"] and "OptionError" in aco["error"]
    assert "missing.txt" in next(r for r in failed if r["map"] == "missing")["error"]
    assert len(ok) == 6
    for r in ok:
        assert r["error"] == "" and int(r["n"]) == 23
        assert r["options"] == ('{"workers": 1}' if r["solver"] == "exact" else "{}")
        assert '"workers": 1' in r["effective_options"] or r["solver"] != "exact"
        assert float(r["time_limit_s"]) == 2.0
        assert r["tiling_seed"] == r["seed"] and r["profile"] == "paper"
        assert r["tiling_capped"] == "false"
        terms = sum(float(r[k]) for k in ("cost_translation", "cost_transformation",
                                          "cost_orientation"))
        assert float(r["cost"]) == pytest.approx(terms)
        assert float(r["energy_J"]) > 0 and float(r["time_s"]) > 0
        split = sum(float(r[k]) for k in ("energy_translation_J", "energy_transformation_J",
                                          "energy_orientation_J"))
        assert split == pytest.approx(float(r["energy_J"]), rel=1e-6)
        assert float(r["path_length_m"]) > 0 and float(r["compute_time_s"]) >= 0
        lb, gap = float(r["lower_bound"]), float(r["gap"])
        assert 0 < lb <= float(r["tour_cost"]) * (1 + 1e-9)
        assert gap == pytest.approx((float(r["tour_cost"]) - lb) / lb, abs=1e-12)
        assert r["bound_source"] in ("solver", "lp", "lp+solver")
    exact = [r for r in ok if r["solver"] == "exact"]
    assert exact and all(r["solver_status"] == "optimal" and float(r["gap"]) < 1e-6
                         for r in exact)
    # the same instance for every solver of a seed: nothing beats the proven optimum
    for r in ok:
        e = next(x for x in exact if x["seed"] == r["seed"])
        assert float(r["tour_cost"]) >= float(e["tour_cost"]) - 1e-9
    for seed in {r["seed"] for r in ok}:  # one tiling per seed, toured by every solver
        assert len({r["tiling_id"] for r in ok if r["seed"] == seed}) == 1
    # Pareto flags, recomputed independently per (map, seed)
    for seed in {r["seed"] for r in ok}:
        group = [r for r in ok if r["seed"] == seed]
        for column, keys in (("pareto", ("motion_energy_J", "time_s", "compute_time_s")),
                             ("pareto_et", ("motion_energy_J", "time_s"))):
            pts = [[float(r[k]) for k in keys] for r in group]
            for i, r in enumerate(group):
                expect = not any(_dominates(pts[j], pts[i]) for j in range(len(pts)) if j != i)
                assert r[column] == ("true" if expect else "false"), (column, r["solver"])
        assert any(r["pareto"] == "true" for r in group)
    # outputs
    md = (out / "pareto.md").read_text()
    assert "Table 3 layout" in md and "Table 4 layout" in md and "## Failed runs" in md
    assert "no_such_option" in md
    assert (out / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pngs = sorted(p.name for p in (out / "plans").iterdir())
    assert pngs == ["room__exact.png", "room__nearest+oropt.png", "room__zigzag.png"]
    assert {r["plan_png"] for r in ok if r["seed"] == "0"} == {f"plans/{p}" for p in pngs}


def test_ray_matches_local_pool(tiny):
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'htetran-opt[ray]')")
    folder, suite, out = tiny
    ray_out = folder / "ray"
    import io
    from contextlib import redirect_stderr

    err = io.StringIO()
    with redirect_stderr(err):
        code = main(["bench", "--suite", str(suite), "--executor", "ray", "--jobs", "2",
                     "--out", str(ray_out), "--quiet", "--no-plots"])
    if code == 2 and "Ray could not start" in err.getvalue():
        pytest.skip(err.getvalue().strip())
    assert code == 0, err.getvalue()
    local, remote = _read(out / "pareto.csv"), _read(ray_out / "pareto.csv")
    assert len(local) == len(remote) == N_RUNS
    for a, b in zip(local, remote, strict=True):
        for k in COLUMNS:
            if k in TIMING_COLUMNS or k == "plan_png":
                continue
            assert a[k] == b[k], (a["run"], k, a[k], b[k])


def test_plan_on_tiling_is_the_pipeline(robot, tmp_path):
    """The bench's shared-tiling plan equals the pipeline's own plan."""
    from htetran_opt.maps.workspace import from_text
    from htetran_opt.planning.params import PlanParams
    from htetran_opt.planning.pipeline import plan
    from htetran_opt.tiling import tile

    ws = from_text(ROOM, robot.cell_size_m, name="room")
    ref = plan(ws, robot, PlanParams(solver="nearest+oropt", seed=3, time_limit=2.0))
    tiling = tile(ws, "auto", time_limit=5.0, seed=3)
    got = plan_on_tiling(tiling, robot, Config("nearest+oropt", time_limit=2.0), 3)
    assert got.tiling is tiling
    assert got.order == ref.order
    assert got.cost.to_dict() == pytest.approx(ref.cost.to_dict())
    with_opts = plan_on_tiling(tiling, robot, Config("oropt", (("segment_max", 1),),
                                                     time_limit=2.0), 3)
    res = [t.result for t in with_opts.tours if t.result is not None]
    assert res and all(r.options["segment_max"] == 1 for r in res)


def test_tsplib_suite_gap_to_known_optimum(tmp_path):
    rng = np.random.default_rng(1)
    xy = rng.integers(0, 100, size=(8, 2))
    lines = ["NAME: tiny8", "TYPE: TSP", "DIMENSION: 8", "EDGE_WEIGHT_TYPE: EUC_2D",
             "NODE_COORD_SECTION"] + [f"{i + 1} {x} {y}" for i, (x, y) in enumerate(xy)]
    (tmp_path / "tiny8.tsp").write_text("\n".join(lines + ["EOF", ""]))
    d = np.floor(np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + 0.5)
    import itertools

    best = min(sum(d[p[i], p[(i + 1) % 8]] for i in range(8))
               for p in ((0, *q) for q in itertools.permutations(range(1, 8))))
    (tmp_path / "OPTIMA.txt").write_text(f"# name type n ewt optimum\ntiny8 TSP 8 EUC_2D "
                                         f"{int(best)}\n")
    out = tmp_path / "out"
    assert main(["bench", "--suite", f"tsplib:{tmp_path}", "--solvers", "nearest,exact",
                 "--seeds", "1", "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = _read(out / "pareto.csv")
    assert [r["solver"] for r in rows] == ["nearest", "exact"]
    assert all(r["status"] == "ok" and r["bound_source"] == "optimum (OPTIMA.txt)"
               for r in rows)
    assert float(rows[1]["cost"]) == best and float(rows[1]["gap"]) == 0.0
    assert math.isclose(float(rows[0]["gap"]), (float(rows[0]["cost"]) - best) / best)
    assert "## TSPLIB" in (out / "pareto.md").read_text()


@pytest.mark.parametrize("suite_text, args, message", [
    (None, ["--suite", "nosuch"], "unknown suite 'nosuch'"),
    ("maps = [", [], "not valid TOML"),
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\ncolour = 1\n', [], "unknown key(s) colour"),
    ('maps = ["scenario1"]\nsolvers = ["zigzg"]\n', [], "unknown solver 'zigzg'"),
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\nseeds = 0\n', [], "at least 1 seed"),
    ('solvers = ["zigzag"]\n', [], "maps: expected a non-empty list"),
    ('maps = ["random_room:x"]\nsolvers = ["zigzag"]\n', [], "random_room:N"),
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\ntime_limit = -1\n', [], "time_limit"),
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\n[[group]]\nseed = 1\n', [],
     "group 1: unknown key(s) seed"),
    (None, ["--suite", "tsplib"], "tsplib:DIR"),
    (None, ["--suite", "paper", "--solvers", "zigzag,,aco"], "--solvers"),
])
def test_bad_suites_exit_2_with_one_line(tmp_path, capsys, suite_text, args, message):
    if suite_text is not None:
        (tmp_path / "s.toml").write_text(suite_text)
        args = ["--suite", str(tmp_path / "s.toml"), *args]
    out = tmp_path / "out"
    assert main(["bench", *args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("htetran-opt: error:"), err
    assert message in err[0]
    assert not (out / "pareto.csv").exists()


def test_shipped_suite_files_parse():
    from pathlib import Path

    from htetran_opt.bench.suite_file import resolve_suite

    root = Path(__file__).resolve().parent.parent / "benchmarks" / "suites"
    ex = resolve_suite(str(root / "example.toml"))
    assert ex.name == "example" and ex.kind == "maps"
    # group 1: 3 maps × 5 solvers × 2 seeds; group 2: testbed × 3 solvers × 1 seed
    assert len(ex.runs) == 3 * 5 * 2 + 3
    lkh = next(r for r in ex.runs if r.config.solver == "lkh")
    assert lkh.config.options_dict == {"runs": 2} and lkh.config.time_limit == 20.0
    aco = next(r for r in ex.runs if r.config.solver == "aco")
    assert aco.config.options_dict == {"iterations": 50}
    gen = [r for r in ex.runs if r.map.source == "random_room:40"]
    assert {r.workspace_seed for r in gen} == {0, 1}
    assert {r.workspace_seed for r in ex.runs if r.map.source == "office_floor:60:7"} == {7}
    tsp = resolve_suite(str(root / "tsplib.toml"))
    assert tsp.kind == "tsplib" and len(tsp.maps) >= 5
