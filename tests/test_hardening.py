"""Fuzz battery for bad and extreme inputs (issue 13): every input is generated here.

Each test names the defect class it covers. A user's mistake must end in one line naming the
file and place, exit code 2 and no traceback; interrupts stop quickly, exit 130/143 and leave
earlier outputs exactly as they were.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import write_pgm, write_ros_yaml

from htetran_opt.errors import HtetranError, MapError, RobotConfigError
from htetran_opt.maps.ros import read_ros_map

CELL = 0.3
ROOT = Path(__file__).resolve().parents[1]


def cli(*argv, cwd=None, timeout=120):
    """Run the CLI in a subprocess: (exit code, stdout, stderr)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.run([sys.executable, "-m", "htetran_opt.cli", *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)
    return proc.returncode, proc.stdout, proc.stderr


def assert_one_line_error(rc, err, *needles):
    assert rc == 2, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("htetran-opt: error:"), err
    for n in needles:
        assert n in last, last


# --- class 1: pixel depth, 1-bit, alpha -------------------------------------------------------

def _banded(value_free, value_unknown, size=40):
    """A size x size image, free but for an 'unknown' band over the top half."""
    img = np.full((size, size), value_free)
    img[: size // 2] = value_unknown
    return img


def _write_png(path, arr, mode=None):
    from PIL import Image

    Image.fromarray(arr, mode=mode).save(path) if mode else Image.fromarray(arr).save(path)


def _read(tmp_path, image, **yaml):
    write_ros_yaml(tmp_path / "m.yaml", image, resolution=0.05, **yaml)
    return read_ros_map(tmp_path / "m.yaml", CELL)


def test_16bit_pgm_and_png_read_like_8bit(tmp_path):
    eight = _banded(254, 205)
    write_pgm(tmp_path / "a.pgm", eight)
    ref = _read(tmp_path, "a.pgm").free
    assert 0 < ref.sum() < ref.size  # the unknown band is blocked
    sixteen = (eight.astype(np.uint32) * 257).astype(">u2")
    h, w = sixteen.shape
    (tmp_path / "b.pgm").write_bytes(f"P5\n{w} {h}\n65535\n".encode() + sixteen.tobytes())
    assert np.array_equal(_read(tmp_path, "b.pgm").free, ref)
    _write_png(tmp_path / "c.png", (eight.astype(np.uint32) * 257).astype(np.uint16))
    assert np.array_equal(_read(tmp_path, "c.png").free, ref)


def test_pgm_of_another_maxval_is_scaled(tmp_path):
    img = _banded(1000, 804)  # 804/1000 ~ 205/255: unknown
    h, w = img.shape
    data = img.astype(">u2").tobytes()
    (tmp_path / "m.pgm").write_bytes(f"P5\n{w} {h}\n1000\n".encode() + data)
    free = _read(tmp_path, "m.pgm").free
    assert not free[free.shape[0] // 2 + 1:].any()  # top half unknown
    assert free[: free.shape[0] // 2 - 1].all()


def test_1bit_maps_are_not_fully_occupied(tmp_path):
    bits = _banded(True, False).astype(bool)  # True = white = free
    _write_png(tmp_path / "m.png", bits)
    free = _read(tmp_path, "m.png").free
    assert free[:2].all() and not free[-2:].any()
    # PBM: bit 1 is black
    packed = np.packbits(~bits, axis=1)
    (tmp_path / "m.pbm").write_bytes(b"P4\n40 40\n" + packed.tobytes())
    assert np.array_equal(_read(tmp_path, "m.pbm").free, free)


def test_transparent_pixels_are_unknown(tmp_path):
    rgba = np.full((40, 40, 4), 254, dtype=np.uint8)
    rgba[..., 3] = 255
    rgba[:20, :, 3] = 0  # transparent top half
    _write_png(tmp_path / "m.png", rgba)
    free = _read(tmp_path, "m.png").free
    assert free[:2].all() and not free[-2:].any()
    rgba[..., 3] = 255
    _write_png(tmp_path / "m.png", rgba)
    assert _read(tmp_path, "m.png").free.all()


# --- class 5 (maps) and 7: absurd sizes and non-finite values ---------------------------------

def test_huge_image_header_is_refused_before_decoding(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"P5\n100000 100000\n255\n\x00")
    with pytest.raises(MapError, match=r"m.pgm: image size is above the limit"):
        _read(tmp_path, "m.pgm")
    (tmp_path / "m.pgm").write_bytes(b"P5\n10000 5000\n255\n\x00")
    with pytest.raises(MapError, match=r"10000 x 5000 pixels.*above the limit"):
        _read(tmp_path, "m.pgm")


@pytest.mark.parametrize("resolution", ["1.0e+6", "1.0e+300"])
def test_huge_resolution_is_refused(tmp_path, resolution):
    write_pgm(tmp_path / "m.pgm", np.full((4, 4), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=resolution)
    with pytest.raises(MapError, match="above the limit"):
        read_ros_map(tmp_path / "m.yaml", CELL)


@pytest.mark.parametrize("resolution, origin", [
    (".inf", (0, 0, 0)), (".nan", (0, 0, 0)),
    (0.05, (".nan", 0, 0)), (0.05, (0, "-.inf", 0)), (0.05, (0, 0, ".nan")),
])
def test_non_finite_ros_values_are_refused(tmp_path, resolution, origin):
    write_pgm(tmp_path / "m.pgm", np.full((12, 12), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm", resolution=resolution, origin=origin)
    with pytest.raises(MapError, match="m.yaml: (resolution|origin)"):
        read_ros_map(tmp_path / "m.yaml", CELL)


# --- class 2: interrupts -----------------------------------------------------------------------

SMALL_MAP = "........\n........\n........\n........\n"  # 8 x 4 cells: 32 square tiles


def _snapshot(folder: Path) -> dict:
    """Every path under ``folder`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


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
    return out, _snapshot(out)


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
    assert _snapshot(out) == before  # nothing replaced, no scratch folder left


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_during_cpsat_tiling(earlier_plan, sig):
    out, before = earlier_plan
    argv = ["plan", "testbed", "--tiling", "cpsat", "--out", out, "--export", "csv"]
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
    before = _snapshot(out)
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
    assert _snapshot(out) == {"plan.json": b"old"}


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
    assert _snapshot(out) == {"plan.json": b"new", "plan.png": b"png"}  # all moved, no scratch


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
    assert _snapshot(out) == {"plan.json": b"old"}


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


# --- class 5: bounded memory -------------------------------------------------------------------

def test_energy_integration_in_chunks_equals_all_at_once(monkeypatch):
    import importlib

    from trajectories import Limits, Loads, PowerModel, build_trajectory
    from trajectories import energy as energy_of

    wp = [[0, 0, 0, 0, 0, 0], [0.5, 0.3, 1.0, 0.8, 0.4, 0.0], [0.9, 0.3, 0.0, 0.0, 0.4, 0.0]]
    traj = build_trajectory(wp, Limits.default())
    whole = energy_of(traj, Loads.example(), PowerModel())
    te = importlib.import_module("trajectories.energy")  # the package exports a function so named
    monkeypatch.setattr(te, "_CHUNK", 7)  # many chunks, one ending inside every phase
    chunked = energy_of(traj, Loads.example(), PowerModel())
    assert chunked.energy_J == pytest.approx(whole.energy_J, rel=1e-12)
    assert np.allclose(chunked.segment_energy_J, whole.segment_energy_J, rtol=1e-12)


@pytest.mark.parametrize("table, key", [
    ("[limits]\nplanar_a_mps2 = 1e-12\n", "planar_a_mps2"),
    ("[limits]\nhinge_j_radps3 = 1e300\n", "hinge_j_radps3"),
    ("[geometry]\nleg_m = 1e200\n", "leg_m"),
    ("[mass]\nblocks_kg = [0.8, 1e9, 0.8, 0.8]\n", "blocks_kg"),
])
def test_robot_values_outside_their_range_are_refused(tmp_path, table, key):
    from htetran_opt.model.robot import load_robot

    (tmp_path / "r.toml").write_text(table)
    with pytest.raises(RobotConfigError, match=rf"r.toml: {key} = .* outside the supported"):
        load_robot(tmp_path / "r.toml")


def test_trajectory_samples_are_bounded_before_writing(tmp_path):
    (tmp_path / "small.txt").write_text(SMALL_MAP)
    rc, _, err = cli("plan", tmp_path / "small.txt", "--tiling", "backtrack", "--export", "csv",
                     "--rate", "1e9", "--out", tmp_path / "out", "--quiet")
    assert_one_line_error(rc, err, "samples", "above the limit of 5,000,000 samples")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# --- class 12: extreme values ------------------------------------------------------------------

@pytest.mark.parametrize("flag, value, needle", [
    ("--speed", "1e-9", "[0.01, 1]"),
    ("--time-limit", "1e308", "above the limit of 1e+06 s"),
])
def test_extreme_plan_values_are_one_line(tmp_path, flag, value, needle):
    (tmp_path / "small.txt").write_text(SMALL_MAP)
    rc, _, err = cli("plan", tmp_path / "small.txt", flag, value, "--out", tmp_path / "out")
    assert_one_line_error(rc, err, flag, needle)


# --- class 6: files that are not UTF-8 ---------------------------------------------------------

def test_non_utf8_robot_file(tmp_path):
    from htetran_opt.model.robot import load_robot

    (tmp_path / "r.toml").write_bytes(b"[geometry]\n# caf\xe9\nleg_m = 0.21\n")
    with pytest.raises(RobotConfigError, match=r"r.toml: not UTF-8 text \(byte 0xe9"):
        load_robot(tmp_path / "r.toml")


def test_non_utf8_ros_yaml(tmp_path):
    write_pgm(tmp_path / "m.pgm", np.full((12, 12), 254))
    write_ros_yaml(tmp_path / "m.yaml", "m.pgm")
    (tmp_path / "m.yaml").write_bytes((tmp_path / "m.yaml").read_bytes() + b"# \xff\xfe\n")
    with pytest.raises(MapError, match=r"m.yaml: not UTF-8 text \(byte 0xff"):
        read_ros_map(tmp_path / "m.yaml", CELL)


def test_non_utf8_plan_json(tmp_path):
    (tmp_path / "plan.json").write_bytes(b'{"schema": "htetran-opt/plan/1", "map": "caf\xe9"}')
    rc, _, err = cli("export", tmp_path / "plan.json", "--out", tmp_path / "x")
    assert_one_line_error(rc, err, "plan.json: not UTF-8 text (byte 0xe9")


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


# --- class 9: checkpoints with NaN / inf weights -----------------------------------------------

@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_checkpoint_with_non_finite_weights_names_the_file(tmp_path, bad):
    torch = pytest.importorskip("torch")
    import solvers
    from solvers.rl import checkpoint

    cfg, policy, _, _ = checkpoint.load_models(checkpoint.DEFAULT_WEIGHTS)
    name, param = next(iter(policy.state_dict().items()))
    with torch.no_grad():
        param.view(-1)[0] = bad
    path = checkpoint.save(tmp_path / "bad.pt", config=cfg, policy=policy)
    with pytest.raises(solvers.SolverError, match=rf"bad.pt: policy weight {name} holds 1 NaN"):
        checkpoint.load_models(path)
    xy = np.random.default_rng(0).random((8, 2))
    problem = solvers.Problem(np.linalg.norm(xy[:, None] - xy[None], axis=2), features=xy)
    with pytest.raises(solvers.SolverError, match="bad.pt"):
        solvers.solve(problem, "rl-ppo", weights=str(path))


# --- classes 8, 12, 13: train arguments checked before training --------------------------------

def _train(tmp_path, *extra):
    return cli("train", "--tiles", "6", "--steps", "1", "--pool", "1", "--val-size", "0",
               "--quiet", *extra, cwd=tmp_path)


@pytest.mark.parametrize("extra, needle", [
    (["--time-limit", "-1"], "--time-limit: expected a positive number"),
    (["--device", "bogus"], "--device 'bogus': not a torch device"),
    (["--steps", "0"], "--steps: expected an integer >= 1"),
])
def test_train_refuses_bad_arguments_before_training(tmp_path, extra, needle):
    pytest.importorskip("torch")
    rc, _, err = _train(tmp_path, "--out", "ck.pt", *extra)
    assert_one_line_error(rc, err, needle)
    assert list(tmp_path.iterdir()) == []  # no checkpoint, no .tmp


def test_train_out_naming_a_folder_is_refused_first(tmp_path):
    pytest.importorskip("torch")
    (tmp_path / "ckpts").mkdir()
    rc, _, err = _train(tmp_path, "--out", "ckpts")
    assert_one_line_error(rc, err, "--out ckpts: is a folder")
    assert list((tmp_path / "ckpts").iterdir()) == []


def test_train_on_cuda_without_cuda(tmp_path):
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    rc, _, err = _train(tmp_path, "--out", "ck.pt", "--device", "cuda")
    assert_one_line_error(rc, err, "--device cuda: no CUDA device")


def test_train_resume_refuses_settings_it_would_ignore(tmp_path):
    pytest.importorskip("torch")
    rc, _, err = _train(tmp_path, "--out", "ck.pt")
    assert rc == 0, err
    rc, _, err = _train(tmp_path, "--out", "ck2.pt", "--resume", "ck.pt", "--set", "hidden=64")
    assert_one_line_error(rc, err, "--set hidden=64", "keeps the settings of its checkpoint")
    assert not (tmp_path / "ck2.pt").exists()


# --- classes 5 and 13: benchmark suites and TSPLIB files ---------------------------------------

def _bench(capsys, tmp_path, *args):
    from htetran_opt.cli.main import main

    code = main(["bench", *map(str, args), "--out", str(tmp_path / "out"), "--quiet"])
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("suite, message", [
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\nseeds = 100000000\n',
     "seeds: 100,000,000 seeds is above the limit of 1,000"),
    ('maps = ["scenario1"]\nsolvers = ["zigzag"]\n[options.zigzg]\nthreshold_m = 1\n',
     "options.zigzg: 'zigzg' is not a solver of this suite"),
])
def test_bad_suite_values_are_one_line(tmp_path, capsys, suite, message):
    (tmp_path / "s.toml").write_text(suite)
    code, err = _bench(capsys, tmp_path, "--suite", tmp_path / "s.toml")
    assert code == 2 and len(err) == 1 and message in err[0], err


def test_bench_negative_max_n(tmp_path, capsys):
    (tmp_path / "a.tsp").write_text("NAME: a\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\n"
                                    "NODE_COORD_SECTION\n1 0 0\n2 0 3\n3 4 0\nEOF\n")
    code, err = _bench(capsys, tmp_path, "--suite", f"tsplib:{tmp_path}", "--max-n", -1)
    assert code == 2 and len(err) == 1 and "--max-n" in err[0] and "-1" in err[0], err


@pytest.mark.parametrize("text, message", [
    ("NAME: big\nTYPE: TSP\nDIMENSION: 1000000000000\nEDGE_WEIGHT_TYPE: EUC_2D\n"
     "NODE_COORD_SECTION\n1 0 0\nEOF\n", "DIMENSION 1,000,000,000,000 is above the limit"),
    ("NAME: f\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n"
     "1 0 0\n2 0 3\n3 4 0\nFIXED_EDGES_SECTION\n1 2\n-1\nEOF\n",
     "FIXED_EDGES_SECTION is not supported"),
])
def test_tsplib_files_that_cannot_be_honoured(tmp_path, text, message):
    (tmp_path / "x.tsp").write_text(text)
    rc, _, err = cli("tsp", tmp_path / "x.tsp", "--solver", "nearest")
    assert_one_line_error(rc, err, "x.tsp", message)


def test_tsplib_empty_fixed_edges_section_is_fine(tmp_path):
    from solvers.tsplib import read_tsplib

    (tmp_path / "x.tsp").write_text("NAME: f\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\n"
                                    "NODE_COORD_SECTION\n1 0 0\n2 0 3\n3 4 0\n"
                                    "FIXED_EDGES_SECTION\n-1\nEOF\n")
    assert read_tsplib(tmp_path / "x.tsp").problem.cost[0, 1] == 3.0


# --- class 11: pose choice on a map where no tile fits ----------------------------------------

def test_poses_on_a_map_with_no_tiles(tmp_path):
    (tmp_path / "half.txt").write_text("L\n")  # two free wedges: no tile fits
    rc, _, err = cli("plan", tmp_path / "half.txt", "--poses", "--out", tmp_path / "out",
                     "--quiet")
    assert rc == 0, err
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["tiles"] == [] and doc["free_wedges"] == 2


# --- class 4: seeds beyond 31 bits -------------------------------------------------------------

def test_seed32_is_deterministic_and_in_range():
    from htetran_opt.limits import seed32

    seeds = [0, 5, 2**31 - 1, 2**31, 2**63, 2**64 + 5, 10**40, -1]
    mapped = [seed32(s) for s in seeds]
    assert mapped[:3] == [0, 5, 2**31 - 1]  # seeds in range are kept
    assert all(0 <= m < 2**31 for m in mapped)
    assert mapped == [seed32(s) for s in seeds]
    assert len(set(mapped[3:])) == len(mapped[3:])


@pytest.mark.parametrize("tiling", ["cpsat", "coverage"])
def test_huge_seeds_plan_deterministically(tmp_path, tiling):
    (tmp_path / "room.txt").write_text("......\n......\n..#...\n......\n")  # 23 cells
    docs = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        rc, _, err = cli("plan", tmp_path / "room.txt", "--tiling", tiling, "--seed",
                         2**64 + 5, "--out", out, "--quiet")
        assert rc == 0, err
        doc = json.loads((out / "plan.json").read_text())
        docs.append((doc["tiles"], doc["order"]))
    assert docs[0] == docs[1]


# --- class 5 (maps): workspaces beyond the size limits -----------------------------------------

def test_oversized_text_and_array_maps_are_refused(tmp_path, robot):
    from htetran_opt.maps.builtin import load_map

    (tmp_path / "wide.txt").write_text(("." * 2100 + "\n") * 2000)
    with pytest.raises(MapError, match=r"wide.txt: text map of 2100 x 2000 cells is 4,200,000"):
        load_map(tmp_path / "wide.txt", robot.cell_size_m)
    (tmp_path / "open.txt").write_text(("." * 200 + "\n") * 130)  # 104,000 free wedges
    with pytest.raises(MapError, match=r"free space is 104,000 wedges, above the limit"):
        load_map(tmp_path / "open.txt", robot.cell_size_m)
    big = np.lib.format.open_memmap(tmp_path / "big.npy", mode="w+", dtype=np.uint8,
                                    shape=(4100, 4000))
    del big
    with pytest.raises(MapError, match=r"big.npy: array of shape \(4100, 4000\)"):
        load_map(tmp_path / "big.npy", robot.cell_size_m)
