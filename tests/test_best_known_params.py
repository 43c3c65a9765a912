"""benchmarks/best_known.py: extra LKH parameters are passed exactly, bad ones refused."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import best_known  # noqa: E402


def test_pairs_become_lkh_parameter_lines():
    text = best_known.lkh_params(["initial_period=300", " MAX_CANDIDATES = 6 "])
    assert text == "INITIAL_PERIOD = 300\nMAX_CANDIDATES = 6\n"
    assert best_known.lkh_params([]) == ""


@pytest.mark.parametrize("bad", ["INITIAL_PERIOD", "=3", "MAX_TRIALS=", "RUNS=3", "seed=2"])
def test_bad_or_owned_parameters_are_refused(bad):
    with pytest.raises(SystemExit, match="--lkh-param"):
        best_known.lkh_params([bad])


def test_lkh_param_needs_by_lkh(capsys):
    with pytest.raises(SystemExit):
        best_known.main(["--by", "ils", "--lkh-param", "MAX_TRIALS=5", "--instances", "x"])
    assert "--lkh-param is for --by lkh only" in capsys.readouterr().err


def test_lkh_parts_passes_never_get_worse_and_are_recorded_exactly():
    pytest.importorskip("elkai")
    import numpy as np

    from solvers import Problem, SparseProblem

    rng = np.random.default_rng(0)
    xy = rng.random((120, 2)) * 10
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    c = d * (1 + 0.3 * rng.random(120))
    sp = SparseProblem.from_dense(Problem(c, closed=True, features=xy), 8)
    one = best_known.long_lkh_parts(sp, 20, 1, "nearest", 1, runs=1, part_size=40,
                                    max_trials=40, polish=False)
    three = best_known.long_lkh_parts(sp, 20, 1, "nearest", 3, runs=1, part_size=40,
                                      max_trials=40, polish=False)
    assert three[0] <= one[0] + 1e-9
    assert "passes=3" in three[1] and "no polish (polish=False)" in three[1]
    assert three[1].count("pass ") >= 3
    zig = best_known.long_lkh_parts(sp, 20, 1, "zigzag", 1, runs=1, part_size=40,
                                    max_trials=40, polish=False)
    assert "initial order by the given order" in zig[1]


def test_u_order_is_a_closed_boustrophedon():
    import numpy as np

    gx, gy = np.meshgrid(np.arange(20.0), np.arange(10.0))
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    u = best_known.u_order(xy, 1.0)
    assert sorted(u.tolist()) == list(range(len(xy)))
    steps = np.hypot(*(xy[np.roll(u, -1)] - xy[u]).T)  # the closing step included
    assert steps.max() <= 1.0 + 1e-9  # every step, the closing one too, to a grid neighbour
    assert (xy[u[: len(u) // 2], 0] < 10).all()  # up the left half first


def test_best_lkh_counts_only_lkh_runs_without_ils(tmp_path, monkeypatch):
    import numpy as np

    from solvers import Problem

    monkeypatch.setattr(best_known, "FILE", tmp_path / "best_known.json")
    p = Problem(np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 1.0], [2.0, 1.0, 0.0]]), name="tiny")
    assert best_known.best_lkh(p) is None
    best_known.record(p, 10.0, {"by": "the project's ils, one run"})
    assert best_known.best_lkh(p) is None and best_known.best(p) == 10.0
    best_known.record(p, 11.0, {"by": "LKH-3 (elkai 2.0.1), default parameters"})
    best_known.record(p, 10.5, {"by": "LKH-3 (elkai 2.0.1) by the project's decomposition "
                                      "(solvers.lkh_parts), then polished by ils"})
    assert best_known.best_lkh(p) == 11.0 and best_known.best(p) == 10.0


def test_lookups_read_and_hash_once_and_follow_new_records(tmp_path, monkeypatch):
    import numpy as np

    from solvers import Problem

    monkeypatch.setattr(best_known, "FILE", tmp_path / "best_known.json")
    p = Problem(np.array([[0.0, 2.0, 3.0], [2.0, 0.0, 1.0], [3.0, 1.0, 0.0]]), name="tri")
    best_known.record(p, 12.0, {"by": "LKH-3 (elkai 2.0.1), default parameters"})
    reads, hashes = [], []
    load, sha = best_known.load, best_known.hashlib.sha256
    monkeypatch.setattr(best_known, "load", lambda: reads.append(1) or load())
    monkeypatch.setattr(best_known.hashlib, "sha256", lambda: hashes.append(1) or sha())
    assert best_known.best(p) == 12.0 and best_known.best_lkh(p) == 12.0
    assert best_known.best(p) == 12.0 and len(reads) == 1 and hashes == []  # hashed by record
    best_known.record(p, 9.0, {"by": "the project's ils, one run"})
    assert best_known.best(p) == 9.0 and best_known.best_lkh(p) == 12.0  # the new file read
    other = Problem(np.array([[0.0, 2.0, 3.0], [2.0, 0.0, 1.0], [3.5, 1.0, 0.0]]), name="tri")
    assert best_known.best(other) is None and len(hashes) == 1  # another instance, same name
