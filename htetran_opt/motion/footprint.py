"""Where the robot's body is: block triangles of a pose, wedge triangles, the blend footprint check.

The pose fixes every block: B2 moves rigidly with (x, y, psi), B1 hangs off B2.R at angle
psi - h1, B3 off B2.P at psi + h2, B4 off B3.P at psi + h2 + h3 (the hinge rule of DESIGN §3);
:func:`block_vertices` places the four triangles for any pose, and reproduces the tiles'
blocks exactly at the waypoints.

Blended segments move every DoF at once; one is accepted only if its swept footprint stays in
free space (:class:`Footprint`): the realised blended motion is sampled so densely that no
point of a block strays more than ``tol / 4`` from the chord between two samples (a bound from
the kinematic limits), and the convex hull of each block's triangles at consecutive samples
must not overlap a blocked wedge (or the outside of the map) by more than ``tol - stray``
(separating-axis test). The hull plus the stray bound contains everything the block sweeps
between the two samples, so the check is sound up to the contact tolerance ``tol`` (1 mm by
default: tiles sit flush against walls, so exact contact must count as free).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import trajectories as tj
from htetran_opt.errors import HtetranError
from htetran_opt.model.lattice import BASE_BLOCK, HINGE_RULE, VERTEX_NAMES, vertex

#: Contact tolerance of the blend check [m]: overlaps up to this depth count as touching.
CONTACT_TOL_M = 1e-3

# Block frame offsets from the R vertex in cell units (an S wedge: R at the top).
_VERT_OFF = {"R": np.zeros(2), "P": np.array([-0.5, -0.5]), "Q": np.array([0.5, -0.5])}
_C_OFF = np.array([0.0, -1.0 / 3.0])
#: (4, 3, 2) vertices R, P, Q of the wedges d = 0..3 of cell (0, 0), cell units.
_WEDGE_VERTS = np.array([[vertex((0, 0, d), n) for n in "RPQ"] for d in range(4)], dtype=float)


def _rot(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate the fixed 2-vector ``v`` by every angle in ``theta`` -> (..., 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=-1)


def block_vertices(q: np.ndarray, cell_m: float) -> np.ndarray:
    """(k, 4, 3, 2) world vertices R, P, Q of B1..B4 for poses ``q`` (k, 6) [m, rad].

    B2 sits on the pose (its centroid at x, y, its frame turned by psi); every other block
    hangs off its neighbour towards B2 at the vertices the hinge rule
    (:data:`htetran_opt.model.lattice.HINGE_RULE`) joins, its frame turned by the hinge angle
    (hinge h turns block h+1's frame relative to block h's).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    c, psi = q[:, :2], q[:, 2]
    angles = [None] * 4
    angles[BASE_BLOCK] = psi
    for h in range(BASE_BLOCK - 1, -1, -1):  # blocks before B2, outwards
        angles[h] = angles[h + 1] - q[:, 3 + h]
    for h in range(BASE_BLOCK, 3):  # blocks after B2, outwards
        angles[h + 1] = angles[h] + q[:, 3 + h]
    out = np.empty((len(q), 4, 3, 2))

    def offset(b: int, name: str) -> np.ndarray:
        return _rot(angles[b], _VERT_OFF[name] * cell_m)

    def place(b: int, r: np.ndarray) -> None:
        for i, name in enumerate(VERTEX_NAMES):
            out[:, b, i] = r + offset(b, name)

    place(BASE_BLOCK, c - _rot(psi, _C_OFF * cell_m))  # B2: its centroid is the pose point
    hinges = list(range(BASE_BLOCK - 1, -1, -1)) + list(range(BASE_BLOCK, 3))
    for h in hinges:  # near block (towards B2) already placed; the far one hangs off it
        near, far = (h + 1, h) if h < BASE_BLOCK else (h, h + 1)
        v_near, v_far = HINGE_RULE[h][::-1] if h < BASE_BLOCK else HINGE_RULE[h]
        joint = out[:, near, VERTEX_NAMES.index(v_near)]
        place(far, joint - offset(far, v_far))
    return out


def wedge_vertices(blocks: np.ndarray, cell_m: float, origin) -> np.ndarray:
    """(..., 3, 2) world vertices R, P, Q of lattice wedges ``blocks`` (..., 3) = (cx, cy, d)."""
    b = np.asarray(blocks, dtype=np.int64)
    v = b[..., None, :2] + _WEDGE_VERTS[b[..., 2]]
    return v * cell_m + np.asarray(origin, dtype=float)


