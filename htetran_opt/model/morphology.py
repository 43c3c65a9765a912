"""Hinge angles of the five morphologies and the shape-change / turning cost tables.

Three profiles (DESIGN §4): ``paper`` reads Tables 1–2 of the paper and prices every entry
they print inconsistently (``paper_tables.RESOLVED``) from the hinge model; ``paper-as-printed``
reads the tables literally; ``kinematic`` derives the swing of every block from the hinge
model with B2 held still.
"""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.model import paper_tables
from htetran_opt.model.lattice import (
    BASE_BLOCK,
    BASE_BLOCKS,
    HINGE_PIVOTS,
    MORPHOLOGIES,
    SWUNG,
    VERTEX_NAMES,
    hinge_angles_deg,
    vertex,
    wedge_centroid,
)

#: Hinge angles of each morphology (degrees, in [0, 360)), from its rotation-0 placement.
HINGE_ANGLES_DEG = {m: hinge_angles_deg(BASE_BLOCKS[m]) for m in MORPHOLOGIES}


PROFILES = ("paper", "paper-as-printed", "kinematic")


def servo_angles_rad(robot) -> np.ndarray:
    """(5, 3) hinge angles of every morphology as servo values inside the robot's ranges."""
    out = np.zeros((len(MORPHOLOGIES), 3))
    for m, shape in enumerate(MORPHOLOGIES):
        for i, angle in enumerate(HINGE_ANGLES_DEG[shape]):
            lo, hi = robot.hinge_ranges_deg[i]
            value = next(angle + 360 * k for k in (-1, 0, 1) if lo <= angle + 360 * k <= hi)
            out[m, i] = math.radians(value)
    return out


def _block_vertices(shape: str, cell_m: float) -> np.ndarray:
    """(4, 3, 2) vertices R, P, Q of B1..B4 in metres for the rotation-0 placement."""
    return np.array(
        [[vertex(w, v) for v in "RPQ"] for w in BASE_BLOCKS[shape]], dtype=float
    ) * cell_m


def _turn(points: np.ndarray, pivot: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    d = points - pivot
    return pivot + np.stack([c * d[..., 0] - s * d[..., 1], s * d[..., 0] + c * d[..., 1]], -1)


def kinematic_swings(robot, src: str, dst: str) -> tuple[list, np.ndarray]:
    """Hinge turns h1, h2, h3 in that order, B2 still; returns the swings and final vertices.

    Each swing is (block index, |theta| rad, lever m): the block turns rigidly about the
    hinge point, so its centroid travels |theta| * lever.
    """
    servo = servo_angles_rad(robot)
    i_src, i_dst = MORPHOLOGIES.index(src), MORPHOLOGIES.index(dst)
    verts = _block_vertices(src, robot.cell_size_m)
    swings = []
    pivots = tuple((b, VERTEX_NAMES.index(v)) for b, v in HINGE_PIVOTS)
    for h in range(3):
        delta = servo[i_dst, h] - servo[i_src, h]
        if abs(delta) < 1e-12:
            continue
        pivot = verts[pivots[h]].copy()
        # a hinge angle turns block h+1 relative to block h: with B2 still, a hinge whose
        # swung blocks come before B2 (h1) turns them the opposite way.
        turn = -delta if h < BASE_BLOCK else delta
        for b in SWUNG[h]:
            lever = float(np.linalg.norm(verts[b].mean(axis=0) - pivot))
            swings.append((b, abs(delta), lever))
            verts[b] = _turn(verts[b], pivot, turn)
    return swings, verts


def transformation_table(robot, profile: str) -> np.ndarray:
    """(5, 5) shape-change cost Σ_b m_b Σ |θ|·l, rows source, columns destination."""
    _check_profile(profile)
    m = np.asarray(robot.blocks_kg)
    k = len(MORPHOLOGIES)
    table = np.zeros((k, k))
    for i, src in enumerate(MORPHOLOGIES):
        for j, dst in enumerate(MORPHOLOGIES):
            if profile == "kinematic" or (profile == "paper"
                                          and (src, dst) in paper_tables.RESOLVED):
                swings, _ = kinematic_swings(robot, src, dst)
                table[i, j] = sum(m[b] * theta * lever for b, theta, lever in swings)
            else:
                table[i, j] = _paper_entry(robot, src, dst, m)
    return table


def _paper_entry(robot, src: str, dst: str, m: np.ndarray) -> float:
    lengths = {"l1": robot.l1_m, "l2": robot.l2_m, 0: 0.0}
    thetas = paper_tables.THETA_PI[src][dst]
    levers = paper_tables.LENGTH[src][dst]
    total = 0.0
    for b in range(4):
        th = thetas[b] if isinstance(thetas[b], tuple) else (thetas[b],)
        ls = levers[b] if isinstance(levers[b], tuple) else (levers[b],)
        if len(ls) < len(th):  # a single printed length serves both rotations
            ls = ls * len(th)
        for t, lever in zip(th, ls, strict=False):
            total += m[b] * abs(t) * math.pi * lengths[lever]
    return total


def orientation_levers(robot, profile: str) -> np.ndarray:
    """(5,) Σ_b m_b l_b for each destination shape: multiply by |Δφ| for E_ori."""
    _check_profile(profile)
    m = np.asarray(robot.blocks_kg)
    if profile in ("paper", "paper-as-printed"):
        return np.full(len(MORPHOLOGIES), m.sum() * (robot.l1_m + robot.l2_m))
    out = np.zeros(len(MORPHOLOGIES))
    for s, shape in enumerate(MORPHOLOGIES):
        cents = np.array([wedge_centroid(w) for w in BASE_BLOCKS[shape]]) * robot.cell_size_m
        r = np.linalg.norm(cents - cents.mean(axis=0), axis=1)
        out[s] = float((m * r).sum())
    return out


def _check_profile(profile: str) -> None:
    if profile not in PROFILES:
        from htetran_opt.errors import HtetranError

        raise HtetranError(f"unknown energy profile {profile!r} (expected one of {PROFILES})")
