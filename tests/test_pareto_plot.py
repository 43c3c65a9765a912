"""pareto.png keeps solvers apart: distinct markers, coinciding means set on a ring."""

import math

import pytest
from PIL import Image

from htetran_opt.bench.records import BenchRow
from htetran_opt.bench.report import MARKERS, overlap_offsets, pareto_png


def test_coinciding_points_are_set_apart_and_others_stay():
    pts = [(10.0, 5.0), (10.0, 5.0), (10.0, 5.0), (20.0, 9.0)]
    off = overlap_offsets(pts, radius_pt=6.0)
    assert off[3] == (0.0, 0.0)
    ring = off[:3]
    assert all(math.hypot(*o) == pytest.approx(6.0) for o in ring)
    assert len({(round(x, 6), round(y, 6)) for x, y in ring}) == 3  # all three differ
    assert overlap_offsets([(1.0, 1.0), (2.0, 3.0)]) == [(0.0, 0.0), (0.0, 0.0)]
    assert len(set(MARKERS)) == len(MARKERS)


def test_pareto_png_draws_overlapping_solvers(tmp_path):
    rows = [BenchRow(status="ok", map="m", solver=s, time_s=100.0, energy_J=500.0)
            for s in ("exact", "ortools", "lkh")]
    rows.append(BenchRow(status="ok", map="m", solver="zigzag", time_s=140.0, energy_J=700.0))
    pareto_png(rows, tmp_path / "p.png", dpi=60)
    assert Image.open(tmp_path / "p.png").size[0] > 100
