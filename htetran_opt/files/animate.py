"""plan.gif: the robot's four blocks moving along the exported trajectory, over the plan.

Built from a plan document (plan.json as a dict) and its motion (the trajectory the exports
carry, :func:`htetran_opt.files.motion_doc.motion_from_doc`): the map and the tiles are drawn
once into a background image; every frame shows that image, the four block triangles at the
frame's instant (:func:`htetran_opt.motion.footprint.block_vertices`), the trail driven so far
and the clock. Region tours play one after another. Frames are spaced evenly in time, at most
``max_frames`` of them (a long mission is subsampled, the clock says where it is), written by
matplotlib's ``PillowWriter``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from htetran_opt.errors import HtetranError

#: Block colours B1..B4 (B2, the base block with the battery and lidar, darkest).
BLOCK_COLOURS = ("#f4a259", "#2a4d69", "#5b8e7d", "#bc4b51")


def _background(doc: dict, px_per_cell: float, dpi: float) -> tuple[np.ndarray, tuple]:
    """RGB image of the map and the tiles, and its extent (x0, x1, y0, y1) [m]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    from htetran_opt.files.render import COLOURS, tile_outlines, tint
    from htetran_opt.files.ros_scene import free_mask, tile_triangles
    from htetran_opt.motion.footprint import wedge_vertices

    cell = float(doc["cell_size_m"])
    origin = np.asarray(doc["origin"], dtype=float)
    nx, ny = (int(v) for v in doc["grid_cells"])
    extent = (origin[0], origin[0] + nx * cell, origin[1], origin[1] + ny * cell)
    w, h = nx * px_per_cell, ny * px_per_cell
    fig = plt.figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(extent[:2])
    ax.set_ylim(extent[2:])
    ax.axis("off")
    free = free_mask(doc)
    if free is not None:
        cy, cx, d = np.nonzero(~free)
        if len(cx):
            tri = wedge_vertices(np.column_stack([cx, cy, d]), cell, origin)
            ax.add_collection(PolyCollection(tri, facecolors="#3a3a3a", edgecolors="#3a3a3a",
                                             linewidths=0.3))
    tiles = doc["tiles"]
    if tiles:
        tri = tile_triangles(doc).reshape(-1, 3, 2)
        col = np.repeat(tint([COLOURS[t["morphology"]] for t in tiles], 0.35), 4, axis=0)
        ax.add_collection(PolyCollection(tri, facecolors=col, edgecolors=col, linewidths=0.4))
        edges, _ = tile_outlines(np.array([t["blocks"] for t in tiles]))
        ax.add_collection(LineCollection(edges * cell + origin, colors="#808080",
                                         linewidths=0.5))
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img, extent


def _writer(fps: float):
    """matplotlib's PillowWriter, fed by blitting: the figure is drawn once without the moving
    artists, and each frame restores that image and draws only them (``grab_blitted``); frames
    are kept as palette images on one shared palette (made from the first frame), since
    Pillow's GIF encoder otherwise builds a palette per frame. Together ~5x faster than a full
    redraw per frame."""
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class _Writer(PillowWriter):
        def grab_blitted(self, rgba: np.ndarray) -> None:
            h, w = rgba.shape[:2]
            im = Image.frombuffer("RGBA", (w, h), np.ascontiguousarray(rgba), "raw", "RGBA", 0,
                                  1).convert("RGB")
            if not self._frames:
                self._palette = im.quantize(colors=96, method=Image.Quantize.FASTOCTREE)
            self._frames.append(im.quantize(palette=self._palette, dither=Image.Dither.NONE))

    return _Writer(fps=fps)


def frame_times(durations: list[float], max_frames: int, fps: float) -> list[tuple[int, float]]:
    """(tour index, time in that tour) of each frame: real time at ``fps`` when the mission is
    short enough, else ``max_frames`` frames spread evenly over the whole mission."""
    total = float(sum(durations))
    n = int(min(max_frames, max(2, np.ceil(total * fps) + 1)))
    ts = np.linspace(0.0, total, n)
    starts = np.cumsum([0.0] + list(durations))
    out = []
    for t in ts:
        i = int(min(np.searchsorted(starts, t, side="right") - 1, len(durations) - 1))
        out.append((i, float(min(t - starts[i], durations[i]))))
    return out


