"""CSV: one comment line (format, frame, rate, units), a column header, one row per sample."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trajectories.dofs import DOF_NAMES
from trajectories.errors import TrajectoryError
from trajectories.sample import Samples

MAGIC = "htetran-opt trajectory v1"
_CHUNK_ROWS = 20_000
COLUMNS: tuple[str, ...] = (
    ("t",)
    + DOF_NAMES
    + tuple(f"{n}_dot" for n in DOF_NAMES)
    + tuple(f"{n}_ddot" for n in DOF_NAMES)
    + ("segment", "phase", "phase_kind")
)
_UNITS = (
    "units: t [s]; x, y [m]; psi, h1, h2, h3 [rad]; *_dot per s; *_ddot per s^2; "
    "psi continuous (not wrapped), counter-clockwise from the frame x axis"
)


def write_csv(samples: Samples, path: Path, *, frame_id: str = "map") -> None:
    rate = "" if samples.rate_hz is None else f"{samples.rate_hz:.12g}"
    head = f"# {MAGIC}; frame_id={frame_id}; rate_hz={rate}; {_UNITS}\n"
    kinds = np.array(list(samples.phase_kinds) + [""], dtype=object)
    kind_col = kinds[np.where(samples.phase >= 0, samples.phase, len(kinds) - 1)]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(head)
        fh.write(",".join(COLUMNS) + "\n")
        # in chunks: a 10,000-tile plan has millions of samples, and Python floats and
        # strings for all of them at once take gigabytes
        for lo in range(0, len(samples.t), _CHUNK_ROWS):
            sl = slice(lo, lo + _CHUNK_ROWS)
            num = np.column_stack(
                [samples.t[sl], samples.q[sl], samples.qd[sl], samples.qdd[sl]]).tolist()
            # repr of a Python float is the shortest string that reads back to the same value
            fh.write("".join(
                ",".join(map(repr, row)) + f",{s},{p},{k}\n"
                for row, s, p, k in zip(
                    num, samples.segment[sl].tolist(), samples.phase[sl].tolist(),
                    kind_col[sl], strict=True)
            ))


def _meta(line: str, path: Path) -> dict[str, str]:
    if not line.startswith("#") or MAGIC not in line:
        raise TrajectoryError(f"{path}:1: expected the header comment '# {MAGIC}; ...'")
    out = {}
    for part in line[1:].split(";"):
        if "=" in part:
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def read_csv(path: Path) -> tuple[Samples, str]:
    text = path.read_text(encoding="utf-8").splitlines()
    if len(text) < 3:
        raise TrajectoryError(f"{path}: needs a header comment, a column header and data rows")
    meta = _meta(text[0], path)
    cols = [c.strip() for c in text[1].split(",")]
    missing = [c for c in COLUMNS if c not in cols]
    if missing:
        raise TrajectoryError(f"{path}:2: missing column(s) {', '.join(missing)}")
    idx = {c: cols.index(c) for c in COLUMNS}
    num_cols = [idx[c] for c in COLUMNS[:-3]]
    n = len(text) - 2
    num = np.empty((n, len(num_cols)))
    seg = np.empty(n, dtype=np.int64)
    ph = np.empty(n, dtype=np.int64)
    kinds: dict[int, str] = {}
    for r, line in enumerate(text[2:]):
        parts = line.split(",")
        try:
            if len(parts) != len(cols):
                raise ValueError(f"{len(parts)} fields, expected {len(cols)}")
            num[r] = [float(parts[i]) for i in num_cols]
            seg[r] = int(parts[idx["segment"]])
            ph[r] = int(parts[idx["phase"]])
        except ValueError as exc:
            raise TrajectoryError(f"{path}:{r + 3}: malformed row ({exc})") from None
        if ph[r] >= 0:
            kinds.setdefault(int(ph[r]), parts[idx["phase_kind"]])
    if not np.all(np.isfinite(num)):
        r = int(np.argwhere(~np.isfinite(num))[0, 0])
        raise TrajectoryError(f"{path}:{r + 3}: non-finite value")
    phase_kinds = tuple(kinds.get(i, "") for i in range(max(kinds) + 1)) if kinds else ()
    rate = float(meta["rate_hz"]) if meta.get("rate_hz") else None
    s = Samples(
        num[:, 0], num[:, 1:7], num[:, 7:13], num[:, 13:19], None, seg, ph, phase_kinds, rate
    )
    return s, meta.get("frame_id", "map")
