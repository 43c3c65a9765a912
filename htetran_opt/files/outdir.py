"""Writing results into an output folder all at once: nothing half-way on failure."""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from htetran_opt.errors import HtetranError
from solvers.stop import shield


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def ensure_dir(out_dir: str | Path) -> Path:
    """Create the output folder (and parents) or say in one line why it cannot be."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HtetranError(f"{out}: cannot create output folder ({exc.strerror})") from None
    if not out.is_dir():
        raise HtetranError(f"{out}: not a folder")
    return out


#: names of the trajectory files a plan writes (``trajectory.<ext>``,
#: ``trajectory_region<R>.<ext>``, bag folders ``trajectory_bag``, the ``mission.yaml``; and
#: the ``.bag`` folders of earlier versions): stale once another plan replaces plan.json
_TRAJECTORY_NAME = re.compile(r"trajectory(_region\d+)?(\.csv|\.json|_bag|\.bag)|mission\.yaml")


def stale_outputs(out_dir: str | Path, keep) -> list[str]:
    """Trajectory files in ``out_dir`` that a new plan writing ``keep`` makes stale."""
    out = Path(out_dir)
    if not out.is_dir():
        return []
    try:
        names = sorted(p.name for p in out.iterdir())
    except OSError:
        return []
    keep = set(keep)
    return [n for n in names if _TRAJECTORY_NAME.fullmatch(n) and n not in keep]


def write_all(out_dir: str | Path, writers: dict[str, Callable[[Path], None]],
              remove=()) -> list[Path]:
    """Run each ``writers[name](tmp_path)`` in a scratch folder inside ``out_dir``, then move
    the results into place (files or folders, replacing earlier ones) and delete the earlier
    outputs named in ``remove``. If any writer or move fails, or an interrupt arrives,
    ``out_dir`` is left exactly as it was and the scratch folder is gone; the moves themselves
    run under an interrupt shield, so they are never cut half-way."""
    out = ensure_dir(out_dir)
    remove = [n for n in remove if n not in writers]
    try:
        scratch = Path(tempfile.mkdtemp(prefix=".htetran-", dir=out))
    except OSError as exc:
        raise HtetranError(f"{out}: cannot write into the output folder "
                           f"({exc.strerror})") from None
    try:
        for name, write in writers.items():
            try:
                write(scratch / name)
            except OSError as exc:
                raise HtetranError(f"{out}: cannot write {name} ({exc.strerror or exc}); "
                                   "the folder is unchanged") from None
        with shield():
            _move_into_place(out, scratch, writers, remove)
        return [out / name for name in writers]
    finally:
        with shield():
            shutil.rmtree(scratch, ignore_errors=True)


def _move_into_place(out: Path, scratch: Path, writers, remove) -> None:
    old = scratch / ".replaced"
    aside, placed = [], []
    try:
        old.mkdir()
        for name in writers:
            target = out / name
            if target.exists() or target.is_symlink():
                os.replace(target, old / name)
                aside.append(name)
            os.replace(scratch / name, target)
            placed.append(name)
        for name in remove:
            target = out / name
            if target.exists() or target.is_symlink():
                os.replace(target, old / name)
                aside.append(name)
    except OSError as exc:
        for name in placed:
            _remove(out / name)
        for name in aside:
            os.replace(old / name, out / name)
        raise HtetranError(f"{out}: cannot write {exc.filename or ''} ({exc.strerror}); "
                           "the folder is unchanged") from None
