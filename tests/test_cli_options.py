"""Command-line flags: help and defaults for every flag, --json summaries on stdout, -v logs
on stderr, tsp --out writes a TSPLIB tour."""

import argparse
import json

import numpy as np
import pytest

from htetran_opt.cli import main
from htetran_opt.cli.main import build_parser


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_every_flag_has_help_and_says_its_default():
    for command, sp in _subparsers().items():
        for a in sp._actions:
            if isinstance(a, argparse._HelpAction) or not a.option_strings:
                continue
            flag = a.option_strings[-1]
            assert a.help, f"{command} {flag} has no help"
            takes_value = not isinstance(a, argparse._StoreTrueAction | argparse._CountAction
                                         | argparse._AppendAction)
            if takes_value and not a.required:
                assert "default" in a.help, f"{command} {flag}: help does not say the default"
    from htetran_opt.planning.params import PlanParams

    plan_help = " ".join(_subparsers()["plan"].format_help().split())
    assert f"(default {PlanParams().solver})" in plan_help


def test_plan_json_summary(tmp_path, capsys):
    (tmp_path / "m.txt").write_text("....\n....\n")
    assert main(["plan", str(tmp_path / "m.txt"), "--out", str(tmp_path / "o"), "--quiet",
                 "--json", "--solver", "zigzag"]) == 0
    out = capsys.readouterr().out
    doc = json.loads(out)  # the whole of stdout is one JSON object
    plan = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert doc["tiles"] == len(plan["tiles"]) == 8 and doc["solver"] == "zigzag"
    assert doc["cost"] == plan["cost"] and doc["order"] == plan["order"]
    assert doc["trajectory"]["energy_J"] == plan["trajectory"]["energy_J"]
    assert sorted(p.rsplit("/", 1)[-1] for p in doc["files"]) == ["plan.json", "plan.png"]


def test_solvers_json_lists_the_registry(capsys):
    import solvers

    assert main(["solvers", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in records] == [a.name for a in solvers.available()]
    aco = next(r for r in records if r["name"] == "aco")
    assert aco["can_construct"] is True and aco["options"]
    assert {"name", "kind", "default", "doc"} <= set(aco["options"][0])


@pytest.mark.parametrize("where", ["before", "after"])
def test_verbose_sends_library_logs_to_stderr(tmp_path, capsys, where):
    (tmp_path / "m.txt").write_text("....\n....\n")
    args = ["plan", str(tmp_path / "m.txt"), "--out", str(tmp_path / "o"), "--quiet"]
    argv = ["-v", *args] if where == "before" else [*args, "-v"]
    try:
        assert main(argv) == 0
        err = capsys.readouterr().err
        assert "INFO htetran_opt.planning.pipeline: tiling" in err
        assert main(args) == 0  # without -v: no log records
        assert "INFO" not in capsys.readouterr().err
    finally:
        from htetran_opt.cli import logs

        logs.configure(0)


def test_tsp_out_writes_a_tsplib_tour(tmp_path, capsys):
    from solvers.tsplib import read_tour, read_tsplib

    rng = np.random.default_rng(4)
    xy = rng.integers(0, 1000, size=(12, 2))
    lines = ["NAME: r12", "TYPE: TSP", "DIMENSION: 12", "EDGE_WEIGHT_TYPE: EUC_2D",
             "NODE_COORD_SECTION"] + [f"{i + 1} {x} {y}" for i, (x, y) in enumerate(xy)]
    f = tmp_path / "r12.tsp"
    f.write_text("\n".join(lines + ["EOF", ""]))
    tour = tmp_path / "sub" / "r12.tour"
    assert main(["tsp", str(f), "--json", "--out", str(tour)]) == 0
    result = json.loads(capsys.readouterr().out)
    order = read_tour(tour)
    assert list(order) == result["order"]
    problem = read_tsplib(f).problem
    assert problem.cost_of(order) == pytest.approx(result["cost"])
    text = tour.read_text().splitlines()
    assert "TYPE : TOUR" in text and "DIMENSION : 12" in text
    body = text[text.index("TOUR_SECTION") + 1:]
    assert body[-2:] == ["-1", "EOF"] and sorted(map(int, body[:-2])) == list(range(1, 13))
