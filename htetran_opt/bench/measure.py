"""What the measuring scripts under ``benchmarks/`` share: timing a call, and the command line
recorded beside a result (with repo-relative paths, so recorded results name no machine)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

#: The repository root of a source checkout (the folder that holds ``htetran_opt/``).
REPO_ROOT = Path(__file__).resolve().parents[2]


def timed(fn: Callable[[], Any], *, catch: tuple[type[BaseException], ...] = ()
          ) -> tuple[Any, float, str]:
    """``(value, seconds, error)`` of ``fn()``; an exception of a type in ``catch`` gives
    ``(None, seconds, message)`` instead of propagating."""
    t0 = time.perf_counter()
    try:
        value = fn()
    except catch as exc:
        return None, time.perf_counter() - t0, str(exc)
    return value, time.perf_counter() - t0, ""


def repo_relative(arg: str) -> str:
    """An absolute path (or ``--flag=/abs/path``) rewritten relative to the repository root;
    anything else unchanged."""
    if arg.startswith("--") and "=" in arg:
        flag, value = arg.split("=", 1)
        return f"{flag}={repo_relative(value)}"
    if os.path.isabs(arg):
        return os.path.relpath(arg, REPO_ROOT)
    return arg


def recorded_command(script: str, argv: Sequence[str]) -> str:
    """``python benchmarks/<script> ARGS`` as recorded beside a result."""
    return " ".join(["python", f"benchmarks/{script}", *(repo_relative(a) for a in argv)])


def emit(lines: Sequence[str], out: str | os.PathLike | None) -> str:
    """Print a result (Markdown lines) and write it to ``out`` when given; returns the text."""
    text = "\n".join(lines) + "\n"
    print(text)
    if out:
        Path(out).write_text(text, encoding="utf-8")
    return text
