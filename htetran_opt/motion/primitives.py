"""The configuration lattice's motion primitives and their swept wedge sets.

A *configuration* is ``c = 4 * morph + rot`` (20 of them); a *placement* is a configuration at a
cell offset (the tiling's placement table, :func:`htetran_opt.model.lattice.placement_table`).
A primitive takes a placement to another and is one sequential trajectory segment:

- ``drive``: translate by one cell in one of 8 directions (same configuration);
- ``swing``: one hinge turns, B2 still, to a neighbouring shape (square-triangle by h2,
  square-curve by h3, triangle-rectangle by h3, triangle-parallelogram by h1: the only shape
  pairs one hinge apart, so every shape change is a path of these);
- ``turn``: turn +-90 deg about the pose point (B2's centroid; the trajectory turns about it),
  then drive straight to a lattice placement of the turned configuration whose pose point is
  within ``LANDING_CELLS`` of it (the turned body is off the lattice).

Each primitive's swept wedges are computed once (:mod:`htetran_opt.motion.sweep`), relative to
its start offset: the lattice is invariant under whole-cell shifts, so the same set serves
every placement. *Spins* (turns about the pose point by +-90 or +-180 deg with no landing) are
tabled the same way for the direct moves that turn in place. The tables depend on the servo
angles only, not on the map: they are built once per machine and read from a disk cache after
that (:mod:`htetran_opt.motion.table_cache`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from functools import cache

import numpy as np

from htetran_opt.model import lattice as _model_lattice
from htetran_opt.model.lattice import MORPHOLOGIES, placement_table
from htetran_opt.motion import footprint as _footprint
from htetran_opt.motion import sweep as _sweep
from htetran_opt.motion import table_cache
from htetran_opt.motion.footprint import block_vertices
from htetran_opt.motion.sweep import (
    hull_wedges_many,
    part_hulls,
    placement_pose,
    placement_triangles,
)

#: Landing placements of a turn: pose point within this distance [cells] of the turn centre.
LANDING_CELLS = 0.8
DIRECTIONS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))
#: The modules the tables are computed by: their source is part of the cache key.
_TABLE_MODULES = (_model_lattice, _footprint, _sweep, sys.modules[__name__])


@dataclass(frozen=True, eq=False)
class Primitive:
    kind: str  # "drive" | "swing" | "turn"
    src: int  # configuration
    dst: int
    shift: tuple[int, int]  # offset change [cells]
    wedges: np.ndarray  # (k, 3) swept (dx, dy, d) relative to the start offset
    hinge: int = -1  # swing: which hinge (0..2)
    quarter: int = 0  # turn: +1 / -1
    landing: tuple[float, float] = (0.0, 0.0)  # turn: drive after the spin [cells]


@dataclass(frozen=True, eq=False)
class Spin:
    src: int
    quarters: int  # +-1, +-2
    wedges: np.ndarray


@dataclass(frozen=True, eq=False)
class Lattice:
    servo: np.ndarray  # (5, 3) hinge servo values [rad]
    primitives: tuple[Primitive, ...]
    spins: dict  # (config, quarters) -> Spin
    shape_path: dict  # (morph, morph) -> tuple of morphs from the first to the last
    reach: int  # largest |dx|, |dy| of any swept wedge

    def swing_to(self, config: int, morph: int) -> Primitive | None:
        for p in self.primitives:
            if p.kind == "swing" and p.src == config and p.dst // 4 == morph:
                return p
        return None


def _same_b2_config(config: int, morph: int) -> tuple[int, tuple[int, int]]:
    """The configuration of ``morph`` whose B2 lies on ``config``'s B2 (at offset 0)."""
    table = placement_table()
    b2 = table[config][1]
    for r in range(4):
        c = 4 * morph + r
        if table[c][1][2] == b2[2]:
            return c, (int(b2[0] - table[c][1][0]), int(b2[1] - table[c][1][1]))
    raise AssertionError("no rotation puts B2 on that wedge")


def _check_pose(q: np.ndarray, config: int, offset) -> None:
    got = block_vertices(q, 1.0)[0]
    want = placement_triangles(config, offset)
    if np.abs(got - want).max() > 1e-9:
        raise AssertionError(f"pose does not land on configuration {config} at {offset}")


def _neighbour_shapes(servo: np.ndarray) -> dict[int, list[tuple[int, int]]]:
    out: dict[int, list[tuple[int, int]]] = {m: [] for m in range(len(MORPHOLOGIES))}
    for a in range(len(MORPHOLOGIES)):
        for b in range(len(MORPHOLOGIES)):
            diff = np.flatnonzero(np.abs(servo[a] - servo[b]) > 1e-9)
            if len(diff) == 1:
                out[a].append((b, int(diff[0])))
    return out


def _shape_paths(nbrs) -> dict:
    paths = {}
    for a in nbrs:
        prev, frontier = {a: None}, [a]
        while frontier:
            nxt = []
            for u in frontier:
                for v, _ in nbrs[u]:
                    if v not in prev:
                        prev[v] = u
                        nxt.append(v)
            frontier = nxt
        for b in prev:
            path, u = [], b
            while u is not None:
                path.append(u)
                u = prev[u]
            paths[(a, b)] = tuple(path[::-1])
    return paths


#: Primitive kinds as stored in the table arrays (``spin``: a :class:`Spin`).
_KINDS = ("drive", "swing", "turn", "spin")


