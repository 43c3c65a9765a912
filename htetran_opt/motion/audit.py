"""An independent whole-body collision audit of timed trajectories.

This is the check the planner is judged by, so it shares nothing with the planner's sweep
tables: the trajectory is sampled so densely that no block vertex moves more than
``step_m`` between two consecutive samples (intervals are halved until they do), the four
block triangles of every sample are placed from the pose by their own forward kinematics
(complex numbers, the hinge rule of DESIGN §3), and each is intersected exactly with the
triangles of the blocked wedges of the map (and of the outside) around it: the penetration
depth of two triangles is the smallest overlap of their projections on the six edge normals
(separating-axis theorem; exact for convex polygons). A point of the swept body between two
samples lies within ``step_m`` of a sampled triangle, so the motion's penetration is at most
the sampled one plus ``step_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# S wedge of cell (0, 0): R, P, Q (cell units); wedge d is S turned d * 90 deg about (.5, .5)
_S = np.array([0.5 + 0.5j, 0.0 + 0.0j, 1.0 + 0.0j])
_TURN = np.array([1, 1j, -1, -1j])


def wedge_triangles(cx, cy, d, cell_m: float, origin) -> np.ndarray:
    """(m, 3, 2) world vertices of wedges (cx, cy, d)."""
    cx, cy, d = (np.asarray(v, dtype=np.int64) for v in (cx, cy, d))
    centre = 0.5 + 0.5j
    z = centre + (_S[None, :] - centre) * _TURN[d % 4][:, None] + (cx + 1j * cy)[:, None]
    z = z * cell_m + complex(origin[0], origin[1])
    return np.stack([z.real, z.imag], axis=-1)


def body_triangles(q: np.ndarray, cell_m: float) -> np.ndarray:
    """(k, 4, 3, 2) world vertices R, P, Q of B1..B4 for poses q (k, 6).

    A block at frame angle th with right-angle vertex r has P = r + a e^{i th}(-1/2 - i/2),
    Q = r + a e^{i th}(1/2 - i/2); B2's centroid is the pose point and its R lies a/3 ahead of
    the centroid (direction th + 90 deg); h1 joins B1.R-B2.R, h2 B2.P-B3.Q, h3 B3.P-B4.Q.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    a = cell_m
    psi = q[:, 2]
    th = np.stack([psi - q[:, 3], psi, psi + q[:, 4], psi + q[:, 4] + q[:, 5]], axis=1)
    e = np.exp(1j * th)  # (k, 4)
    p_off, q_off = a * (-0.5 - 0.5j), a * (0.5 - 0.5j)
    r2 = q[:, 0] + 1j * q[:, 1] + e[:, 1] * (1j * a / 3.0)
    p2 = r2 + e[:, 1] * p_off
    r1 = r2
    r3 = p2 - e[:, 2] * q_off
    p3 = r3 + e[:, 2] * p_off
    r4 = p3 - e[:, 3] * q_off
    r = np.stack([r1, r2, r3, r4], axis=1)  # (k, 4)
    z = np.stack([r, r + e * p_off, r + e * q_off], axis=2)  # (k, 4, 3)
    return np.stack([z.real, z.imag], axis=-1)


def triangle_depth(t1: np.ndarray, t2: np.ndarray) -> np.ndarray:
    """Penetration depth of triangle pairs (p, 3, 2) x (p, 3, 2); <= 0 when apart."""
    edges = np.concatenate([np.roll(t1, -1, axis=1) - t1, np.roll(t2, -1, axis=1) - t2], axis=1)
    n = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)  # (p, 6, 2)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
    p1 = np.einsum("pak,pvk->pav", n, t1)
    p2 = np.einsum("pak,pvk->pav", n, t2)
    over = np.minimum(p1.max(-1) - p2.min(-1), p2.max(-1) - p1.min(-1))
    return over.min(axis=1)


