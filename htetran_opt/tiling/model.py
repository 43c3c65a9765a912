"""The tiling value object and the enumeration of robot placements inside a workspace."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.lattice import MORPHOLOGIES, placement_table


@dataclass(frozen=True)
class Candidates:
    """Every placement whose four blocks lie on free wedges.

    ``morph``, ``rot`` (k,), ``offset`` (k, 2), ``wedges`` (k, 4) wedge ids of B1..B4.
    """

    morph: np.ndarray
    rot: np.ndarray
    offset: np.ndarray
    wedges: np.ndarray

    def __len__(self) -> int:
        return len(self.morph)

    def subset(self, mask) -> Candidates:
        return Candidates(self.morph[mask], self.rot[mask], self.offset[mask], self.wedges[mask])


def candidates(ws: Workspace, allowed: np.ndarray | None = None,
               morphologies: tuple[str, ...] | None = None) -> Candidates:
    """All placements on free wedges (and on ``allowed`` wedges if given, shape (ny, nx, 4))."""
    mask = ws.free if allowed is None else (ws.free & allowed)
    ny, nx, _ = mask.shape
    table = placement_table()  # (20, 4, 3)
    keep = np.arange(len(table))
    if morphologies is not None:
        keep = np.array([4 * MORPHOLOGIES.index(m) + r for m in morphologies for r in range(4)])
    cys, cxs = np.nonzero(mask.any(axis=2))
    out_m, out_r, out_o, out_w = [], [], [], []
    for t in keep:
        rel = table[t]
        cx = cxs[:, None] + rel[None, :, 0]
        cy = cys[:, None] + rel[None, :, 1]
        d = np.broadcast_to(rel[None, :, 2], cx.shape)
        inb = ((cx >= 0) & (cx < nx) & (cy >= 0) & (cy < ny)).all(axis=1)
        cx, cy, d = cx[inb], cy[inb], d[inb]
        ok = mask[cy, cx, d].all(axis=1)
        cx, cy, d = cx[ok], cy[ok], d[ok]
        out_m.append(np.full(len(cx), t // 4))
        out_r.append(np.full(len(cx), t % 4))
        out_o.append(np.stack([cxs[inb][ok], cys[inb][ok]], axis=1))
        out_w.append((cy * nx + cx) * 4 + d)
    return Candidates(
        np.concatenate(out_m).astype(np.int64),
        np.concatenate(out_r).astype(np.int64),
        np.concatenate(out_o).reshape(-1, 2).astype(np.int64),
        np.concatenate(out_w).reshape(-1, 4).astype(np.int64),
    )


@dataclass(frozen=True)
class Tiling:
    """Tiles as placements plus the free wedges left uncovered.

    ``morph``/``rot`` (k,) ints, ``offset`` (k, 2) cells, ``wedges`` (k, 4) wedge ids of
    B1..B4, ``uncovered`` sorted wedge ids, ``region`` (k,) the free region of each tile.
    """

    workspace: Workspace
    morph: np.ndarray
    rot: np.ndarray
    offset: np.ndarray
    wedges: np.ndarray
    uncovered: np.ndarray
    region: np.ndarray
    method: str = ""
    stats: dict = field(default_factory=dict, compare=False)

    def __len__(self) -> int:
        return len(self.morph)

    @property
    def n_covered(self) -> int:
        return 4 * len(self.morph)

    @property
    def exact(self) -> bool:
        return len(self.uncovered) == 0

    def blocks(self) -> np.ndarray:
        """(k, 4, 3) wedges (cx, cy, d) of B1..B4."""
        cx, cy, d = self.workspace.wedge_of(self.wedges)
        return np.stack([cx, cy, d], axis=-1)


def from_choice(ws: Workspace, cand: Candidates, chosen: np.ndarray, method: str,
                stats: dict | None = None) -> Tiling:
    """Build a Tiling from selected candidate indices; uncovered = free minus covered."""
    chosen = np.asarray(chosen, dtype=np.int64)
    labels, _ = ws.regions()
    covered = np.zeros(ws.free.size, dtype=bool)
    covered[cand.wedges[chosen].ravel()] = True
    free_ids = np.flatnonzero(ws.free.ravel())
    uncovered = free_ids[~covered[free_ids]]
    region = labels.ravel()[cand.wedges[chosen][:, 1]] if len(chosen) else np.zeros(0, int)
    order = np.lexsort((cand.offset[chosen][:, 0], cand.offset[chosen][:, 1])) if len(
        chosen) else chosen
    chosen = chosen[order]
    return Tiling(
        ws, cand.morph[chosen], cand.rot[chosen], cand.offset[chosen], cand.wedges[chosen],
        uncovered, region[order] if len(region) else region, method, dict(stats or {}),
    )
