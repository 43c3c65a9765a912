"""The disk cache of the motion lattice tables: a hit is the fresh build, bad files are rebuilt
with one warning, an unwritable folder only skips caching, a table keeps its most recently used
files up to a bound. Every test has its own cache folder."""

import logging
import os
import time
import types

import numpy as np
import pytest

from htetran_opt.model.morphology import servo_angles_rad
from htetran_opt.motion import primitives, table_cache


@pytest.fixture
def servo(robot):
    return np.round(servo_angles_rad(robot), 12)  # as primitives.lattice keys them


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv(table_cache.ENV_VAR, str(folder))
    primitives._lattice.cache_clear()  # the in-process cache would hide the disk
    yield folder
    primitives._lattice.cache_clear()


def _same(a, b) -> None:
    assert len(a.primitives) == len(b.primitives) > 0
    for p, q in zip(a.primitives, b.primitives, strict=True):
        assert (p.kind, p.src, p.dst, p.shift, p.hinge, p.quarter, p.landing) == \
            (q.kind, q.src, q.dst, q.shift, q.hinge, q.quarter, q.landing)
        assert p.wedges.dtype == q.wedges.dtype and np.array_equal(p.wedges, q.wedges)
    assert a.spins.keys() == b.spins.keys()
    for k, s in a.spins.items():
        assert (s.src, s.quarters) == (b.spins[k].src, b.spins[k].quarters)
        assert np.array_equal(s.wedges, b.spins[k].wedges)
    assert a.shape_path == b.shape_path and a.reach == b.reach
    assert np.array_equal(a.servo, b.servo)


def _lattice(servo):
    primitives._lattice.cache_clear()
    return primitives.lattice(servo)


def _file(folder):
    files = sorted(folder.glob("lattice-*.npz"))
    assert len(files) == 1, files
    return files[0]


def test_hit_equals_fresh_build(cache, servo, caplog):
    fresh = primitives.from_tables(servo, primitives.build_tables(servo))
    with caplog.at_level(logging.WARNING):
        first = _lattice(servo)  # builds and writes
        path = _file(cache)
        raw, inode = path.read_bytes(), path.stat().st_ino
        second = _lattice(servo)  # reads
    assert not caplog.records
    assert path.stat().st_ino == inode and path.read_bytes() == raw  # read, not written again
    assert not list(cache.glob("*.tmp"))  # the temporary file was renamed
    _same(fresh, first)
    _same(fresh, second)


def test_key_follows_parameters_and_format(servo, monkeypatch):
    mods = primitives._TABLE_MODULES
    k = table_cache.table_key("lattice", {"servo": servo.ravel().tolist()}, mods)
    assert k == table_cache.table_key("lattice", {"servo": servo.ravel().tolist()}, mods)
    other = (servo + 0.01).ravel().tolist()
    assert k != table_cache.table_key("lattice", {"servo": other}, mods)
    assert k != table_cache.table_key("lattice", {"servo": servo.ravel().tolist()}, mods[:-1])
    monkeypatch.setattr(table_cache, "FORMAT_VERSION", table_cache.FORMAT_VERSION + 1)
    assert k != table_cache.table_key("lattice", {"servo": servo.ravel().tolist()}, mods)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "flipped", "stale"])
def test_bad_file_is_rebuilt_with_one_warning(cache, servo, caplog, damage):
    good = _lattice(servo)
    path = _file(cache)
    raw = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not a cache file")
    elif damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "flipped":  # one array value changed, the file still reads
        with np.load(path) as f:
            data = {k: f[k] for k in f.files}
        data["wedges"] = data["wedges"].copy()
        data["wedges"][0, 0] += 1
        np.savez(path, **data)
    else:  # a sound file of another key under this name
        with np.load(path) as f:
            data = {k: f[k] for k in f.files}
        data["__key__"] = np.array("0" * 64)
        np.savez(path, **data)
    with caplog.at_level(logging.WARNING, logger="htetran_opt.motion.table_cache"):
        again = _lattice(servo)
    warnings = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "\n" not in warnings[0].getMessage()
    assert "rebuilding" in warnings[0].getMessage()
    _same(good, again)
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        _same(good, _lattice(servo))  # the rebuilt file is sound again
    assert not caplog.records