def max_point_acceleration(limits: tj.Limits, cell_m: float, margin: float = 1.05,
                           moving=None) -> float:
    """Upper bound [m/s^2] of any block point's acceleration under ``limits``.

    A point of B4 is c + rot(psi) u2 + rot(psi + h2) u3 + rot(psi + h2 + h3) u4 (|u2| <= the
    B2 centroid-vertex distance, |u3|, |u4| <= the hypotenuse); each rotating term adds at most
    |u| (|theta''| + theta'^2). B4 or B1 is the worst block; ``margin`` covers solver round-off.
    ``moving`` (6 bools) leaves out the DoFs that stay still.
    """
    dl = limits.dof_limits() * margin
    if moving is not None:
        dl = dl * np.asarray(moving, dtype=float)[:, None]
    v, a = dl[:, 0], dl[:, 1]
    lin = a[0]
    r2 = math.hypot(0.5, 1.0 / 6.0) * cell_m
    terms = ((r2, v[2], a[2]), (cell_m, v[2] + v[4], a[2] + a[4]),
             (cell_m, v[2] + v[4] + v[5], a[2] + a[4] + a[5]))
    b4 = lin + sum(r * (acc + w * w) for r, w, acc in terms)
    b1 = lin + cell_m / 3 * (a[2] + v[2] ** 2) + cell_m / math.sqrt(2) * (
        a[2] + a[3] + (v[2] + v[3]) ** 2)
    return float(max(b1, b4))



@dataclass(frozen=True)
class Hit:
    """Where a swept footprint leaves free space."""

    t_s: float  # time into the segment of the deepest offending sample interval
    block: int  # 0..3 for B1..B4
    wedge: tuple[int, int, int]  # the blocked (or outside) wedge it overlaps
    depth_m: float

    def describe(self) -> str:
        cx, cy, d = self.wedge
        return (f"swept footprint leaves free space: B{self.block + 1} overlaps blocked wedge "
                f"({cx}, {cy}, {'SENW'[d]}) by up to {1000 * self.depth_m:.1f} mm "
                f"(t = {self.t_s:.2f} s into the segment)")


