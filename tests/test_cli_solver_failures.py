"""A solver that ends without a tour: one line naming it, exit code 2, nothing written."""

import json

from htetran_opt.cli import main


def test_plan_with_a_solver_that_finds_no_tour_exits_2_with_one_line(tmp_path, capsys):
    (tmp_path / "m.txt").write_text("........\n........\n........\n........\n")
    out = tmp_path / "o"
    rc = main(["plan", str(tmp_path / "m.txt"), "--solver", "aco", "--time-limit", "1e-9",
               "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and "solver 'aco' ended without a tour" in err[0]
    assert "Traceback" not in err[0]
    assert not (out / "plan.json").exists()


def test_tsp_with_a_solver_that_finds_no_tour_exits_2(tmp_path, capsys):
    f = tmp_path / "sq.tsp"
    f.write_text("NAME : sq\nTYPE : TSP\nDIMENSION : 6\nEDGE_WEIGHT_TYPE : EUC_2D\n"
                 "NODE_COORD_SECTION\n1 0 0\n2 0 10\n3 10 10\n4 10 0\n5 5 0\n6 5 10\nEOF\n")
    rc = main(["tsp", str(f), "--solver", "aco", "--time-limit", "1e-9"])
    cap = capsys.readouterr()
    assert rc == 2 and "ended without a tour" in cap.err and cap.out == ""


def test_plan_default_solver_is_auto_and_its_steps_are_in_plan_json(tmp_path):
    (tmp_path / "m.txt").write_text("........\n........\n........\n........\n")
    out = tmp_path / "o"
    assert main(["plan", str(tmp_path / "m.txt"), "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "plan.json").read_text())
    assert doc["solver"] == "auto"
    text = json.dumps(doc)
    assert '"steps"' in text and '"solver": "ils"' in text
