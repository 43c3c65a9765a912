"""plan.png: the map, the tiles coloured by morphology and outlined, the route as driven with
direction arrows, the stops numbered in visiting order.

- Obstacles dark grey; uncovered free wedges hatched red.
- Each tile filled in its shape's colour and outlined (its outer boundary, so neighbouring
  tiles of one shape stay apart).
- The route: with a motion (:class:`htetran_opt.motion.Motion`) the trajectory's own sampled
  x, y (what the robot drives, routed moves and blends included); without one the plan's moves,
  each the detour polyline the planner routed, else straight. One arrow per move, at its middle,
  points the way it is driven; a gold star marks each tour's start.
- Sizes are in points (so a higher ``dpi`` gives a finer picture), with floors in pixels for
  low dpi: a cell gets at least ``MIN_CELL_PX`` pixels and labels at least ``LABEL_PX`` pixels
  of height, so the numbers stay legible at any dpi; a map too large for that within
  ``MAX_SIDE_PX`` is drawn smaller without the numbers (the title says so).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from htetran_opt.model.lattice import MORPHOLOGIES, vertex

COLOURS = {
    "square": "#4e79a7",
    "triangle": "#f28e2b",
    "rectangle": "#59a14f",
    "curve": "#e15759",
    "parallelogram": "#b07aa1",
}
MIN_CELL_PX = 22.0
CELL_PT = 14.0
LABEL_PX = 9.0
MAX_SIDE_PX = 4000.0
_VERTS = np.array([[vertex((0, 0, int(k)), v) for v in "RPQ"] for k in range(4)])


def _triangles(ws, cx, cy, d):
    """(m, 3, 2) world vertices of wedges."""
    local = _VERTS[np.asarray(d)] + np.stack([cx, cy], axis=-1)[:, None, :]
    return local * ws.cell_size_m + np.asarray(ws.origin)


def tint(hex_colours, alpha: float = 0.7) -> np.ndarray:
    """(n, 4) opaque RGBA of colours laid at ``alpha`` over white."""
    from matplotlib.colors import to_rgb

    rgb = np.array([to_rgb(c) for c in np.atleast_1d(hex_colours)])
    return np.column_stack([alpha * rgb + (1 - alpha), np.ones(len(rgb))])


def tile_outlines(blocks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outer boundary edges of tiles given by their blocks (n, 4, 3) = (cx, cy, d): returns
    ((m, 2, 2) edge end points in cell units, (m,) tile index). An edge two blocks of one tile
    share is inside the tile and left out."""
    b = np.asarray(blocks, dtype=np.int64).reshape(-1, 4, 3)
    n = len(b)
    v = _VERTS[b[..., 2]] + b[..., None, :2]  # (n, 4, 3, 2) cell units
    edges = np.stack([v, np.roll(v, -1, axis=2)], axis=3).reshape(n, 12, 2, 2)
    key = np.round(edges * 2).astype(np.int64)  # vertices lie on the half-cell grid
    swap = (key[:, :, 0, 0] > key[:, :, 1, 0]) | (
        (key[:, :, 0, 0] == key[:, :, 1, 0]) & (key[:, :, 0, 1] > key[:, :, 1, 1]))
    a = np.where(swap[..., None], key[:, :, 1], key[:, :, 0])
    c = np.where(swap[..., None], key[:, :, 0], key[:, :, 1])
    tile = np.repeat(np.arange(n), 12)
    rows = np.column_stack([tile, a.reshape(-1, 2), c.reshape(-1, 2)])
    _, inv, counts = np.unique(rows, axis=0, return_inverse=True, return_counts=True)
    once = counts[inv.reshape(-1)] == 1
    return edges.reshape(-1, 2, 2)[once], tile[once]


