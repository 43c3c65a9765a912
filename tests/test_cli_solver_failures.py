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


# --- an interrupt that a library turns into another exception ----------------------------

def test_an_exception_while_an_interrupt_is_pending_leaves_as_the_interrupt():
    import signal

    import pytest

    from htetran_opt.cli import interrupts
    from solvers import stop

    with pytest.raises(stop.Interrupted) as info, interrupts.installed():
        stop.request(signal.SIGTERM)
        raise ImportError("initialization failed")  # as pybind11 wraps the handler's raise
    assert info.value.signum == signal.SIGTERM
    assert isinstance(info.value.__cause__, ImportError)
    with pytest.raises(ImportError, match="initialization failed"), interrupts.installed():
        raise ImportError("initialization failed")  # no interrupt: the error as it is
    assert stop.requested() is None


CHILD = '''
import os, signal, sys
class Finder:  # sends the signal while OR-Tools' C++ init imports this module
    armed = True
    def find_spec(self, name, path, target=None):
        if name == sys.argv[1] and Finder.armed:
            Finder.armed = False
            os.kill(os.getpid(), int(sys.argv[2]))
        return None
sys.meta_path.insert(0, Finder())
from htetran_opt.cli.main import main
sys.exit(main(sys.argv[3:]))
'''


def test_an_interrupt_while_or_tools_is_imported_ends_with_the_interrupted_line(tmp_path):
    import importlib.util
    import signal
    import subprocess
    import sys

    import pytest

    inner = "ortools.util.python.sorted_interval_list"  # imported by cp_model_helper's init
    if importlib.util.find_spec("ortools") is None or importlib.util.find_spec(inner) is None:
        pytest.skip("this OR-Tools has no " + inner)
    (tmp_path / "child.py").write_text(CHILD)
    f = tmp_path / "sq.tsp"
    f.write_text("NAME : sq\nTYPE : TSP\nDIMENSION : 6\nEDGE_WEIGHT_TYPE : EUC_2D\n"
                 "NODE_COORD_SECTION\n1 0 0\n2 0 10\n3 10 10\n4 10 0\n5 5 0\n6 5 10\nEOF\n")
    for sig, rc in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        proc = subprocess.run([sys.executable, str(tmp_path / "child.py"), inner, str(int(sig)),
                               "tsp", str(f), "--solver", "exact"],
                              capture_output=True, text=True, timeout=120, check=False)
        err = proc.stderr.strip().splitlines()
        assert proc.returncode == rc, proc.stderr
        assert err == [f"htetran-opt: interrupted ({sig.name}); earlier outputs are left as "
                       "they were"]
        assert proc.stdout == ""
