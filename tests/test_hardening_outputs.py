"""Fuzz battery (issue 13), outputs: interrupts, read-only or full output folders, stale
files, and export refusing a plan.json it cannot trust; every input is generated here.

Each test names the defect class it covers. A user's mistake must end in one line naming the
file and place, exit code 2 and no traceback; interrupts stop quickly, exit 130/143 and leave
earlier outputs exactly as they were. Shared helpers: ``tests/hardening.py``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hardening import SMALL_MAP, assert_one_line_error, cli, snapshot

from htetran_opt.errors import HtetranError

# --- class 2: interrupts -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def _planned(tmp_path_factory):
    base = tmp_path_factory.mktemp("earlier")
    (base / "small.txt").write_text(SMALL_MAP)
    rc, _, err = cli("plan", base / "small.txt", "--tiling", "backtrack", "--out", base / "out",
                     "--export", "csv", "--quiet")
    assert rc == 0, err
    assert (base / "out" / "trajectory.csv").is_file()
    return base / "out"


@pytest.fixture
def earlier_plan(_planned, tmp_path):
    """An output folder holding a finished plan with a trajectory, and its snapshot
    (``small.txt``, the map it was planned from, lies in ``tmp_path``)."""
    import shutil

    (tmp_path / "small.txt").write_text(SMALL_MAP)
    out = tmp_path / "out"
    shutil.copytree(_planned, out)
    return out, snapshot(out)


def _interrupt(argv, marker: str, sig, delay: float = 1.0, timeout: float = 300):
    """Start the CLI, wait for ``marker`` on stderr (+ ``delay``), send ``sig``; returns
    (exit code, stderr after the signal, seconds from the signal to the exit)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "htetran_opt.cli", *map(str, argv)],
                            stderr=subprocess.PIPE, text=True, env=env)
    seen, t0 = "", time.monotonic()
    try:
        while marker not in seen:
            ch = proc.stderr.read(1)
            assert ch, f"exited before {marker!r}: {seen}"
            seen += ch
            assert time.monotonic() - t0 < timeout
        time.sleep(delay)
        assert proc.poll() is None, "finished before the signal"
        t1 = time.monotonic()
        proc.send_signal(sig)
        rest = proc.stderr.read()
        rc = proc.wait(timeout=60)
        return rc, rest, time.monotonic() - t1
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _assert_interrupted(rc, rest, took, sig, out, before):
    assert rc == {signal.SIGINT: 130, signal.SIGTERM: 143}[sig], rest
    assert "Traceback" not in rest, rest
    lines = [ln for ln in rest.strip().splitlines() if ln.startswith("htetran-opt:")]
    assert lines == [f"htetran-opt: interrupted ({sig.name}); earlier outputs are left as they "
                     "were"], rest
    assert took < 5.0, f"took {took:.1f} s to stop"
    assert snapshot(out) == before  # nothing replaced, no scratch folder left


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_during_cpsat_tiling(earlier_plan, sig, tmp_path):
    out, before = earlier_plan
    # two office rooms of 134 and 125 tiles: CP-SAT runs to its 5-unit limit on them (the
    # built-in maps are proved optimal in under a second, before the signal would come)
    from htetran_opt.instances import office_floor

    np.save(tmp_path / "rooms.npy", office_floor(0, 150).free.astype(np.uint8))
    argv = ["plan", tmp_path / "rooms.npy", "--tiling", "cpsat", "--out", out, "--export",
            "csv"]
    _assert_interrupted(*_interrupt(argv, "tiling ...", sig), sig, out, before)


@pytest.mark.parametrize("solver, sig", [("ortools", signal.SIGINT), ("exact", signal.SIGTERM)])
def test_interrupt_during_a_cpp_solver(earlier_plan, tmp_path, solver, sig):
    out, before = earlier_plan
    room = "\n".join(["." * 12] * 6) + "\n"  # 72 tiles: neither solver is done in 60 s
    (tmp_path / "room.txt").write_text(room)
    argv = ["plan", tmp_path / "room.txt", "--tiling", "backtrack", "--solver", solver,
            "--time-limit", "60", "--out", out]
    _assert_interrupted(*_interrupt(argv, "tour region", sig), sig, out, before)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_stops_a_bench_on_a_process_pool(tmp_path, sig):
    out = tmp_path / "bench"
    out.mkdir()
    (out / "pareto.csv").write_text("earlier results\n")
    before = snapshot(out)
    argv = ["bench", "--suite", "generated", "--sizes", "20,50", "--seeds", "3", "--jobs", "2",
            "--out", out]
    _assert_interrupted(*_interrupt(argv, "run/s]", sig), sig, out, before)


def test_interrupt_while_writing_leaves_no_scratch(tmp_path):
    from htetran_opt.cli import interrupts
    from htetran_opt.files.outdir import write_all
    from solvers.stop import Interrupted

    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text("old")

    def write_then_interrupted(p):
        p.write_text("partial")
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)  # the handler raises here
        pytest.fail("not interrupted")

    with interrupts.installed(), pytest.raises(Interrupted):
        write_all(out, {"plan.json": lambda p: p.write_text("new"),
                        "trajectory.csv": write_then_interrupted})
    assert snapshot(out) == {"plan.json": b"old"}


