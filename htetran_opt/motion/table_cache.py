"""A disk cache for tables that depend only on the robot's geometry (not on the map).

The motion lattice's swept wedge sets (:mod:`htetran_opt.motion.primitives`) take seconds to
build and are the same for every map of a robot, so a process loads them from a file built
by an earlier one. Each file is named by a *key*: a SHA-256 digest of :data:`FORMAT_VERSION`,
the caller's parameters and the source text of the modules the tables are computed by (an
edit to any of them makes a new key, never a stale hit). The file holds its key and a digest
of its arrays; a file that cannot be read, holds another key or whose arrays do not match their
digest is rebuilt with a one-line warning (log ``htetran_opt.motion.table_cache``). Files are
written to a temporary name and renamed, so a reader never sees half a file; a cache folder
that cannot be created or written is skipped (the tables are built in every process then).

A table keeps up to :data:`MAX_FILES` files, one per key (e.g. robots with other servo
angles), the most recently used ones: a hit sets its file's modification time to now (to the
nanosecond), and writing a file removes that table's files beyond the bound, least recently
used first (only files named as the cache names them). So a user who alternates a few robots
builds each table once, and files of keys that edits made stale are pushed out, never piling
up. On a file system of coarse timestamps (FAT: 2 s, some network ones: 1 s) files used within
one tick tie; the process then orders the files it used itself by its own use, and the file
just written and the file this process used last before it are never removed (within a bound
of 2 or more), so a hit followed by a build keeps both whatever the clock's grain.

The folder: ``HTETRAN_OPT_CACHE_DIR`` if set and not empty, else ``~/.cache/htetran-opt``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import os
import re
import tempfile
import threading
import time
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: Bumped whenever what a file holds or how it is laid out changes.
FORMAT_VERSION = 1
#: Files kept per table (one per key): the most recently used ones.
MAX_FILES = 4
ENV_VAR = "HTETRAN_OPT_CACHE_DIR"
_META = "__key__"
_DIGEST = "__digest__"

#: This process's uses of cache files (path -> a number that grows with each use): breaks ties
#: of modification times that a coarse file system rounds together.
_uses: dict[str, int] = {}
_use_count = itertools.count(1)
_use_lock = threading.Lock()


def cache_dir() -> Path:
    """The cache folder (``HTETRAN_OPT_CACHE_DIR``, else ``~/.cache/htetran-opt``)."""
    env = os.environ.get(ENV_VAR, "")
    return Path(env) if env else Path.home() / ".cache" / "htetran-opt"


def table_key(name: str, params, modules: Iterable) -> str:
    """The hex digest of the format version, ``name``, ``params`` (JSON-able) and the source
    files of ``modules``."""
    h = hashlib.sha256()
    h.update(json.dumps({"format": FORMAT_VERSION, "name": name, "params": params},
                        sort_keys=True).encode())
    for mod in modules:
        h.update(mod.__name__.encode())
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()


def arrays_digest(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cache_path(name: str, key: str) -> Path:
    return cache_dir() / f"{name}-{key[:24]}.npz"


def load_or_build(name: str, key: str, build: Callable[[], dict[str, np.ndarray]],
                  keep: int = MAX_FILES) -> dict[str, np.ndarray]:
    """The arrays of table ``name`` with key ``key``: from the cache file when it is sound,
    else ``build()``, then written to the cache (when the folder can be written) and the
    table's files beyond the ``keep`` most recently used removed."""
    if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
        raise ValueError(f"table cache: keep must be a whole number >= 1, got {keep!r}")
    path = cache_path(name, key)
    if path.exists():
        got, why = _read(path, key)
        if got is not None:
            _touch(path)  # the most recently used file now
            return got
        log.warning("%s: %s; rebuilding the %s tables", path, why, name)
    arrays = {k: np.asarray(v) for k, v in build().items()}
    if _write(path, key, arrays):
        _touch(path)
        _prune(name, path, keep)
    return arrays


def _touch(path: Path) -> None:
    """Mark ``path`` used now: its modification time, to the nanosecond the clock gives (the
    file system's own stamp of a write can be a few ms coarse, and the file system may round
    this one too; a folder that cannot be written leaves the order of the writes), and this
    process's use order (:data:`_uses`), which does not depend on the file system."""
    with _use_lock:
        _uses[str(path)] = next(_use_count)
    now = time.time_ns()
    try:
        os.utime(path, ns=(now, now))
    except OSError as exc:
        log.debug("%s: use not recorded (%s)", path, exc)


def _read(path: Path, key: str):
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        return None, f"unreadable cache file ({type(exc).__name__})"
    meta, digest = data.pop(_META, None), data.pop(_DIGEST, None)
    if meta is None or digest is None:
        return None, "not a cache file of this format"
    if str(meta) != key:
        return None, "stale cache file (another key)"
    if str(digest) != arrays_digest(data):
        return None, "corrupt cache file (digest mismatch)"
    return data, ""


def _write(path: Path, key: str, arrays: dict[str, np.ndarray]) -> bool:
    """Write the cache file atomically; False when the folder cannot be written."""
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays, **{_META: np.array(key), _DIGEST:
                                     np.array(arrays_digest(arrays))})
        os.replace(tmp, path)
        tmp = None
        log.debug("%s: %s tables cached", path, path.stem)
        return True
    except OSError as exc:  # read-only or full folder: build in every process instead
        log.debug("%s: not cached (%s)", path, exc)
        return False
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _prune(name: str, kept: Path, keep: int) -> None:
    """Keep ``kept`` (just written) and the ``keep - 1`` most recently used other files of
    table ``name``; remove the rest. The other file this process used last (a hit, or its
    previous write) comes first; then the latest modification time, then, for times a coarse
    file system made equal, the later use by this process (files it did not use: before those
    it did), then the name. Only regular files named exactly as :func:`cache_path` names them
    (``<name>-<24 hex>.npz``) count and are removed, nothing else."""
    pattern = re.compile(re.escape(name) + r"-[0-9a-f]{24}\.npz")
    try:
        entries = list(kept.parent.iterdir())
    except OSError:
        return
    others = []
    for entry in entries:
        if entry.name == kept.name or not pattern.fullmatch(entry.name):
            continue
        try:
            if entry.is_symlink() or not entry.is_file():
                continue
            mtime = entry.stat().st_mtime_ns
        except OSError:  # gone meanwhile (another process pruned it)
            continue
        with _use_lock:
            use = _uses.get(str(entry), 0)
        others.append([False, mtime, use, entry.name, entry])
    if others:
        last = max(others, key=lambda o: o[2])
        last[0] = last[2] > 0  # the file this process used last: never pushed out by the clock
    others.sort(key=lambda o: o[:4], reverse=True)
    for *_, entry in others[keep - 1:]:
        try:
            entry.unlink()
            log.debug("%s: removed (the %s tables keep %d files)", entry, name, keep)
        except OSError as exc:
            log.debug("%s: not removed (%s)", entry, exc)


__all__ = ["ENV_VAR", "FORMAT_VERSION", "MAX_FILES", "arrays_digest", "cache_dir", "cache_path",
           "load_or_build", "table_key"]