def route_paths(plan, motion=None, rate_hz: float = 20.0) -> list[list[np.ndarray]]:
    """Per region tour, the (k, 2) polyline of each move as driven (see the module doc)."""
    tiles = plan.tiles
    out = []
    for i, tour in enumerate(plan.tours):
        stops = list(tour.order) + ([tour.order[0]] if plan.closed and len(tour.order) > 1
                                    else [])
        if motion is not None and i < len(motion.tours) and motion.tours[i].records:
            tm = motion.tours[i]
            s = tm.trajectory.sample(rate_hz)
            # one polyline per move: the samples of its segments, ends included
            ends = {}
            for rec, seg in zip(tm.records, tm.trajectory.segments, strict=True):
                key = (rec.src, rec.dst)
                t0, t1 = ends.get(key, (seg.t_start, seg.t_start + seg.duration))
                ends[key] = (min(t0, seg.t_start), max(t1, seg.t_start + seg.duration))
            polys = []
            for a, b in zip(stops[:-1], stops[1:], strict=True):
                t0, t1 = ends.get((a, b), (0.0, 0.0))
                # the samples strictly inside (t0, t1): s.t is sorted, so a slice, not a mask
                lo, hi = np.searchsorted(s.t, t0, "right"), np.searchsorted(s.t, t1, "left")
                polys.append(np.vstack([tiles.xy[a], s.q[lo:max(lo, hi), :2], tiles.xy[b]]))
            out.append(polys)
            continue
        paths = {(m.src, m.dst): m.path for m in getattr(tour, "moves", ()) or ()}
        polys = []
        for a, b in zip(stops[:-1], stops[1:], strict=True):
            p = paths.get((a, b))
            polys.append(np.asarray(p, dtype=float).reshape(-1, 2) if p is not None
                         else np.vstack([tiles.xy[a], tiles.xy[b]]))
        out.append(polys)
    return out


