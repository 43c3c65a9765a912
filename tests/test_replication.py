"""The paper suite's replication report (REPLICATION.md) and the suite's paper settings."""

import re

import pytest

from htetran_opt.bench.records import BenchRow
from htetran_opt.bench.replication import replication_markdown
from htetran_opt.bench.suites import builtin_suite
from htetran_opt.model.paper_tables import TABLE3, TABLE4
from htetran_opt.model.robot import load_robot


def _row(map_name, solver, seed, cost, dist, energy, time_s, n=56):
    return BenchRow(status="ok", map=map_name, solver=solver, seed=seed, cost=cost,
                    path_length_m=dist, compute_time_s=0.1, energy_J=energy,
                    energy_translation_J=energy / 2, energy_transformation_J=energy / 4,
                    energy_orientation_J=energy / 4, time_s=time_s, n=n)


def test_report_sets_ours_beside_the_paper_with_ratios_to_aco():
    rows = [_row("scenario1", "aco", 0, 100.0, 20.0, 600.0, 150.0),
            _row("scenario1", "aco", 1, 110.0, 22.0, 660.0, 160.0),
            _row("scenario1", "zigzag", 0, 150.0, 30.0, 900.0, 240.0),
            _row("scenario1", "exact", 0, 95.0, 19.0, 580.0, 140.0, n=55),
            BenchRow(status="failed", map="scenario1", solver="spiral"),
            _row("scenario2", "aco", 0, 80.0, 15.0, 500.0, 120.0, n=46)]
    md = replication_markdown(rows, tiles_of={"scenario1": 56, "scenario2": 46})
    # the paper's printed numbers, all of Table 4's
    for rec in TABLE4.values():
        for v in rec.values():
            assert (f"{v:.2f}" if isinstance(v, float) else str(v)) in md
    assert f"{TABLE3['ACO']['distance_m']:.2f}" in md
    # our means over the seeds: aco cost (100 + 110) / 2 = 105
    assert re.search(r"\| ACO \| aco \| 49\.42 \| 21\.00 \| 322\.15 \| 105\.00 \|", md)
    # zigzag / aco cost weight: paper 382.26 / 322.15, ours 150 / 105
    assert f"{382.26 / 322.15:.3f} / {150 / 105:.3f}" in md
    assert "spiral (not run)" in md  # only failed runs
    assert "tours 55 of its 56 tiles (1 excluded)" in md
    assert "## Deviations and their causes" in md


def test_paper_suite_runs_the_sweeps_with_the_paper_threshold():
    suite = builtin_suite("paper", solver_names=["zigzag", "spiral", "aco"], seeds=1)
    cell = load_robot().cell_size_m
    assert [m.source for m in suite.maps] == ["scenario1", "scenario2"]
    for run in suite.runs:
        opts = dict(run.config.options)
        if run.config.solver in ("zigzag", "spiral"):
            assert opts["threshold_m"] == pytest.approx(5 * cell)
        else:
            assert "threshold_m" not in opts
