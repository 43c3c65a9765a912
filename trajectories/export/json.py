"""JSON: one object with metadata and the sample arrays (lists of rows)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from trajectories.dofs import DOF_NAMES, DOF_UNITS
from trajectories.errors import TrajectoryError
from trajectories.sample import Samples

FORMAT = "htetran-opt/trajectory"
VERSION = 1


def write_json(samples: Samples, path: Path, *, frame_id: str = "map") -> None:
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "frame_id": frame_id,
        "rate_hz": samples.rate_hz,
        "dofs": list(DOF_NAMES),
        "units": dict(zip(DOF_NAMES, DOF_UNITS, strict=True)) | {"t": "s"},
        "t": samples.t.tolist(),
        "q": samples.q.tolist(),
        "qd": samples.qd.tolist(),
        "qdd": samples.qdd.tolist(),
        "jerk": None if samples.jerk is None else samples.jerk.tolist(),
        "segment": samples.segment.tolist(),
        "phase": samples.phase.tolist(),
        "phase_kinds": list(samples.phase_kinds),
    }
    # json.dumps uses the C encoder; json.dump to a file would not
    path.write_text(json.dumps(doc, separators=(",", ":")), encoding="utf-8")


def read_json(path: Path) -> tuple[Samples, str]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise TrajectoryError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise TrajectoryError(f"{path}: field 'format' must be {FORMAT!r}")
    if doc.get("version") != VERSION:
        raise TrajectoryError(f"{path}: field 'version' must be {VERSION}")
    for f in ("t", "q", "qd", "qdd", "segment", "phase", "phase_kinds"):
        if f not in doc:
            raise TrajectoryError(f"{path}: field {f!r} is missing")

    def arr(f: str, dtype: type = float) -> np.ndarray:
        try:
            a = np.asarray(doc[f], dtype=dtype)
        except (TypeError, ValueError):
            raise TrajectoryError(f"{path}: field {f!r} must be numeric") from None
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise TrajectoryError(f"{path}: field {f!r} holds non-finite values")
        return a

    t = arr("t")
    n = t.shape[0] if t.ndim == 1 else -1
    fields = {}
    for f in ("q", "qd", "qdd"):
        a = arr(f)
        if a.shape != (n, 6):
            raise TrajectoryError(f"{path}: field {f!r} must have shape ({n}, 6), got {a.shape}")
        fields[f] = a
    jerk = None
    if doc.get("jerk") is not None:
        jerk = arr("jerk")
        if jerk.shape != (n, 6):
            raise TrajectoryError(f"{path}: field 'jerk' must have shape ({n}, 6)")
    seg, ph = arr("segment", np.int64), arr("phase", np.int64)
    for f, a in (("segment", seg), ("phase", ph)):
        if a.shape != (n,):
            raise TrajectoryError(f"{path}: field {f!r} must have length {n}")
    kinds = doc["phase_kinds"]
    if not isinstance(kinds, list) or not all(isinstance(k, str) for k in kinds):
        raise TrajectoryError(f"{path}: field 'phase_kinds' must be a list of strings")
    rate = doc.get("rate_hz")
    s = Samples(
        t,
        fields["q"],
        fields["qd"],
        fields["qdd"],
        jerk,
        seg,
        ph,
        tuple(kinds),
        None if rate is None else float(rate),
    )
    return s, str(doc.get("frame_id", "map"))
