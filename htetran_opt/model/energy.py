"""The energy model of the paper (Eqs. 1–4) as a cost matrix over all pairs of tiles.

E(s -> g) = E_tranl + E_tranf + E_ori with
  E_tranl = Σ_b m_b ‖c_b^g − c_b^s‖,
  E_tranf = T[shape_s, shape_g]   (Σ_b m_b Σ |θ| l, from ``morphology.transformation_table``),
  E_ori   = K[shape_g] · |wrap(φ_g − φ_s)|  (K = Σ_b m_b l_b; the turn happens after the
            shape change, so in the destination shape).
Units: kg·m (the paper's "cost weight").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from htetran_opt.errors import HtetranError
from htetran_opt.model.morphology import orientation_levers, transformation_table
from htetran_opt.tiling.waypoints import Tiles

TERMS = ("translation", "transformation", "orientation")


@dataclass(frozen=True)
class CostBreakdown:
    """A tour's cost weight [kg·m] by term, and its total (plan.json ``cost``).

    ``total`` is kept as summed, not recomputed: the plan's total is the sum of the region
    totals. ``b["total"]`` reads like the plan.json object."""

    translation: float = 0.0
    transformation: float = 0.0
    orientation: float = 0.0
    total: float = 0.0

    @classmethod
    def of_terms(cls, translation: float, transformation: float,
                 orientation: float) -> CostBreakdown:
        return cls(float(translation), float(transformation), float(orientation),
                   float(translation + transformation + orientation))

    def __add__(self, other: CostBreakdown) -> CostBreakdown:
        return CostBreakdown(self.translation + other.translation,
                             self.transformation + other.transformation,
                             self.orientation + other.orientation, self.total + other.total)

    def __getitem__(self, term: str) -> float:
        if term not in (*TERMS, "total"):
            raise KeyError(term)
        return getattr(self, term)

    def to_dict(self) -> dict[str, float]:
        """``{translation, transformation, orientation, total}`` in that order."""
        return {t: getattr(self, t) for t in (*TERMS, "total")}


def wrap_angle(a):
    """Wrap into [-π, π)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class EnergyModel:
    masses: np.ndarray  # (4,)
    transformation: np.ndarray  # (5, 5)
    orientation: np.ndarray  # (5,)
    profile: str

    @classmethod
    def build(cls, robot, profile: str = "paper") -> EnergyModel:
        return cls(np.asarray(robot.blocks_kg, dtype=float), transformation_table(robot, profile),
                   orientation_levers(robot, profile), profile)

    def terms(self, tiles: Tiles, src, dst, factor=None) -> np.ndarray:
        """(3, m) translation, transformation and orientation energy of moves src[i] -> dst[i].

        ``factor`` (m,) scales the translation of each move: travel length / straight length
        for moves that detour around obstacles (see ``travel``).
        """
        src, dst = np.asarray(src), np.asarray(dst)
        d = np.linalg.norm(tiles.centroids[dst] - tiles.centroids[src], axis=-1)  # (m, 4)
        tranl = d @ self.masses
        if factor is not None:
            tranl = tranl * np.asarray(factor)
        tranf = self.transformation[tiles.morph[src], tiles.morph[dst]]
        ori = self.orientation[tiles.morph[dst]] * np.abs(
            wrap_angle(tiles.heading[dst] - tiles.heading[src]))
        out = np.stack([tranl, tranf, ori])
        out[:, src == dst] = 0.0
        return out

    def matrix(self, tiles: Tiles, *, factor: np.ndarray | None = None,
               chunk: int = 512) -> np.ndarray:
        """Dense (n, n) cost matrix, row = source, column = destination; zero diagonal.

        ``factor`` (n, n) scales the translation term (obstacle-aware travel lengths)."""
        n = len(tiles)
        out = np.empty((n, n))
        c = tiles.centroids
        for lo in range(0, n, chunk):
            hi = min(n, lo + chunk)
            acc = np.zeros((hi - lo, n))
            for b in range(4):
                diff = c[None, :, b, :] - c[lo:hi, None, b, :]
                acc += self.masses[b] * np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
            if factor is not None:
                acc *= factor[lo:hi]
            acc += self.transformation[tiles.morph[lo:hi, None], tiles.morph[None, :]]
            dphi = np.abs(wrap_angle(tiles.heading[None, :] - tiles.heading[lo:hi, None]))
            acc += self.orientation[tiles.morph][None, :] * dphi
            out[lo:hi] = acc
        np.fill_diagonal(out, 0.0)
        return out

    def breakdown(self, tiles: Tiles, order, closed: bool = True,
                  factor=None) -> CostBreakdown:
        """Per-term totals of a tour (closed) or path (open) through the tiles in ``order``.

        ``factor`` gives the translation scale of each move of the tour, in tour order."""
        order = np.asarray(order, dtype=np.int64)
        if len(order) == 0:
            return CostBreakdown()
        if len(np.unique(order)) != len(order) or order.min() < 0 or order.max() >= len(tiles):
            raise HtetranError("order must list distinct tile indices")
        src, dst = order[:-1], order[1:]
        if closed and len(order) > 1:
            src, dst = np.append(src, order[-1]), np.append(dst, order[0])
        sums = self.terms(tiles, src, dst, factor).sum(axis=1)
        return CostBreakdown(*(float(v) for v in sums), float(sums.sum()))
