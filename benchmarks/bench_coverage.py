"""Coverage of real rooms: lattice placement, turned maps, the tiler against its upper bound.

Generated offices (``htetran_opt.maps.floorplans``: 9 x 6 m, 5 cm pixels, origin [-1, -2],
walls at random off-lattice positions, rooms, doors, a pillar), straight and turned by 17°
in their image, written as ROS maps and read back. Per map:

- ``origin``: the lattice on the map's origin (what the toolkit did before the placement
  search) and ``auto`` (the default): the share of the free floor (free pixels) the tiling
  covers, of the free wedges, and what the lattice allows (free-wedge area / free floor);
- the extra read time of ``auto`` over ``origin`` (the placement search);
- the tiler (``auto``: per region CP-SAT exact or greedy + CP-SAT window repair) against the
  LP upper bound (``htetran_opt.tiling.bound``): gap = (bound - covered) / bound.

Then the placement search alone on 1,500 x 1,500-pixel floors (a block of offices), straight
and turned. Prints one Markdown table per part.

    python benchmarks/bench_coverage.py [--seeds 4] [--big]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from htetran_opt.maps.floorplans import UNKNOWN, office_image, write_ros_map
from htetran_opt.maps.pixel_wedges import FloorImage
from htetran_opt.maps.placement import search
from htetran_opt.maps.ros import free_pixels, read_ros_map
from htetran_opt.model.robot import load_robot
from htetran_opt.tiling import tile
from htetran_opt.tiling.bound import coverage_bound


def _timed(f, *a, **k):
    t0 = time.perf_counter()
    out = f(*a, **k)
    return out, time.perf_counter() - t0


def office_rows(seeds, cell, folder: Path):
    rows = []
    for rot in (0.0, 17.0):
        for seed in seeds:
            path = write_ros_map(folder, f"office{seed}_{rot:g}",
                                 office_image(seed, rotate_deg=rot), 0.05, (-1.0, -2.0, 0.0))
            ws0, t_origin = _timed(read_ros_map, path, cell, "origin")
            ws, t_auto = _timed(read_ros_map, path, cell, "auto")
            floor = ws.free_floor_m2
            wedge = cell * cell / 4
            til0 = tile(ws0)
            til, t_tile = _timed(tile, ws)
            bound = coverage_bound(ws)
            row = {
                "map": f"office s{seed}" + (f" turned {rot:g}°" if rot else ""),
                "floor_m2": floor,
                "origin_lattice": ws0.n_free * wedge / floor,
                "origin_covered": til0.n_covered * wedge / floor,
                "auto_lattice": ws.n_free * wedge / floor,
                "auto_covered": til.n_covered * wedge / floor,
                "auto_wedges": til.n_covered / ws.n_free,
                "yaw_deg": math.degrees(ws.yaw),
                "search_s": t_auto - t_origin,
                "tile_s": t_tile,
                "covered": til.n_covered,
                "bound": bound.bound_wedges,
                "gap": bound.gap(til.n_covered),
            }
            rows.append(row)
            print(f"  {row['map']}: {100 * row['auto_covered']:.1f} % of the floor, "
                  f"gap {100 * row['gap']:.2f} %", flush=True)
    return rows


def big_floor(rotate_deg: float) -> np.ndarray:
    """1,500 x 1,500 pixels: 8 x 12 generated offices (72 x 72 m), turned in the image."""
    rows = [np.hstack([office_image(10 + 8 * r + c) for c in range(8)]) for r in range(12)]
    img = np.full((1500, 1500), UNKNOWN, dtype=np.uint8)
    block = np.vstack(rows)
    if rotate_deg:
        from scipy.ndimage import rotate

        block = rotate(block, rotate_deg, order=0, reshape=False, cval=UNKNOWN)
    h, w = block.shape
    img[:h, :w] = block
    return img


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--big", action="store_true", help="also time the 1,500 x 1,500 search")
    args = ap.parse_args()
    cell = load_robot().cell_size_m
    with tempfile.TemporaryDirectory() as tmp:
        rows = office_rows(range(args.seeds), cell, Path(tmp))
    print("\n| map | floor m² | origin: lattice allows | origin: covered | auto: lattice "
          "allows | auto: covered | of free wedges | yaw ° | search s | tiling s | covered / "
          "bound wedges | gap to bound |")
    print("|---" * 12 + "|")
    for r in rows:
        print(f"| {r['map']} | {r['floor_m2']:.2f} | {100 * r['origin_lattice']:.1f} % | "
              f"{100 * r['origin_covered']:.1f} % | {100 * r['auto_lattice']:.1f} % | "
              f"{100 * r['auto_covered']:.1f} % | {100 * r['auto_wedges']:.1f} % | "
              f"{r['yaw_deg']:.2f} | {r['search_s']:.2f} | {r['tile_s']:.1f} | "
              f"{r['covered']} / {r['bound']} | {100 * r['gap']:.2f} % |")
    for turned in (False, True):
        sel = [r for r in rows if ("turned" in r["map"]) == turned]
        if sel:
            print(f"\n{'turned 17°' if turned else 'straight'}: mean floor covered "
                  f"{100 * np.mean([r['origin_covered'] for r in sel]):.1f} % at the origin, "
                  f"{100 * np.mean([r['auto_covered'] for r in sel]):.1f} % with auto "
                  f"(min {100 * min(r['auto_covered'] for r in sel):.1f} %); worst gap to the "
                  f"bound {100 * max(r['gap'] for r in sel):.2f} %; search at most "
                  f"{max(r['search_s'] for r in sel):.2f} s")
    if args.big:
        print("\n| 1,500 x 1,500 px floor | free m² | search s | candidates | yaws tried ° | "
              "lattice allows |")
        print("|---|---|---|---|---|---|")
        for rot in (0.0, 17.0):
            ok = free_pixels(big_floor(rot).astype(float), negate=False, free_thresh=0.196,
                             mode="trinary")
            img = FloorImage(ok, 0.05)
            found, wall = _timed(search, img, cell)
            share = found.lattice.free.sum() * cell * cell / 4 / img.free_area_m2
            yaws = ", ".join(f"{math.degrees(y):.2f}" for y in found.yaws)
            print(f"| {'turned 17°' if rot else 'straight'} | {img.free_area_m2:.0f} | "
                  f"{wall:.2f} | {found.candidates} | {yaws} | {100 * share:.1f} % |",
                  flush=True)


if __name__ == "__main__":
    main()
