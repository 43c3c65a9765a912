"""Coverage of real rooms: lattice placement, turned maps, the tiler against its upper bound.

Generated offices (``htetran_opt.maps.floorplans``: 9 x 6 m, 5 cm pixels, origin [-1, -2],
walls at random off-lattice positions, rooms, doors, a pillar), straight and turned by 17°
in their image, written as ROS maps and read back. Per map:

- ``origin``: the lattice on the map's origin (what the toolkit did before the placement
  search) and ``auto`` (the default): the share of the free floor (free pixels) the tiling
  covers, of the free wedges, and what the lattice allows (free-wedge area / free floor);
- what the placement search adds to reading the map: ``auto`` read time minus ``origin``
  read time, wall clock and CPU (this process's CPU time: the machine may be shared);
- the tiler as ``plan`` runs it (``tile(ws)``: per region CP-SAT exact or greedy + CP-SAT
  window repair, its 5 s cap on CPU time) against the LP upper bound
  (``htetran_opt.tiling.bound``): gap = (bound - covered) / bound; wall, CPU, and whether the
  cap was hit (a capped result depends on the machine's load).

Then the placement search alone on 1,500 x 1,500-pixel floors (a block of offices), straight
and turned, and last every target of issue 17 with its measured figure. The load average is
recorded at the start and the end.

    python benchmarks/bench_coverage.py [--seeds 4] [--no-big] [--out FILE]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from htetran_opt.bench.measure import emit, recorded_command
from htetran_opt.maps.floorplans import UNKNOWN, office_image, write_ros_map
from htetran_opt.maps.pixel_wedges import FloorImage
from htetran_opt.maps.placement import search
from htetran_opt.maps.ros import free_pixels, read_ros_map
from htetran_opt.model.robot import load_robot
from htetran_opt.tiling import tile
from htetran_opt.tiling.bound import coverage_bound

TARGET_STRAIGHT, TARGET_TURNED, TARGET_SEARCH_S, TARGET_GAP = 0.86, 0.85, 2.0, 0.01


def _timed(f, *a, **k):
    """(value, wall s, CPU s of this process)."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = f(*a, **k)
    return out, time.perf_counter() - t0, time.process_time() - c0


def office_rows(seeds, cell, folder: Path):
    rows = []
    for rot in (0.0, 17.0):
        for seed in seeds:
            path = write_ros_map(folder, f"office{seed}_{rot:g}",
                                 office_image(seed, rotate_deg=rot), 0.05, (-1.0, -2.0, 0.0))
            ws0, w_origin, c_origin = _timed(read_ros_map, path, cell, "origin")
            ws, w_auto, c_auto = _timed(read_ros_map, path, cell, "auto")
            floor = ws.free_floor_m2
            wedge = cell * cell / 4
            til0 = tile(ws0)
            til, w_tile, c_tile = _timed(tile, ws)
            bound = coverage_bound(ws)
            rows.append({
                "map": f"office s{seed}" + (f" turned {rot:g}°" if rot else ""),
                "turned": bool(rot),
                "floor_m2": floor,
                "origin_lattice": ws0.n_free * wedge / floor,
                "origin_covered": til0.n_covered * wedge / floor,
                "auto_lattice": ws.n_free * wedge / floor,
                "auto_covered": til.n_covered * wedge / floor,
                "auto_wedges": til.n_covered / ws.n_free,
                "yaw_deg": math.degrees(ws.yaw),
                "search_wall": w_auto - w_origin,
                "search_cpu": c_auto - c_origin,
                "tile_wall": w_tile,
                "tile_cpu": c_tile,
                "capped": any(r.get("wall_capped") for r in til.stats.get("regions", ())),
                "covered": til.n_covered,
                "bound": bound.bound_wedges,
                "gap": bound.gap(til.n_covered),
            })
            r = rows[-1]
            print(f"  {r['map']}: {100 * r['auto_covered']:.1f} % of the floor, "
                  f"gap {100 * r['gap']:.2f} %", file=sys.stderr, flush=True)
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


def _search_image(ok, cell):
    img = FloorImage(ok, 0.05)
    return img, search(img, cell)


def big_rows(cell):
    rows = []
    for rot in (0.0, 17.0):
        ok = free_pixels(big_floor(rot).astype(float), negate=False, free_thresh=0.196,
                         mode="trinary")
        (img, found), wall, cpu = _timed(_search_image, ok, cell)
        rows.append({"map": "turned 17°" if rot else "straight", "free_m2": img.free_area_m2,
                     "wall": wall, "cpu": cpu, "candidates": found.candidates,
                     "yaws": ", ".join(f"{math.degrees(y):.2f}" for y in found.yaws),
                     "share": found.lattice.free.sum() * cell * cell / 4 / img.free_area_m2})
    return rows


def _pc(x: float) -> str:
    return f"{100 * x:.1f} %"


def _verdict(ok: bool) -> str:
    return "met" if ok else "**not met**"


