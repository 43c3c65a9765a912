"""What a run measures besides the solver's result: trajectory energy and time, the 2-D
distance driven, the tiling's identity and whether a wall-clock cap may have cut it, the plan
picture."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import numpy as np


def trajectory_metrics(plan, mode: str = "sequential",
                       speed: float = 1.0) -> dict[str, float] | None:
    """Energy [J], time [s] and the energy split of ``plan``'s trajectories, from
    :mod:`htetran_opt.motion` (``plan_motion(plan).totals()``); None when that module is
    not available (the columns are then left empty, never estimated)."""
    try:
        from htetran_opt.motion.assemble import plan_motion
    except ImportError:
        return None
    tot = plan_motion(plan, mode=mode, speed=speed).totals()
    return {
        "energy_J": tot.report.energy_J,
        "energy_translation_J": tot.report.translation_J,
        "energy_transformation_J": tot.report.transformation_J,
        "energy_orientation_J": tot.report.orientation_J,
        "time_s": tot.report.time_s,
        # energy without idle: what the plans differ by (idle is idle power x time)
        "motion_energy_J": tot.motion_energy_J,
        "idle_J": tot.report.idle_J,
    }


def tiling_hash(tiling) -> str:
    h = hashlib.sha1()
    for a in (tiling.workspace.free, tiling.morph, tiling.rot, tiling.offset, tiling.region,
              tiling.uncovered):
        arr = np.ascontiguousarray(a)
        h.update(str(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()[:16]


def path_length(plan) -> float:
    """2-D distance driven [m]: the routed move lengths (straight where not routed); a closed
    tour includes its return."""
    total = 0.0
    xy = plan.tiles.xy
    for tour in plan.tours:
        moves = getattr(tour, "moves", None)
        if moves:
            total += float(sum(m.length_m for m in moves))
            continue
        order = list(tour.order)
        if len(order) < 2:
            continue
        pts = xy[order + ([order[0]] if plan.closed and len(order) > 2 else [])]
        total += float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    return total


def _flag_in(stats) -> bool:
    if isinstance(stats, dict):
        return bool(stats.get("wall_capped")) or any(_flag_in(v) for v in stats.values())
    if isinstance(stats, (list, tuple)):
        return any(_flag_in(v) for v in stats)
    return False


def tiling_capped(tiling, wall_s: float, time_limit: float) -> bool:
    """Whether the tiling may have been cut by a wall-clock cap instead of CP-SAT's
    deterministic limit (then a rerun may tile differently): flagged in its stats, or it
    took longer than the CP-SAT cap of ``3 * time_limit + 10`` s."""
    return _flag_in(tiling.stats) or wall_s >= 0.98 * (3.0 * time_limit + 10.0)


def png_bytes(plan, dpi: int) -> bytes:
    """render_plan's figure at ``dpi`` (laid out for that dpi: labels stay legible)."""
    import tempfile

    from PIL import Image

    from htetran_opt.files.render import render_plan

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "plan.png"
        render_plan(plan, p, dpi=dpi)
        img = Image.open(p)
        img.load()
    img = img.convert("RGB").quantize(colors=128, method=Image.Quantize.FASTOCTREE)
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def uncovered_share(plan) -> float:
    free = plan.workspace.n_free
    return float(len(plan.tiling.uncovered) / free) if free else 0.0
