"""Random workspaces and tilesets: training data for the RL policy and benchmark instances.

Every generator takes a ``numpy.random.Generator`` (or a seed) and is reproducible.
"""

from __future__ import annotations

import math

import numpy as np

from htetran_opt.maps.workspace import Workspace
from htetran_opt.tiling import tile_coverage
from htetran_opt.tiling.waypoints import Tiles, tiles_from_tiling

# blocked wedges of the four half cells (S, E, N, W), as in the text maps' L, J, F, 7
_HALVES = np.array([[1, 0, 0, 1], [1, 1, 0, 0], [0, 0, 1, 1], [0, 1, 1, 0]], dtype=bool)


def _rng(seed_or_rng) -> np.random.Generator:
    if isinstance(seed_or_rng, np.random.Generator):
        return seed_or_rng
    return np.random.default_rng(seed_or_rng)


def random_room(seed_or_rng, n_tiles: int, cell_size_m: float = 0.297, *,
                obstacle_share: float = 0.12, half_share: float = 0.06) -> Workspace:
    """A rectangular room of about ``n_tiles`` free cells with box obstacles and cut corners."""
    rng = _rng(seed_or_rng)
    cells = n_tiles / (1 - obstacle_share - half_share / 2)
    aspect = rng.uniform(0.6, 1.6)
    nx = max(3, round(math.sqrt(cells * aspect)))
    ny = max(3, math.ceil(cells / nx))
    blocked = np.zeros((ny, nx, 4), dtype=bool)
    target = obstacle_share * nx * ny
    while blocked[:, :, 0].sum() < target:
        w, h = rng.integers(1, 3, size=2)
        x, y = rng.integers(0, nx - w + 1), rng.integers(0, ny - h + 1)
        blocked[y:y + h, x:x + w] = True
    for _ in range(int(half_share * nx * ny)):
        x, y = rng.integers(0, nx), rng.integers(0, ny)
        if not blocked[y, x].any():
            blocked[y, x] = _HALVES[rng.integers(4)]
    return Workspace(~blocked, cell_size_m, (0.0, 0.0), "random_room")


def office_floor(seed_or_rng, n_tiles: int, cell_size_m: float = 0.297, *,
                 room_cells: tuple[int, int] = (8, 14), door_cells: int = 2,
                 furniture_share: float = 0.08) -> Workspace:
    """Rooms on a grid, one-cell walls with doors, furniture and diagonal corners."""
    rng = _rng(seed_or_rng)
    room = int(rng.integers(room_cells[0], room_cells[1] + 1))
    per_room = (room - 1) ** 2 * (1 - furniture_share)
    rooms = max(1, math.ceil(n_tiles / per_room))
    rx = max(1, round(math.sqrt(rooms * 1.5)))
    ry = math.ceil(rooms / rx)
    nx, ny = rx * room + 1, ry * room + 1
    blocked = np.zeros((ny, nx, 4), dtype=bool)
    blocked[::room, :] = True
    blocked[:, ::room] = True
    for i in range(rx):  # doors in the vertical walls between neighbouring rooms
        for j in range(ry):
            x0, y0 = i * room, j * room
            if i + 1 < rx:
                d = y0 + int(rng.integers(1, room - door_cells))
                blocked[d:d + door_cells, x0 + room] = False
            if j + 1 < ry:
                d = x0 + int(rng.integers(1, room - door_cells))
                blocked[y0 + room, d:d + door_cells] = False
    inner = ~blocked[:, :, 0]
    target = furniture_share * inner.sum()
    placed = 0
    while placed < target:
        w, h = rng.integers(1, 4, size=2)
        x, y = rng.integers(1, nx - w), rng.integers(1, ny - h)
        patch = blocked[y:y + h, x:x + w, 0]
        if not patch.any():
            blocked[y:y + h, x:x + w] = True
            placed += w * h
            if rng.random() < 0.5:  # a cut corner next to the furniture
                cx, cy = x + w, y
                if cx < nx and not blocked[cy, cx].any():
                    blocked[cy, cx] = _HALVES[rng.integers(4)]
    return Workspace(~blocked, cell_size_m, (0.0, 0.0), "office_floor")


def random_tileset(seed_or_rng, n_tiles: int, cell_size_m: float = 0.297) -> Tiles:
    """Exactly ``n_tiles`` tiles: a compact cluster of a coverage tiling of a random room."""
    rng = _rng(seed_or_rng)
    for _ in range(20):
        ws = random_room(rng, int(n_tiles * 1.4) + 4, cell_size_m)
        # hug=False: the greedy these instances (and the results recorded on them) were made by
        tiles = tiles_from_tiling(tile_coverage(ws, repair=False, hug=False))
        if len(tiles) >= n_tiles:
            break
    else:  # pragma: no cover - rooms are sized to hold more tiles than asked
        raise RuntimeError(f"could not generate a tileset of {n_tiles} tiles")
    start = int(rng.integers(len(tiles)))
    dist = np.linalg.norm(tiles.xy - tiles.xy[start], axis=1)
    keep = np.sort(np.argsort(dist, kind="stable")[:n_tiles])
    return tiles.take(keep)


def structured_atsp(n: int, seed: int):
    """A structured energy-like ATSP instance as ANCHORS.md measures solvers on: cells of a
    0.3 m grid with holes, cost = 4 * distance + an asymmetric 5 x 5 shape-change table
    + 0.5 * |heading change| (a :class:`solvers.Problem` named ``energy<n>``)."""
    from solvers import Problem

    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n / 0.75)))
    cells = np.array([(x, y) for x in range(side) for y in range(side)], dtype=float)
    keep = np.sort(rng.choice(len(cells), size=n, replace=False))  # holes = dropped cells
    xy = cells[keep] * 0.3
    shape = rng.integers(0, 5, n)
    heading = rng.integers(0, 4, n) * (np.pi / 2)
    table = np.round(rng.uniform(0.2, 2.0, (5, 5)), 3)
    np.fill_diagonal(table, 0.0)
    dist = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    dh = np.abs((heading[None, :] - heading[:, None] + np.pi) % (2 * np.pi) - np.pi)
    cost = 4.0 * dist + table[shape][:, shape] + 0.5 * dh
    feats = np.c_[xy, shape, heading]
    return Problem(cost, features=feats, name=f"energy{n}")
