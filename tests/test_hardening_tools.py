"""Fuzz battery (issue 13), the other commands: RL checkpoints, train arguments, benchmark
suites and TSPLIB files; every input is generated here.

Each test names the defect class it covers. A user's mistake must end in one line naming the
file and place, exit code 2 and no traceback; interrupts stop quickly, exit 130/143 and leave
earlier outputs exactly as they were. Shared helpers: ``tests/hardening.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hardening import assert_one_line_error, cli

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