@cache
def _lattice(servo_key: tuple) -> Lattice:
    servo = np.array(servo_key, dtype=float).reshape(len(MORPHOLOGIES), 3)
    key = table_cache.table_key("lattice", {"servo": list(servo_key)}, _TABLE_MODULES)
    arrays = table_cache.load_or_build("lattice", key, lambda: build_tables(servo))
    return from_tables(servo, arrays)


def build_tables(servo: np.ndarray) -> dict[str, np.ndarray]:
    """Every primitive and spin of the servo angles and its swept wedges, as arrays (what
    :func:`from_tables` reads and the disk cache stores)."""
    nbrs = _neighbour_shapes(servo)
    specs, sweeps = [], []  # each primitive or spin, and the hulls of its sweep
    for c in range(4 * len(MORPHOLOGIES)):
        m = c // 4
        q = placement_pose(c, (0, 0), servo)
        for dx, dy in DIRECTIONS:
            q1 = q.copy()
            q1[:2] += (dx, dy)
            specs.append(("drive", c, c, (dx, dy), {}))
            sweeps.append(part_hulls(q, q1))
        for m2, h in nbrs[m]:
            c2, off = _same_b2_config(c, m2)
            q1 = q.copy()
            q1[3:] = servo[m2]
            _check_pose(q1, c2, off)
            specs.append(("swing", c, c2, off, {"hinge": h}))
            sweeps.append(part_hulls(q, q1))
        for k in (1, -1):
            qs = q.copy()
            qs[2] += k * math.pi / 2
            c2 = 4 * m + (c % 4 + k) % 4
            for ox in range(-2, 3):
                for oy in range(-2, 3):
                    ql = placement_pose(c2, (ox, oy), servo)
                    if np.hypot(*(ql[:2] - q[:2])) > LANDING_CELLS:
                        continue
                    ql[2] = qs[2]
                    q_mid = qs.copy()
                    q_mid[:2] = ql[:2]
                    _check_pose(q_mid, c2, (ox, oy))
                    specs.append(("turn", c, c2, (ox, oy),
                                  {"quarter": k, "landing": tuple(ql[:2] - q[:2])}))
                    sweeps.append(np.concatenate([part_hulls(q, qs), part_hulls(qs, ql)]))
        for k in (1, -1, 2, -2):
            qa, hulls = q.copy(), []
            for _ in range(abs(k)):
                qb = qa.copy()
                qb[2] += math.copysign(math.pi / 2, k)
                hulls.append(part_hulls(qa, qb))
                qa = qb
            specs.append(("spin", c, c, (k, 0), {}))
            sweeps.append(np.concatenate(hulls))
    # every sweep's wedges in one vectorised pass
    owner = np.repeat(np.arange(len(sweeps)), [len(h) for h in sweeps])
    wedges = hull_wedges_many(np.concatenate(sweeps), owner, len(sweeps))
    return {
        "kind": np.array([_KINDS.index(s[0]) for s in specs], dtype=np.int64),
        "src": np.array([s[1] for s in specs], dtype=np.int64),
        "dst": np.array([s[2] for s in specs], dtype=np.int64),
        "arg": np.array([s[3] for s in specs], dtype=np.int64).reshape(-1, 2),
        "hinge": np.array([s[4].get("hinge", -1) for s in specs], dtype=np.int64),
        "quarter": np.array([s[4].get("quarter", 0) for s in specs], dtype=np.int64),
        "landing": np.array([s[4].get("landing", (0.0, 0.0)) for s in specs],
                            dtype=float).reshape(-1, 2),
        "n_wedges": np.array([len(w) for w in wedges], dtype=np.int64),
        "wedges": np.concatenate(wedges).reshape(-1, 3).astype(np.int64),
    }


def from_tables(servo: np.ndarray, t: dict[str, np.ndarray]) -> Lattice:
    """The :class:`Lattice` of the arrays :func:`build_tables` returns."""
    bounds = np.r_[0, np.cumsum(t["n_wedges"])]
    prims, spins = [], {}
    for i, (kind, c, c2) in enumerate(zip(t["kind"].tolist(), t["src"].tolist(),
                                          t["dst"].tolist(), strict=True)):
        w = t["wedges"][bounds[i]:bounds[i + 1]]
        a = tuple(int(v) for v in t["arg"][i])
        if _KINDS[kind] == "spin":
            spins[(c, a[0])] = Spin(c, a[0], w)
            continue
        extra = {}
        if _KINDS[kind] == "swing":
            extra["hinge"] = int(t["hinge"][i])
        elif _KINDS[kind] == "turn":
            extra["quarter"] = int(t["quarter"][i])
            extra["landing"] = tuple(float(v) for v in t["landing"][i])
        prims.append(Primitive(_KINDS[kind], c, c2, a, w, **extra))
    reach = max(int(np.abs(p.wedges[:, :2]).max()) for p in prims)
    reach = max(reach, max(int(np.abs(s.wedges[:, :2]).max()) for s in spins.values()))
    return Lattice(servo, tuple(prims), spins, _shape_paths(_neighbour_shapes(servo)), reach)


def lattice(servo: np.ndarray) -> Lattice:
    """The primitives for a robot's servo angles (:func:`servo_angles_rad`), cached."""
    return _lattice(tuple(np.round(np.asarray(servo, dtype=float).ravel(), 12).tolist()))
