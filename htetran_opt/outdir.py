"""Writing results into an output folder all at once: nothing half-way on failure."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import HtetranError


def write_all(out_dir: str | Path, writers: dict[str, Callable[[Path], None]]) -> list[Path]:
    """Run each ``writers[name](tmp_path)`` in a scratch folder, then move the files into
    ``out_dir``. If any writer fails, ``out_dir`` is left as it was."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HtetranError(f"{out}: cannot create output folder ({exc.strerror})") from None
    if not out.is_dir():
        raise HtetranError(f"{out}: not a folder")
    scratch = Path(tempfile.mkdtemp(prefix=".htetran-", dir=out))
    try:
        for name, write in writers.items():
            write(scratch / name)
        done = []
        for name in writers:
            os.replace(scratch / name, out / name)
            done.append(out / name)
        return done
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
