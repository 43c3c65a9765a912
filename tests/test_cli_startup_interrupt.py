"""Ctrl-C / SIGTERM during the command line's own start-up (its imports, building the parser):
the one "interrupted" line and exit 130 / 143, as later in a command, never a traceback.

The signal is sent from inside the start-up, deterministically: the child process puts an
import hook in front of everything and signals itself when the named module is first imported.
The child starts the command as the installed console script does (``from <module> import
<function>`` of the entry point declared in the package metadata), or as ``python -m`` does.
"""

from __future__ import annotations

import importlib.metadata
import signal
import subprocess
import sys
import time

import pytest

from htetran_opt.cli import main

CHILD = r'''
import os, sys
point, signum, launcher = sys.argv[1], int(sys.argv[2]), sys.argv[3]
class Finder:  # signals this process when `point` is first imported
    fired = False
    def find_spec(self, name, path=None, target=None):
        if name == point and not Finder.fired:
            Finder.fired = True
            print("signal sent", file=sys.stderr, flush=True)
            os.kill(os.getpid(), signum)
        return None
sys.meta_path.insert(0, Finder())
sys.argv = ["htetran-opt", *sys.argv[4:]]
if ":" in launcher:  # a console-script entry point, run as its generated script runs it
    module, attr = launcher.split(":")
    import importlib
    sys.exit(getattr(importlib.import_module(module), attr)())
import runpy
runpy.run_module(launcher, run_name="__main__", alter_sys=True)
'''


def _entry_point() -> str:
    (ep,) = importlib.metadata.entry_points(group="console_scripts", name="htetran-opt")
    return ep.value


#: Modules the start-up imports: numpy is the first heavy one (the old start-up imported the
#: whole library before the handlers were in place); the animate command's module is imported
#: while the parser is built.
POINTS = ("numpy", "htetran_opt.cli.animate")


def _run(tmp_path, point: str, sig: signal.Signals, launcher: str):
    (tmp_path / "child.py").write_text(CHILD)
    out = tmp_path / "out"
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, str(tmp_path / "child.py"), point, str(int(sig)),
                           launcher, "plan", "scenario1", "--out", str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    return proc, out, time.monotonic() - t0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("point", POINTS)
def test_a_signal_during_the_start_up_ends_with_the_interrupted_line(tmp_path, point, sig):
    proc, out, took = _run(tmp_path, point, sig, _entry_point())
    err = proc.stderr.strip().splitlines()
    assert err[:1] == ["signal sent"], proc.stderr  # the hook did fire inside the start-up
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == {signal.SIGINT: 130, signal.SIGTERM: 143}[sig], proc.stderr
    assert err[1:] == [f"htetran-opt: interrupted ({sig.name}); earlier outputs are left as "
                       "they were"], proc.stderr
    assert proc.stdout == ""
    assert not out.exists()  # stopped before the plan: nothing written
    assert took < 60


@pytest.mark.parametrize("launcher", ["htetran_opt", "htetran_opt.cli"])
def test_python_dash_m_start_up_is_covered_too(tmp_path, launcher):
    proc, out, _ = _run(tmp_path, "numpy", signal.SIGINT, launcher)
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "signal sent", "htetran-opt: interrupted (SIGINT); earlier outputs are left as they were"]
    assert not out.exists()


def test_the_entry_point_imports_no_library_module_before_main_runs():
    # what the console script imports before main() can put its handlers in place
    code = ("import sys, importlib; m, a = sys.argv[1].split(':'); "
            "getattr(importlib.import_module(m), a); "
            "print(' '.join(sorted(n for n in sys.modules if n.split('.')[0] in "
            "('numpy', 'scipy', 'numba', 'solvers', 'trajectories', 'ortools', 'torch') "
            "or n.startswith('htetran_opt.') and not n.startswith('htetran_opt.cli'))))")
    proc = subprocess.run([sys.executable, "-c", code, _entry_point()], capture_output=True,
                          text=True, timeout=60, check=True)
    assert proc.stdout.split() == []


def test_main_leaves_the_signal_handlers_as_it_found_them(capsys):
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    assert main(["solvers"]) == 0
    assert {s: signal.getsignal(s) for s in before} == before
    with pytest.raises(SystemExit):
        main(["no-such-command"])
    assert {s: signal.getsignal(s) for s in before} == before
    capsys.readouterr()


def test_the_package_names_are_the_ones_it_lists_and_all_resolve():
    import htetran_opt

    assert sorted(htetran_opt._EXPORTS) == sorted(htetran_opt.__all__)
    for name in htetran_opt.__all__:
        assert getattr(htetran_opt, name) is not None, name
        assert name in dir(htetran_opt)
    with pytest.raises(AttributeError, match="no_such_name"):
        htetran_opt.no_such_name  # noqa: B018
