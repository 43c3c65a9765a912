"""Tiles in world coordinates: the 4-D waypoint W = (x, y, shape, heading) of every tile."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from htetran_opt.model.lattice import CENTROID_OFFSETS
from htetran_opt.tiling import Tiling


@dataclass(frozen=True)
class Tiles:
    """Per tile: ``morph`` (n,), ``rot`` (n,), ``blocks`` (n, 4, 3) wedges of B1..B4,
    ``centroids`` (n, 4, 2) block centroids in world metres, ``xy`` (n, 2) the waypoint
    (centroid of B2), ``heading`` (n,) rad (direction of B2, S = 0)."""

    morph: np.ndarray
    rot: np.ndarray
    blocks: np.ndarray
    centroids: np.ndarray
    xy: np.ndarray
    heading: np.ndarray

    def __len__(self) -> int:
        return len(self.morph)

    def features(self) -> np.ndarray:
        """(n, 4) node features for the solvers: x, y, shape index, heading."""
        return np.column_stack([self.xy, self.morph.astype(float), self.heading])

    def take(self, index) -> Tiles:
        index = np.asarray(index)
        return Tiles(self.morph[index], self.rot[index], self.blocks[index],
                     self.centroids[index], self.xy[index], self.heading[index])


def tiles_from_tiling(tiling: Tiling) -> Tiles:
    ws = tiling.workspace
    blocks = tiling.blocks()
    local = blocks[..., :2] + CENTROID_OFFSETS[blocks[..., 2]]
    centroids = local * ws.cell_size_m + np.asarray(ws.origin, dtype=float)
    return Tiles(
        morph=np.asarray(tiling.morph, dtype=np.int64),
        rot=np.asarray(tiling.rot, dtype=np.int64),
        blocks=blocks,
        centroids=centroids,
        xy=centroids[:, 1, :].copy(),
        heading=(np.pi / 2) * blocks[:, 1, 2].astype(float),
    )
