"""plan.png: the map, the tiles coloured by morphology and numbered in visiting order, the path."""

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


def _triangles(ws, cx, cy, d):
    """(m, 3, 2) world vertices of wedges."""
    pts = np.array([[vertex((0, 0, int(k)), v) for v in "RPQ"] for k in range(4)])
    local = pts[np.asarray(d)] + np.stack([cx, cy], axis=-1)[:, None, :]
    return local * ws.cell_size_m + np.asarray(ws.origin)


def render_plan(plan, path: str | Path, *, title: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    ws, tiles = plan.workspace, plan.tiles
    ny, nx, _ = ws.free.shape
    size = max(4.0, min(14.0, 0.35 * max(nx, ny)))
    fig, ax = plt.subplots(figsize=(size * nx / max(nx, ny) + 1.5, size * ny / max(nx, ny) + 1))
    blocked = np.argwhere(~ws.free)
    if len(blocked):
        ax.add_collection(PolyCollection(
            _triangles(ws, blocked[:, 1], blocked[:, 0], blocked[:, 2]),
            facecolors="#333333", edgecolors="none"))
    if len(tiles):
        b = tiles.blocks.reshape(-1, 3)
        tri = _triangles(ws, b[:, 0], b[:, 1], b[:, 2]).reshape(len(tiles), 4, 3, 2)
        colours = [COLOURS[MORPHOLOGIES[m]] for m in tiles.morph]
        for i in range(len(tiles)):
            ax.add_collection(PolyCollection(tri[i], facecolors=colours[i], edgecolors=colours[i],
                                             linewidths=0.3, alpha=0.75))
    cx, cy, d = ws.wedge_of(plan.tiling.uncovered)
    if len(cx):
        ax.add_collection(PolyCollection(_triangles(ws, cx, cy, d), facecolors="none",
                                         edgecolors="red", hatch="xxx", linewidths=0.5))
    fontsize = max(4, min(9, int(300 / max(1, np.sqrt(len(tiles) + 1) * 6))))
    for tour in plan.tours:
        xy = tiles.xy[list(tour.order)]
        if plan.closed and len(xy) > 2:
            xy = np.vstack([xy, xy[:1]])
        ax.plot(xy[:, 0], xy[:, 1], "-", color="black", lw=0.8)
        if len(tiles) <= 400:
            for rank, i in enumerate(tour.order):
                ax.text(tiles.xy[i, 0], tiles.xy[i, 1], str(rank + 1), ha="center",
                        va="center", fontsize=fontsize, color="white",
                        bbox={"boxstyle": "circle,pad=0.15", "fc": "black", "lw": 0, "alpha": 0.6})
        ax.plot(*tiles.xy[tour.order[0]], marker="*", color="gold", ms=12, mec="black")
    x0, y0 = ws.origin
    ax.set_xlim(x0, x0 + nx * ws.cell_size_m)
    ax.set_ylim(y0, y0 + ny * ws.cell_size_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{ws.name}: {len(tiles)} tiles, {plan.solver}, "
                 f"cost {plan.cost['total']:.2f} ({plan.profile})", fontsize=9)
    ax.legend(handles=[Patch(color=c, label=m) for m, c in COLOURS.items()],
              loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