def report(rows, big, load0, load1, command) -> list[str]:
    out = ["# Coverage of real rooms: lattice placement, turned maps, tiler vs upper bound", "",
           "Command:", "", "```", command, "```", "",
           f"Machine: {os.cpu_count()} CPUs; load average (1 / 5 / 15 min) "
           f"{' / '.join(f'{v:.1f}' for v in load0)} at the start, "
           f"{' / '.join(f'{v:.1f}' for v in load1)} at the end. Wall times grow with the "
           "load; CPU times are this process's own.", "",
           "Offices: `htetran_opt.maps.floorplans.office_image` (9 x 6 m, 5 cm pixels, origin "
           "[-1, -2], 0.15 m walls at random off-lattice positions, a corridor, rooms 2.6-4.2 m "
           "wide with a 0.9 m door each, a pillar; unknown outside). *Turned*: the same office "
           "rasterised turned by 17° in its image. Free floor = the map's free pixels. "
           "*origin* = lattice on the map origin along the image; *auto* = the placement "
           "search (the default). Tiling = `tile(ws)` as `plan` runs it (the coverage repair "
           "capped at 5 s of CPU time). "
           "Bound = `coverage_bound` (per region 4 x floor(LP of the set packing)). Search = "
           "read time with `auto` minus read time with `origin`.", "",
           "| map | floor m² | origin: lattice allows | origin: covered | auto: lattice allows "
           "| auto: covered | of free wedges | yaw ° | search s wall / CPU | tiling s wall / "
           "CPU | capped | covered / bound wedges | gap to bound |",
           "|---" * 13 + "|"]
    for r in rows:
        out.append(
            f"| {r['map']} | {r['floor_m2']:.2f} | {_pc(r['origin_lattice'])} | "
            f"{_pc(r['origin_covered'])} | {_pc(r['auto_lattice'])} | {_pc(r['auto_covered'])}"
            f" | {_pc(r['auto_wedges'])} | {r['yaw_deg']:.2f} | {r['search_wall']:.2f} / "
            f"{r['search_cpu']:.2f} | {r['tile_wall']:.1f} / {r['tile_cpu']:.1f} | "
            f"{'yes' if r['capped'] else 'no'} | {r['covered']} / {r['bound']} | "
            f"{100 * r['gap']:.2f} % |")
    if big:
        out += ["", "| 1,500 x 1,500 px floor | free m² | search s wall / CPU | candidates | "
                "yaws tried ° | lattice allows |", "|---" * 6 + "|"]
        out += [f"| {b['map']} | {b['free_m2']:.0f} | {b['wall']:.2f} / {b['cpu']:.2f} | "
                f"{b['candidates']} | {b['yaws']} | {_pc(b['share'])} |" for b in big]
    out += ["", "## Against the targets (issue 17)", ""]
    for turned, target in ((False, TARGET_STRAIGHT), (True, TARGET_TURNED)):
        sel = [r for r in rows if r["turned"] == turned]
        if not sel:
            continue
        cov = [r["auto_covered"] for r in sel]
        out.append(
            f"- >= {target:.0%} of the free floor, {'turned 17°' if turned else 'straight'} "
            f"offices: mean {_pc(np.mean(cov))} (min {_pc(min(cov))}, origin placement "
            f"{_pc(np.mean([r['origin_covered'] for r in sel]))}): "
            f"{_verdict(np.mean(cov) >= target)} on the mean, "
            f"{sum(c >= target for c in cov)} of {len(cov)} maps each."
            + "".join(f" {r['map']}: the lattice allows {_pc(r['auto_lattice'])}, the tiling "
                      f"covers {_pc(r['auto_wedges'])} of its free wedges."
                      for r in sel if r["auto_covered"] < target))
    # the search is single-threaded: its CPU time is the wall time of an idle machine
    ws_, cs_ = max(r["search_wall"] for r in rows), max(r["search_cpu"] for r in rows)
    out.append(f"- lattice search <= {TARGET_SEARCH_S:g} s added to the plan (offices): at "
               f"most {cs_:.2f} s CPU ({ws_:.2f} s wall here): "
               f"{_verdict(cs_ <= TARGET_SEARCH_S)} (on CPU time; wall: "
               f"{_verdict(ws_ <= TARGET_SEARCH_S)}).")
    if big:
        wb, cb = max(b["wall"] for b in big), max(b["cpu"] for b in big)
        out.append(f"- lattice search <= {TARGET_SEARCH_S:g} s on a 1,500 x 1,500-pixel map: "
                   f"at most {cb:.2f} s CPU ({wb:.2f} s wall here): "
                   f"{_verdict(cb <= TARGET_SEARCH_S)} (on CPU time; wall: "
                   f"{_verdict(wb <= TARGET_SEARCH_S)}).")
    gap = max(r["gap"] for r in rows)
    capped = sum(r["capped"] for r in rows)
    out.append(f"- within {TARGET_GAP:.0%} of the tiler's upper bound: worst gap "
               f"{100 * gap:.2f} % ({sum(r['gap'] <= TARGET_GAP for r in rows)} of {len(rows)} "
               f"maps), {capped} tiling(s) cut by the 5 s CPU-time cap, tiling CPU at most "
               f"{max(r['tile_cpu'] for r in rows):.1f} s: {_verdict(gap <= TARGET_GAP)}.")
    out.append("- no block on an occupied or unknown pixel: checked by `tests/test_placement.py`"
               " (every block triangle of a plan on a turned map clipped against the pixels).")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="offices per kind (seeds 0..N-1)")
    ap.add_argument("--no-big", action="store_true", help="skip the 1,500 x 1,500 search")
    ap.add_argument("--out", help="also write the Markdown result to this file")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error("--seeds must be at least 1")
    load0 = os.getloadavg()
    cell = load_robot().cell_size_m
    with tempfile.TemporaryDirectory() as tmp:
        rows = office_rows(range(args.seeds), cell, Path(tmp))
    big = [] if args.no_big else big_rows(cell)
    emit(report(rows, big, load0, os.getloadavg(),
                recorded_command("bench_coverage.py", sys.argv[1:])), args.out)


if __name__ == "__main__":
    main()