def animate_plan(doc: dict, motion, path: str | Path, *, fps: float = 10.0,
                 max_frames: int = 200, dpi: float = 80.0, px_per_cell: float | None = None,
                 progress=None) -> int:
    """Write the animation of ``motion`` over the plan ``doc`` to ``path`` (a ``.gif``);
    returns the number of frames."""
    if not (fps > 0 and np.isfinite(fps)):
        raise HtetranError(f"animation fps must be > 0, got {fps!r}")
    if not (isinstance(max_frames, int) and max_frames >= 2):
        raise HtetranError(f"animation frames must be an integer >= 2, got {max_frames!r}")
    if Path(path).suffix.lower() != ".gif":
        raise HtetranError(f"{path}: the animation is written as a GIF (a .gif file name)")
    if not motion.tours:
        raise HtetranError("the plan has no tour to animate")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    from htetran_opt.motion.footprint import block_vertices

    cell = float(doc["cell_size_m"])
    nx, ny = (int(v) for v in doc["grid_cells"])
    if px_per_cell is None:  # about 640 px on the long side, at least 6 px per cell
        px_per_cell = max(6.0, min(40.0, 640.0 / max(nx, ny)))
    bg, extent = _background(doc, px_per_cell, dpi)
    frames = frame_times([t.trajectory.duration for t in motion.tours], max_frames, fps)
    # the state of every frame at once (vectorised per tour)
    states = np.zeros((len(frames), 6))
    for i in range(len(motion.tours)):
        idx = [k for k, (j, _) in enumerate(frames) if j == i]
        if idx:
            s = motion.tours[i].trajectory.evaluate([frames[k][1] for k in idx])
            states[idx] = s.q
    verts = block_vertices(states, cell)  # (frames, 4, 3, 2)
    # the trail: the path driven so far, finely sampled per tour
    trails = [t.trajectory.sample(max(2.0, 4.0)).q[:, :2] for t in motion.tours]
    trail_t = [t.trajectory.sample(max(2.0, 4.0)).t for t in motion.tours]

    h, w = bg.shape[:2]
    fig = plt.figure(figsize=(w / dpi, (h + 28) / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, h / (h + 28)))
    # pixel for pixel under the axes: a figure image is never resampled (imshow was 40 % of
    # the time per frame)
    fig.figimage(bg, xo=0, yo=0, origin="upper", zorder=-1)
    ax.patch.set_visible(False)
    ax.set_xlim(extent[:2])
    ax.set_ylim(extent[2:])
    ax.axis("off")
    (trail,) = ax.plot([], [], "-", color="black", lw=1.0, animated=True)
    body = PolyCollection(verts[0], facecolors=BLOCK_COLOURS, edgecolors="black",
                          linewidths=0.8, zorder=5, animated=True)
    ax.add_collection(body)
    clock = fig.text(0.01, 1 - 14 / (h + 28), "", fontsize=max(6.0, 11 * 72 / dpi),
                     va="center", animated=True)
    name = doc.get("map", "plan")

    def draw(k: int):
        i, t = frames[k]
        body.set_verts(verts[k])
        m = trail_t[i] <= t
        xy = np.vstack([trails[i][m], states[k, :2]])
        trail.set_data(xy[:, 0], xy[:, 1])
        tour = motion.tours[i]
        clock.set_text(f"{name}  region {tour.region}  t = {t:7.1f} / "
                       f"{tour.trajectory.duration:.1f} s")
        if progress is not None:
            progress(k, len(frames))
        return body, trail, clock

    writer = _writer(fps)
    try:
        with writer.saving(fig, str(path), dpi):
            canvas = fig.canvas
            canvas.draw()  # everything but the animated artists, once
            still = canvas.copy_from_bbox(fig.bbox)
            for k in range(len(frames)):
                canvas.restore_region(still)
                draw(k)
                ax.draw_artist(trail)
                ax.draw_artist(body)
                fig.draw_artist(clock)
                writer.grab_blitted(np.asarray(canvas.buffer_rgba()))
    finally:
        plt.close(fig)
    return len(frames)