def _midpoint_arrow(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Position and unit direction at the middle (by length) of a polyline."""
    d = np.diff(poly, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    total = seg.sum()
    if total < 1e-9:
        return None
    cum = np.cumsum(seg)
    k = int(np.searchsorted(cum, total / 2))
    k = min(k, len(seg) - 1)
    while seg[k] < 1e-12:
        k -= 1
    before = cum[k] - seg[k]
    u = d[k] / seg[k]
    return poly[k] + u * (total / 2 - before), u


def _cost_total(cost) -> float:
    total = getattr(cost, "total", None)
    return float(total if total is not None else cost["total"])


def render_plan(plan, path: str | Path, *, title: str | None = None, motion=None,
                dpi: float = 120.0) -> None:
    """Write plan.png of ``plan`` (and its ``motion``, when given) at ``dpi``."""
    import matplotlib

    matplotlib.use("Agg")
    # a Figure on the Agg canvas, without pyplot: the same picture, pyplot's import saved
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    ws, tiles = plan.workspace, plan.tiles
    ny, nx, _ = ws.free.shape
    cell = ws.cell_size_m
    cell_pt = max(CELL_PT, 340.0 / max(nx, ny))  # small maps are not drawn tiny
    cell_px = max(MIN_CELL_PX, cell_pt * dpi / 72.0)
    labels = len(tiles) <= 2000
    if max(nx, ny) * cell_px > MAX_SIDE_PX:
        cell_px = MAX_SIDE_PX / max(nx, ny)
        labels = False

    def px(v: float) -> float:  # pixels -> points at this dpi
        return v * 72.0 / dpi

    w_in, h_in = nx * cell_px / dpi, ny * cell_px / dpi
    margin = max(1.0, 60.0 / dpi)  # inches around the axes for ticks, title and legend
    fig = Figure(figsize=(w_in + 2.2 * margin, h_in + margin), dpi=dpi)
    FigureCanvasAgg(fig)
    W, H = fig.get_size_inches()
    ax = fig.add_axes((0.7 * margin / W, 0.45 * margin / H, w_in / W, h_in / H))
    fs = max(6.0, px(LABEL_PX))
    tick = max(7.0, px(10.0))
    blocked = np.argwhere(~ws.free)
    if len(blocked):
        ax.add_collection(PolyCollection(
            _triangles(ws, blocked[:, 1], blocked[:, 0], blocked[:, 2]),
            facecolors="#3a3a3a", edgecolors="#3a3a3a", linewidths=0.3))
    if len(tiles):
        b = tiles.blocks.reshape(-1, 3)
        tri = _triangles(ws, b[:, 0], b[:, 1], b[:, 2])
        colours = np.repeat(tint(np.array([COLOURS[MORPHOLOGIES[m]] for m in tiles.morph])),
                            4, axis=0)
        # opaque tints edged in their own colour: no seams between a tile's blocks
        ax.add_collection(PolyCollection(tri, facecolors=colours, edgecolors=colours,
                                         linewidths=px(0.6)))
        edges, _ = tile_outlines(tiles.blocks)
        ax.add_collection(LineCollection(edges * cell + np.asarray(ws.origin), colors="#202020",
                                         linewidths=px(max(1.0, cell_px / 18))))
    cx, cy, d = ws.wedge_of(plan.tiling.uncovered)
    if len(cx):
        ax.add_collection(PolyCollection(_triangles(ws, cx, cy, d), facecolors="none",
                                         edgecolors="red", hatch="xxx", linewidths=0.5))
    lw = px(max(1.2, cell_px / 18))
    for tour, polys in zip(plan.tours, route_paths(plan, motion), strict=True):
        if polys:
            segs = [p for p in polys if len(p) > 1]
            ax.add_collection(LineCollection(segs, colors="black", linewidths=lw, zorder=3))
            arrows = [a for a in (_midpoint_arrow(p) for p in segs) if a is not None]
            if arrows:
                pos = np.array([a[0] for a in arrows])
                u = np.array([a[1] for a in arrows])
                ax.quiver(pos[:, 0], pos[:, 1], u[:, 0], u[:, 1], color="#c00000",
                          angles="xy", scale_units="xy", scale=1 / (0.3 * cell),
                          width=max(2.0, cell_px / 9) / (nx * cell_px), headwidth=3.5,
                          headlength=4, headaxislength=3.5, pivot="middle",
                          zorder=4, minlength=0)
        if labels:
            for rank, i in enumerate(tour.order):
                ax.text(tiles.xy[i, 0], tiles.xy[i, 1], str(rank + 1), ha="center",
                        va="center", fontsize=fs, color="white", zorder=5,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "black", "lw": 0,
                              "alpha": 0.65})
        ax.plot(*tiles.xy[tour.order[0]], marker="*", color="gold",
                ms=px(max(10.0, 0.55 * cell_px)), mec="black", zorder=6)
    x0, y0 = ws.origin
    ax.set_xlim(x0, x0 + nx * cell)
    ax.set_ylim(y0, y0 + ny * cell)
    if ws.yaw:  # drawn in the lattice frame: turn everything into the map frame
        _turn_to_map(ax, ws, nx * cell, ny * cell)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=tick)
    ax.set_xlabel("x [m]", fontsize=tick)
    ax.set_ylabel("y [m]", fontsize=tick)
    driven = "route as driven" if motion is not None else "route as planned"
    note = "" if labels or not len(tiles) else "; too many tiles to number"
    ax.set_title(title or f"{ws.name}: {len(tiles)} tiles, {plan.solver}, cost "
                 f"{_cost_total(plan.cost):.2f} ({plan.profile}); {driven}{note}",
                 fontsize=tick, loc="left")
    ax.legend(handles=[Patch(color=c, label=m) for m, c in COLOURS.items()],
              loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=tick, borderaxespad=0)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.08)


def _turn_to_map(ax, ws, width: float, height: float) -> None:
    """Turn every data-space artist by the lattice yaw about the origin, and frame the map."""
    from matplotlib.transforms import Affine2D

    x0, y0 = ws.origin
    turn = Affine2D().rotate_around(x0, y0, ws.yaw) + ax.transData
    from matplotlib.quiver import Quiver

    for art in [*ax.collections, *ax.lines, *ax.texts, *ax.patches]:
        if isinstance(art, Quiver):  # arrows: move their feet and turn their directions
            c, s = np.cos(ws.yaw), np.sin(ws.yaw)
            art.set_offsets(ws.to_map(art.get_offsets()))
            art.set_UVC(c * art.U - s * art.V, s * art.U + c * art.V)
        elif art.get_transform() == ax.transData:
            art.set_transform(turn)
        elif hasattr(art, "get_offset_transform") and art.get_offset_transform() == ax.transData:
            art.set_offset_transform(turn)
    corners = ws.to_map(np.array([[x0, y0], [x0 + width, y0], [x0, y0 + height],
                                  [x0 + width, y0 + height]]))
    ax.set_xlim(corners[:, 0].min(), corners[:, 0].max())
    ax.set_ylim(corners[:, 1].min(), corners[:, 1].max())