def test_unwritable_folder_skips_caching(tmp_path, monkeypatch, servo, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv(table_cache.ENV_VAR, str(blocker / "cache"))  # cannot be created
    try:
        with caplog.at_level(logging.WARNING):
            lat = _lattice(servo)
    finally:
        primitives._lattice.cache_clear()
    assert not caplog.records
    _same(primitives.from_tables(servo, primitives.build_tables(servo)), lat)
    assert blocker.read_text() == "x"


def test_default_folder(monkeypatch, tmp_path):
    monkeypatch.delenv(table_cache.ENV_VAR, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert table_cache.cache_dir() == tmp_path / ".cache" / "htetran-opt"
    monkeypatch.setenv(table_cache.ENV_VAR, "")
    assert table_cache.cache_dir() == tmp_path / ".cache" / "htetran-opt"
    monkeypatch.setenv(table_cache.ENV_VAR, str(tmp_path / "x"))
    assert table_cache.cache_dir() == tmp_path / "x"


def test_writing_a_table_removes_only_its_files_of_other_keys(cache):
    cache.mkdir()
    old = cache / f"demo-{'0' * 24}.npz"
    older = cache / f"demo-{'9abc' * 6}.npz"
    keep = {  # what the cache does not name so, or names for another table: left alone
        "other": cache / f"demo2-{'0' * 24}.npz",
        "hyphen": cache / f"demo-x-{'0' * 24}.npz",
        "short": cache / f"demo-{'0' * 23}.npz",
        "upper": cache / f"demo-{'A' * 24}.npz",
        "tmp": cache / f"demo-{'1' * 24}.abc123.tmp",
        "suffix": cache / f"demo-{'2' * 24}.npz.bak",
        "text": cache / "demo-notes.txt",
    }
    for p in (old, older, *keep.values()):
        p.write_bytes(b"x")
    folder = cache / f"demo-{'3' * 24}.npz"  # a folder named like a file: not removed
    folder.mkdir()
    outside = cache.parent / "outside.npz"
    outside.write_bytes(b"y")
    link = cache / f"demo-{'4' * 24}.npz"
    link.symlink_to(outside)
    key = "ab" * 32
    got = table_cache.load_or_build("demo", key, lambda: {"a": np.arange(3)}, keep=1)
    assert np.array_equal(got["a"], np.arange(3))
    new = table_cache.cache_path("demo", key)
    assert new.is_file() and not old.exists() and not older.exists()
    assert all(p.read_bytes() == b"x" for p in keep.values())
    assert folder.is_dir() and link.is_symlink() and outside.read_bytes() == b"y"
    # a hit writes nothing and so removes nothing
    old.write_bytes(b"x")
    table_cache.load_or_build("demo", key, lambda: pytest.fail("rebuilt"), keep=1)
    assert old.exists()


def test_a_new_key_adds_a_lattice_file_beside_the_first(cache, servo, monkeypatch):
    _lattice(servo)
    first = _file(cache)
    monkeypatch.setattr(table_cache, "FORMAT_VERSION", table_cache.FORMAT_VERSION + 1)
    _lattice(servo)  # another key: built again, the first file kept (within the bound)
    files = sorted(cache.glob("lattice-*.npz"))
    assert len(files) == 2 and first in files


def _robot_file(folder, h1_range):
    path = folder / f"robot-{h1_range[0]:g}.toml"
    path.write_text(f"[hinges]\nh1_range_deg = [{h1_range[0]}, {h1_range[1]}]\n")
    return path


def test_two_robots_alternating_build_each_table_once(cache, tmp_path, monkeypatch):
    from htetran_opt.model.robot import load_robot

    # two robot files of other hinge ranges: morphology "S" needs h1 = 90 deg, reached as
    # 90 in [90, 270] and as 450 in [270, 450], so other servo angles, another table
    servos = {name: np.round(servo_angles_rad(load_robot(_robot_file(tmp_path, rng))), 12)
              for name, rng in (("a", (90.0, 270.0)), ("b", (270.0, 450.0)))}
    assert not np.array_equal(servos["a"], servos["b"])
    builds = []
    real_build = primitives.build_tables

    def counting_build(servo):
        builds.append(next(n for n, s in servos.items() if np.array_equal(s, servo)))
        return real_build(servo)

    monkeypatch.setattr(primitives, "build_tables", counting_build)
    first = {}
    for name in ("a", "b", "a", "b", "a"):  # every process's in-memory cache is new
        lat = _lattice(servos[name])
        if name in first:
            _same(first[name], lat)  # the hit is what was built
        else:
            first[name] = lat
    assert builds == ["a", "b"]  # each built once, every later use a hit
    assert len(list(cache.glob("lattice-*.npz"))) == 2


def _demo(key: str, build=None):
    value = int(key[0], 16)
    return table_cache.load_or_build(
        "demo", key, build or (lambda: {"a": np.full(3, value)}))


def _demo_keys(cache) -> set:
    return {p.name for p in cache.glob("demo-*.npz")}


@pytest.fixture(params=["fine", "coarse"])
def clock(request, monkeypatch):
    """A fresh process's use record and a clock: the real one, or one so coarse (as a FAT or
    network file system's timestamps) that every use falls in the same tick."""
    monkeypatch.setattr(table_cache, "_uses", {})
    if request.param == "coarse":
        tick = time.time_ns() // 2_000_000_000 * 2_000_000_000
        monkeypatch.setattr(table_cache, "time", types.SimpleNamespace(time_ns=lambda: tick))
    return request.param


def test_the_bound_keeps_the_most_recently_used_files(cache, clock):
    keys = [f"{i:x}" * 64 for i in range(7)]
    names = [table_cache.cache_path("demo", k).name for k in keys]
    bound = table_cache.MAX_FILES
    assert bound >= 2
    for i in range(bound):
        _demo(keys[i])
    assert _demo_keys(cache) == set(names[:bound])
    # a hit: read, not built, and now the most recently used
    assert np.array_equal(_demo(keys[0], lambda: pytest.fail("rebuilt"))["a"], np.zeros(3))
    _demo(keys[bound])  # one past the bound: the least recently used one (keys[1]) goes
    assert _demo_keys(cache) == {names[0], *names[2:bound + 1]}
    _demo(keys[bound + 1])  # then keys[2]
    assert _demo_keys(cache) == {names[0], *names[3:bound + 2]}
    built = []
    _demo(keys[1], lambda: built.append(1) or {"a": np.ones(3)})  # pruned: built again
    assert built == [1] and len(_demo_keys(cache)) == bound
    if clock == "coarse":  # every file stamped alike: the order was this process's own
        assert len({p.stat().st_mtime_ns for p in cache.glob("demo-*.npz")}) == 1


def _stamp(path, seconds_ago: float) -> None:
    t = time.time_ns() - int(seconds_ago * 1e9)
    os.utime(path, ns=(t, t))


def _demo_kept(key: str, keep: int, build=None):
    value = int(key[0], 16)
    return table_cache.load_or_build(
        "demo", key, build or (lambda: {"a": np.full(3, value)}), keep=keep)


@pytest.mark.parametrize("keep", [1, 2, 4])
def test_a_file_just_hit_is_kept_whatever_its_time(cache, monkeypatch, keep):
    """Files other processes used (stamped by a clock ahead of this one, as a network file
    system's server can be): a hit here stamps its file older than theirs, yet the build that
    follows keeps it (within a bound of two or more) and removes the oldest of the others."""
    keys = [f"{i:x}" * 64 for i in range(6)]
    paths = [table_cache.cache_path("demo", k) for k in keys]
    for i in range(keep):  # the bound reached
        _demo_kept(keys[i], keep)
    for i in range(keep):
        _stamp(paths[i], 100 - i)  # keys[0] oldest, keys[keep - 1] newest
    monkeypatch.setattr(table_cache, "_uses", {})  # a new process: files of others only
    behind = time.time_ns() - 200 * 10**9  # this clock is behind the one that stamped them
    monkeypatch.setattr(table_cache, "time", types.SimpleNamespace(time_ns=lambda: behind))
    hit = keep - 1
    assert np.array_equal(_demo_kept(keys[hit], keep, lambda: pytest.fail("rebuilt"))["a"],
                          np.full(3, hit))
    assert all(paths[hit].stat().st_mtime_ns < paths[i].stat().st_mtime_ns
               for i in range(hit))  # the hit is stamped oldest now
    _demo_kept(keys[5], keep)  # written: one past the bound, one file goes
    left = {p.name for p in paths if p.exists()}
    if keep == 1:
        assert left == {paths[5].name}  # the bound holds, the hit included
    else:  # the hit kept; of the others the oldest stamp (keys[0]) goes
        assert left == {paths[5].name, *(p.name for p in paths[1:keep])}


def test_without_uses_of_its_own_a_process_goes_by_the_times(cache, monkeypatch):
    monkeypatch.setattr(table_cache, "_uses", {})
    keys = [f"{i:x}" * 64 for i in range(6)]
    paths = [table_cache.cache_path("demo", k) for k in keys]
    ages = [5, 50, 1, 20]  # not in name order
    for i, age in enumerate(ages):
        _demo(keys[i])
        _stamp(paths[i], age)
    monkeypatch.setattr(table_cache, "_uses", {})  # a new process
    _demo(keys[5])
    assert not paths[1].exists()  # the oldest stamp goes
    assert all(paths[i].exists() for i in (0, 2, 3, 5))


def test_the_bound_must_be_a_whole_number_of_at_least_one(cache):
    for keep in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="keep must be a whole number >= 1"):
            table_cache.load_or_build("demo", "ab" * 32, lambda: {"a": np.arange(3)}, keep)
    assert not cache.exists()  # refused before anything was built or written
