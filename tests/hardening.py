"""Helpers shared by the fuzz battery for bad and extreme inputs (``test_hardening_*.py``):
run the CLI in a subprocess, check a one-line error, snapshot an output folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SMALL_MAP = "........\n........\n........\n........\n"  # 8 x 4 cells: 32 square tiles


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


def snapshot(folder: Path) -> dict:
    """Every path under ``folder`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}
