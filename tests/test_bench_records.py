"""The bench's typed rows: pareto.csv written from BenchRows reads back to the same rows and the
same bytes; Pareto flags, gaps and per-solver summaries come back as new typed records."""

from __future__ import annotations

from dataclasses import FrozenInstanceError
from pathlib import Path

import pytest

from htetran_opt.bench.gaps import fill_gap
from htetran_opt.bench.pareto import aggregate, flag_rows
from htetran_opt.bench.records import COLUMNS, BenchRow, Bound
from htetran_opt.bench.replication import replication_markdown, tiles_per_map
from htetran_opt.bench.report import csv_text, markdown, read_csv

PAPER = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "paper"


def _rows():
    common = {"suite": "s", "map": "room", "map_source": "room.txt", "tiling": "backtrack",
              "closed": True, "options": '{"a": 1, "b": "x,y"}', "time_limit_s": 2.0}
    return [
        BenchRow(run=0, seed=0, solver="zigzag", status="ok", n=23, cost=12.5, time_s=80.25,
                 energy_J=300.0, motion_energy_J=40.0, compute_time_s=0.01, tour_cost=12.5,
                 tiling_capped=False, **common),
        BenchRow(run=1, seed=0, solver="exact", status="ok", n=23, cost=10.0, time_s=70.0,
                 energy_J=280.0, motion_energy_J=35.0, compute_time_s=1.5, tour_cost=10.0,
                 tiling_capped=False, **common),
        BenchRow(run=2, seed=1, solver="exact", status="ok", n=23, cost=11.0, time_s=72.0,
                 energy_J=290.0, motion_energy_J=36.0, compute_time_s=1.0, tour_cost=11.0,
                 tiling_capped=False, **common),
        BenchRow(run=3, seed=1, solver="aco", status="failed",
                 error='OptionError: no_such_option, "quoted"', **common),
    ]


def test_csv_round_trip_is_byte_identical_and_typed(tmp_path):
    rows = flag_rows(_rows())
    text = csv_text(rows)
    assert text.splitlines()[0].split(",") == list(COLUMNS)
    (tmp_path / "pareto.csv").write_text(text)
    back = read_csv(tmp_path / "pareto.csv")
    assert back == rows
    assert csv_text(back) == text
    assert isinstance(back[0].run, int) and isinstance(back[0].cost, float)
    assert back[0].closed is True and back[0].tiling_capped is False
    assert back[3].cost is None and back[3].error == rows[3].error
    assert list(back[1].as_row()) == list(COLUMNS)


@pytest.mark.parametrize("header, cells, message", [
    ("run,bogus", "1,2", "p.csv: unknown column 'bogus'"),
    ("run,n", "1,many", "p.csv: column n: expected int, got 'many'"),
    ("run,pareto", "1,yes", "p.csv: column pareto: expected bool, got 'yes'"),
])
def test_a_bad_csv_cell_names_the_file_and_column(tmp_path, header, cells, message):
    (tmp_path / "p.csv").write_text(f"{header}\n{cells}\n")
    with pytest.raises(ValueError, match=message):
        read_csv(tmp_path / "p.csv")


def test_flags_and_gaps_are_new_rows():
    rows = _rows()
    flagged = flag_rows(rows)
    assert all(r.pareto is None for r in rows)  # the input rows are left as they were
    with pytest.raises(FrozenInstanceError):
        rows[0].pareto = True
    # seed 0: exact has the lower motion energy and time, zigzag the lower compute time
    assert [r.pareto for r in flagged] == [True, True, True, False]
    assert [r.pareto_et for r in flagged] == [False, True, True, False]
    assert flagged[0].pareto_objectives == "motion_energy_J,time_s,compute_time_s"
    assert flagged[3].pareto_objectives is None
    gap = fill_gap(rows[0], {0: 8.0}, Bound({0: 10.0}, "lp"), None)
    assert (gap.lower_bound, gap.bound_source) == (10.0, "lp")
    assert gap.gap == pytest.approx(0.25)
    assert fill_gap(rows[3], {0: 8.0}, None, None) is rows[3]  # a failed run has no gap


def test_summaries_count_seeds_and_keep_the_errors():
    recs = aggregate(flag_rows(_rows()), ("cost", "time_s"))
    assert [(r.solver, r.runs, r.ok) for r in recs] == [("zigzag", 1, 1), ("exact", 2, 2),
                                                         ("aco", 1, 0)]
    exact = recs[1]
    mean, sd = exact.mean_sd("cost")
    assert mean == pytest.approx(10.5) and sd == pytest.approx(0.5 ** 0.5)
    assert exact.pareto == 2 and exact.n == 23
    assert recs[2].errors == ('OptionError: no_such_option, "quoted"',)
    assert recs[2].mean_sd("cost") is None


def test_recorded_paper_results_regenerate_from_their_csv():
    # the typed rows read back from a recorded pareto.csv give the recorded files again (below
    # their header of command and machine): pareto.csv itself, pareto.md and REPLICATION.md
    rows = read_csv(PAPER / "pareto.csv")
    assert csv_text(rows) == (PAPER / "pareto.csv").read_text()
    for name, text, start in (
            ("pareto.md", markdown(rows, title="t"), "Values are mean"),
            ("REPLICATION.md", replication_markdown(
                rows, tiles_of=tiles_per_map(["scenario1", "scenario2"])), "Paper figures from")):
        recorded = (PAPER / name).read_text()
        assert text[text.index(start):] == recorded[recorded.index(start):], name