def dense_times(traj, step_m: float, cell_m: float, base_dt: float = 0.02) -> np.ndarray:
    """Sample times where no block vertex moves more than ``step_m`` between neighbours."""
    t = np.linspace(0.0, traj.duration, max(2, int(np.ceil(traj.duration / base_dt)) + 1))
    for _ in range(30):
        v = body_triangles(traj.evaluate(t).q, cell_m)
        move = np.linalg.norm(np.diff(v, axis=0), axis=-1).max(axis=(1, 2))
        bad = np.flatnonzero(move > step_m)
        if len(bad) == 0:
            return t
        k = np.ceil(move[bad] / step_m).astype(np.int64)
        extra = [t[i] + (t[i + 1] - t[i]) * np.arange(1, m) / m for i, m in zip(bad, k,
                                                                               strict=True)]
        t = np.unique(np.concatenate([t, *extra]))
    return t


@dataclass(frozen=True)
class SegmentAudit:
    segment: int
    depth_m: float  # deepest penetration over the segment's samples (<= 0: clear)
    block: int  # 0..3 of the deepest sample
    wedge: tuple[int, int, int]  # the blocked wedge (or outside wedge) it enters
    t_s: float


def audit_trajectory(traj, free: np.ndarray, cell_m: float, origin, *,
                     step_m: float = 2.5e-4, chunk: int = 200_000) -> list[SegmentAudit]:
    """Deepest penetration of the body into blocked wedges, per segment of ``traj``."""
    free = np.asarray(free, dtype=bool)
    ny, nx, _ = free.shape
    if not traj.segments:
        return []
    t = dense_times(traj, step_m, cell_m)
    s = traj.evaluate(t)
    tri = body_triangles(s.q, cell_m).reshape(-1, 3, 2)  # (k*4, 3, 2)
    seg = np.clip(np.repeat(np.asarray(s.segment), 4), 0, len(traj.segments) - 1)
    blk = np.tile(np.arange(4), len(t))
    tt = np.repeat(t, 4)
    loc = (tri - np.asarray(origin, dtype=float)) / cell_m
    c0 = np.floor(loc.min(axis=1)).astype(np.int64)  # (m, 2)
    c1 = np.floor(loc.max(axis=1)).astype(np.int64)
    n_seg = len(traj.segments)
    best = np.full(n_seg, -np.inf)
    where = [(0, (0, 0, 0), 0.0)] * n_seg
    for dx in range(3):
        for dy in range(3):
            cx, cy = c0[:, 0] + dx, c0[:, 1] + dy
            use = (cx <= c1[:, 0]) & (cy <= c1[:, 1])
            inside = (cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)
            for d in range(4):
                blocked = np.ones(len(cx), dtype=bool)
                blocked[inside] = ~free[cy[inside], cx[inside], d]
                idx = np.flatnonzero(use & blocked)
                for lo in range(0, len(idx), chunk):
                    part = idx[lo:lo + chunk]
                    w = wedge_triangles(cx[part], cy[part], np.full(len(part), d), cell_m,
                                        origin)
                    dep = triangle_depth(tri[part], w)
                    for k in np.flatnonzero(dep > 0):
                        i = part[k]
                        g = int(seg[i])
                        if dep[k] > best[g]:
                            best[g] = dep[k]
                            where[g] = (int(blk[i]), (int(cx[i]), int(cy[i]), d), float(tt[i]))
    return [SegmentAudit(g, float(best[g]) if np.isfinite(best[g]) else 0.0, *where[g])
            for g in range(n_seg)]


def audit_motion(motion, free: np.ndarray, cell_m: float, origin, *, step_m: float = 2.5e-4,
                 tol_m: float = 1e-3) -> dict:
    """Per move (region, from, to) the deepest penetration of any of its segments, and the
    moves deeper than ``tol_m`` (``colliding``); ``max_depth_m`` over the whole motion."""
    moves: dict[tuple[int, int, int], float] = {}
    for tour in motion.tours:
        res = audit_trajectory(tour.trajectory, free, cell_m, origin, step_m=step_m)
        for rec, a in zip(tour.records, res, strict=True):
            key = (tour.region, rec.src, rec.dst)
            moves[key] = max(moves.get(key, 0.0), a.depth_m)
    colliding = {k: v for k, v in moves.items() if v > tol_m - step_m}
    return {"moves": len(moves), "colliding": colliding,
            "max_depth_m": max(moves.values(), default=0.0), "depth": moves}