@dataclass(frozen=True, eq=False)
class Footprint:
    """Blocked wedges of a workspace (the outside counts as blocked) for the blend check."""

    free: np.ndarray  # (ny, nx, 4) bool, [cy, cx, d]
    cell_size_m: float
    origin: tuple[float, float]
    tol_m: float = CONTACT_TOL_M

    @classmethod
    def from_workspace(cls, ws, tol_m: float = CONTACT_TOL_M) -> Footprint:
        return cls(np.asarray(ws.free, dtype=bool), float(ws.cell_size_m),
                   (float(ws.origin[0]), float(ws.origin[1])), tol_m)

    def obstacles(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Blocked wedges (m, 3) and their vertices (m, 3, 2) in cells touching box lo..hi."""
        a = self.cell_size_m
        o = np.asarray(self.origin)
        c0 = np.floor((lo - o) / a).astype(int) - 1
        c1 = np.floor((hi - o) / a).astype(int) + 1
        cx, cy = np.meshgrid(np.arange(c0[0], c1[0] + 1), np.arange(c0[1], c1[1] + 1))
        cx, cy = cx.ravel(), cy.ravel()
        ny, nx, _ = self.free.shape
        inside = (cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)
        blocked = np.ones((len(cx), 4), dtype=bool)
        blocked[inside] = ~self.free[cy[inside], cx[inside]]
        ci, d = np.nonzero(blocked)
        wedges = np.stack([cx[ci], cy[ci], d], axis=1)
        if len(wedges) == 0:
            return wedges, np.zeros((0, 3, 2))
        return wedges, wedge_vertices(wedges, a, self.origin)

    def check(self, verts: np.ndarray, t: np.ndarray, stray_m: float) -> Hit | None:
        """First place where the motion through sampled block vertices ``verts`` (k, 4, 3, 2)
        at times ``t`` (k,) overlaps a blocked wedge by more than ``tol - stray_m``."""
        thr = self.tol_m - stray_m
        if thr <= 0:
            raise HtetranError(f"blend check: sample stray {stray_m} m exceeds the tolerance")
        pts = verts.reshape(len(verts), 4, 3, 2)
        lo = pts.reshape(-1, 2).min(axis=0) - self.tol_m
        hi = pts.reshape(-1, 2).max(axis=0) + self.tol_m
        wedges, obs = self.obstacles(lo, hi)
        if len(obs) == 0:
            return None
        if len(pts) == 1:
            hull = np.concatenate([pts, pts], axis=2)  # (1, 4, 6, 2)
        else:
            hull = np.concatenate([pts[:-1], pts[1:]], axis=2)  # (k-1, 4, 6, 2)
        hmin, hmax = hull.min(axis=2), hull.max(axis=2)  # (k-1, 4, 2)
        omin, omax = obs.min(axis=1), obs.max(axis=1)  # (m, 2)
        # x and y are separating axes too: a box overlap <= thr already rules a pair out.
        # First per block over the whole motion, then per sample interval.
        bmin, bmax = hmin.min(axis=0), hmax.max(axis=0)  # (4, 2)
        ki, bi, oi = [], [], []
        for b in range(4):
            cand = np.flatnonzero(((bmax[b] - omin > thr) & (omax - bmin[b] > thr)).all(axis=1))
            if len(cand) == 0:
                continue
            near = ((hmax[:, b, None, :] - omin[None, cand] > thr)
                    & (omax[None, cand] - hmin[:, b, None, :] > thr)).all(axis=-1)
            k, o = np.nonzero(near)
            ki.append(k)
            bi.append(np.full(len(k), b))
            oi.append(cand[o])
        if not ki or sum(len(k) for k in ki) == 0:
            return None
        ki, bi, oi = np.concatenate(ki), np.concatenate(bi), np.concatenate(oi)
        depth = _sat_depth(hull[ki, bi], obs[oi])
        bad = np.flatnonzero(depth > thr)
        if len(bad) == 0:
            return None
        first = bad[np.argmax(depth[bad])]  # report the deepest overlap
        return Hit(float(t[ki[first]] - t[0]), int(bi[first]),
                   tuple(int(v) for v in wedges[oi[first]]), float(depth[first]))


_PAIRS = np.array([(i, j) for i in range(6) for j in range(i + 1, 6)])


def _sat_depth(hull: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Penetration depth of conv(hull points) (p, 6, 2) and triangles (p, 3, 2); <= 0 apart.

    Axes: the normals of every pair of hull points (a superset of the hull's edge normals) and
    of the triangle's edges. For convex polygons the smallest projection overlap over the edge
    normals is the penetration depth, and no other axis can give less.
    """
    e1 = hull[:, _PAIRS[:, 1]] - hull[:, _PAIRS[:, 0]]
    e2 = tri[:, [1, 2, 0]] - tri
    e = np.concatenate([e1, e2], axis=1)  # (p, 18, 2)
    n = np.stack([-e[..., 1], e[..., 0]], axis=-1)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.where(norm > 1e-12, n / np.maximum(norm, 1e-300), np.array([1.0, 0.0]))
    ph = n[:, :, None, 0] * hull[:, None, :, 0] + n[:, :, None, 1] * hull[:, None, :, 1]
    pt = n[:, :, None, 0] * tri[:, None, :, 0] + n[:, :, None, 1] * tri[:, None, :, 1]
    overlap = np.minimum(ph.max(-1) - pt.min(-1), pt.max(-1) - ph.min(-1))
    return overlap.min(axis=1)


def blend_hits(traj: tj.Trajectory, footprint: Footprint, cell_m: float,
               segments=None) -> dict[int, Hit]:
    """Check the blended segments of ``traj`` (or those listed); returns the ones that hit."""
    hits = {}
    for seg in traj.segments:
        if seg.mode != "blended" or (segments is not None and seg.index not in segments):
            continue
        moving = np.abs(seg.q_goal - seg.q_start) > 1e-12
        a_max = max(max_point_acceleration(traj.limits, cell_m, moving=moving), 1e-9)
        # chord stray <= dt^2 / 8 * a_max; keep it at a quarter of the tolerance
        dt = min(0.05, math.sqrt(2.0 * footprint.tol_m / a_max))
        stray = dt * dt / 8.0 * a_max
        k = max(1, math.ceil(seg.duration / dt))
        t = seg.t_start + np.linspace(0.0, seg.duration, k + 1)
        q = traj.evaluate(t).q
        hit = footprint.check(block_vertices(q, cell_m), t, stray)
        if hit is not None:
            hits[seg.index] = hit
    return hits