def test_interrupt_during_the_moves_is_deferred_until_they_are_done(tmp_path):
    from htetran_opt.cli import interrupts
    from htetran_opt.files import outdir
    from solvers.stop import Interrupted

    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text("old")
    real_replace = os.replace

    def replace_and_signal(a, b):  # the signal arrives in the middle of the moves
        os.kill(os.getpid(), signal.SIGTERM)
        real_replace(a, b)

    with interrupts.installed(), pytest.raises(Interrupted) as info:
        outdir.os.replace = replace_and_signal
        try:
            outdir.write_all(out, {"plan.json": lambda p: p.write_text("new"),
                                   "plan.png": lambda p: p.write_text("png")})
        finally:
            outdir.os.replace = real_replace
    assert info.value.signum == signal.SIGTERM
    assert snapshot(out) == {"plan.json": b"new", "plan.png": b"png"}  # all moved, no scratch


# --- class 8: read-only or full output folder --------------------------------------------------

def test_full_disk_while_writing_is_one_line_and_changes_nothing(tmp_path):
    import errno

    from htetran_opt.files.outdir import write_all

    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text("old")

    def full(p):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(p))

    with pytest.raises(HtetranError, match=r"cannot write trajectory.csv \(No space left"):
        write_all(out, {"plan.json": lambda p: p.write_text("new"), "trajectory.csv": full})
    assert snapshot(out) == {"plan.json": b"old"}


def test_read_only_output_folder_is_one_line(tmp_path, monkeypatch):
    import errno
    import tempfile

    from htetran_opt.files.outdir import write_all

    def denied(*a, **k):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(tempfile, "mkdtemp", denied)
    with pytest.raises(HtetranError, match="cannot write into the output folder"):
        write_all(tmp_path, {"plan.json": lambda p: p.write_text("new")})


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores folder permissions")
def test_read_only_out_in_the_cli(tmp_path):
    (tmp_path / "small.txt").write_text(SMALL_MAP)
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        rc, _, err = cli("plan", tmp_path / "small.txt", "--tiling", "backtrack", "--out", out)
    finally:
        out.chmod(0o755)
    assert_one_line_error(rc, err, str(out))


# --- class 15: stale outputs -------------------------------------------------------------------

def test_replanning_removes_trajectory_files_the_new_plan_does_not_list(earlier_plan, tmp_path):
    out, _ = earlier_plan
    (out / "trajectory_region2.csv").write_text("from an even earlier plan")
    (out / "notes.txt").write_text("the user's own file")
    rc, _, err = cli("plan", tmp_path / "small.txt", "--tiling", "backtrack", "--out", out,
                     "--export", "json", "--quiet")
    assert rc == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names == ["notes.txt", "plan.json", "plan.png", "trajectory.json"]
    listed = json.loads((out / "plan.json").read_text())["trajectory"]["export"]["files"]
    assert listed == ["trajectory.json"]


# --- class 10: export checks the plan against its own schema and map ---------------------------

WALLED_MAP = ("..........\n"
              "..........\n"
              "....##....\n"
              "....##....\n"
              "..........\n"
              "..........\n")


@pytest.fixture(scope="module")
def walled_plan(tmp_path_factory):
    """plan.json of a room with a pillar in the middle (moves routed around it)."""
    base = tmp_path_factory.mktemp("walled")
    (base / "walled.txt").write_text(WALLED_MAP)
    rc, _, err = cli("plan", base / "walled.txt", "--tiling", "backtrack", "--out", base,
                     "--quiet")
    assert rc == 0, err
    return json.loads((base / "plan.json").read_text())


def _export_mutated(tmp_path, doc, mutate):
    doc = json.loads(json.dumps(doc))
    mutate(doc)
    (tmp_path / "plan.json").write_text(json.dumps(doc))
    return cli("export", tmp_path / "plan.json", "--out", tmp_path / "x")


def _blocked_wedge(doc):
    from htetran_opt.files.motion_doc import _free_mask_from_hex

    nx, ny = doc["grid_cells"]
    free = _free_mask_from_hex(doc["trajectory"]["free_mask_hex"], nx, ny, "t")
    cy, cx, d = np.argwhere(~free)[0]
    return [int(cx), int(cy), int(d)]


def test_export_accepts_the_plan_as_written(tmp_path, walled_plan):
    rc, out, err = _export_mutated(tmp_path, walled_plan, lambda d: None)
    assert rc == 0, err
    assert (tmp_path / "x" / "trajectory.csv").is_file()


def _shuffle_region(doc):
    order = doc["regions"][0]["order"]
    np.random.default_rng(0).shuffle(order)
    doc["order"] = [v for r in doc["regions"] for v in r["order"]]


def _move_tile(doc):
    doc["tiles"][0]["blocks"][1] = _blocked_wedge(doc)


@pytest.mark.parametrize("mutate, needle", [
    (lambda d: d.pop("schema"), "no schema field"),
    (lambda d: d.update(schema="htetran-opt/plan/0"), "schema 'htetran-opt/plan/0'"),
    (_move_tile, "block B2 at"),
    (lambda d: d["trajectory"].update(
        free_mask_hex=["0" * len(r) for r in d["trajectory"]["free_mask_hex"]]),
     "no free wedge"),
    (_shuffle_region, "the order was changed after planning"),
    (lambda d: d["tiles"][1].update(blocks=d["tiles"][0]["blocks"]), "overlaps tiles[0]"),
    (lambda d: d.update(grid_cells=[100000, 100000]), "above the limit"),
])
def test_export_refuses_a_plan_it_cannot_trust(tmp_path, walled_plan, mutate, needle):
    rc, _, err = _export_mutated(tmp_path, walled_plan, mutate)
    assert_one_line_error(rc, err, "plan.json", needle)
    assert not (tmp_path / "x").exists()
