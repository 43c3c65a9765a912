"""Writing results into an output folder all at once: nothing half-way on failure."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from htetran_opt.errors import HtetranError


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


def write_all(out_dir: str | Path, writers: dict[str, Callable[[Path], None]]) -> list[Path]:
    """Run each ``writers[name](tmp_path)`` in a scratch folder inside ``out_dir``, then move
    the results into place (files or folders, replacing earlier ones). If any writer or move
    fails, ``out_dir`` is left exactly as it was."""
    out = ensure_dir(out_dir)
    scratch = Path(tempfile.mkdtemp(prefix=".htetran-", dir=out))
    try:
        for name, write in writers.items():
            write(scratch / name)
        old = scratch / ".replaced"
        old.mkdir()
        aside, placed = [], []
        try:
            for name in writers:
                target = out / name
                if target.exists() or target.is_symlink():
                    os.replace(target, old / name)
                    aside.append(name)
                os.replace(scratch / name, target)
                placed.append(name)
        except OSError as exc:
            for name in placed:
                _remove(out / name)
            for name in aside:
                os.replace(old / name, out / name)
            raise HtetranError(f"{out}: cannot write {exc.filename or ''} ({exc.strerror}); "
                               "the folder is unchanged") from None
        return [out / name for name in writers]
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
