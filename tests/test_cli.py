"""The command line end to end: outputs, exit codes, no traceback, nothing half-written."""

import json
import subprocess
import sys

import pytest

from htetran_opt.cli import main


def test_plan_on_default_map(tmp_path, capsys):
    assert main(["plan", "--out", str(tmp_path), "--quiet"]) == 0
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert (tmp_path / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # tiles no collision-free motion reaches are left out and counted uncovered
    gone = len(doc["unreachable_tiles"])
    assert doc["map"] == "scenario1" and len(doc["tiles"]) + gone == 56
    assert sorted(doc["order"]) == list(range(56 - gone))
    assert doc["free_wedges"] == 224 and doc["covered_wedges"] == 224 - 4 * gone
    assert len(doc["uncovered_wedges"]) == 4 * gone
    t = doc["tiles"][0]
    assert set(t) >= {"morphology", "rotation", "blocks", "waypoint"}
    assert len(t["blocks"]) == 4 and len(t["waypoint"]) == 3
    c = doc["cost"]
    assert c["total"] == pytest.approx(c["translation"] + c["transformation"] + c["orientation"])
    assert "cost" in capsys.readouterr().out


def test_plan_reports_uncovered_wedges(tmp_path):
    (tmp_path / "m.txt").write_text("....\n...J\n")
    assert main(["plan", str(tmp_path / "m.txt"), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert doc["free_wedges"] == 30
    # 2 wedges no tile fits, plus the tiles no collision-free motion reaches (left out)
    uncovered = 2 + 4 * len(doc["unreachable_tiles"])
    assert len(doc["uncovered_wedges"]) == doc["free_wedges"] - doc["covered_wedges"] == uncovered
    assert doc["uncovered_share"] == pytest.approx(uncovered / 30)


@pytest.mark.parametrize("args, message", [
    (["plan", "MAP", "--solver", "nearst"], "unknown solver"),
    (["plan", "MAP", "--robot", "ROBOT"], "leg_m must be > 0"),
    (["plan", "BAD"], "unknown map character"),
])
def test_user_errors_exit_2_without_traceback(tmp_path, args, message):
    (tmp_path / "m.txt").write_text("..\n..\n")
    (tmp_path / "bad.txt").write_text("..\n.?\n")
    (tmp_path / "r.toml").write_text("[geometry]\nleg_m = 0\n")
    subs = {"MAP": str(tmp_path / "m.txt"), "BAD": str(tmp_path / "bad.txt"),
            "ROBOT": str(tmp_path / "r.toml")}
    out = tmp_path / "out"
    argv = [subs.get(a, a) for a in args] + ["--out", str(out)]
    proc = subprocess.run([sys.executable, "-m", "htetran_opt.cli", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert message in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("htetran-opt: error:")
    assert not out.exists() or not any(out.iterdir())


def test_write_all_replaces_folders_and_leaves_nothing_on_failure(tmp_path):
    from htetran_opt.errors import HtetranError
    from htetran_opt.files.outdir import write_all

    (tmp_path / "a.txt").write_text("old")
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x").write_text("old")

    def bag(p):
        p.mkdir()
        (p / "y").write_text("new")

    write_all(tmp_path, {"a.txt": lambda p: p.write_text("new"), "bag": bag})
    assert (tmp_path / "a.txt").read_text() == "new"
    assert [f.name for f in (tmp_path / "bag").iterdir()] == ["y"]

    def boom(p):
        raise HtetranError("writer failed")

    with pytest.raises(HtetranError, match="writer failed"):
        write_all(tmp_path, {"a.txt": lambda p: p.write_text("newer"), "b.txt": boom})
    assert (tmp_path / "a.txt").read_text() == "new"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a.txt", "bag"]
