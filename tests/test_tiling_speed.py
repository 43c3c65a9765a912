"""The CP-SAT tiler's formulation (difference indicators, LP kept, an exact cover as hint):
the same optimum as the plain formulation, proved on the built-in maps within the default
deterministic limit, reproducible, and a tiling even where the optimisation alone finds none.
No wall-clock assertions: CP-SAT stops on deterministic time."""

import numpy as np
import pytest

from htetran_opt.instances import office_floor
from htetran_opt.maps import load_map
from htetran_opt.maps.workspace import Workspace
from htetran_opt.model.lattice import MORPHOLOGIES
from htetran_opt.tiling import candidates, check_tiling, tile_cpsat
from htetran_opt.tiling.cpsat import _b2_heading, _neighbour_pairs

CELL = 0.297


def _changes(t) -> int:
    """4 x shape changes + heading changes over neighbouring wedge pairs, from the tiles."""
    ws = t.workspace
    owner = np.full(ws.free.size, -1)
    for i, w4 in enumerate(t.wedges):
        owner[w4] = i
    a, b = _neighbour_pairs(ws.free, ws.shape[1])
    ta, tb = owner[a], owner[b]
    head = t.wedges[:, 1] % 4
    return int(4 * (t.morph[ta] != t.morph[tb]).sum() + (head[ta] != head[tb]).sum())


def _plain_optimum(ws) -> float:
    """The optimum of the former formulation (one indicator above every value difference,
    CP-SAT's default linearization), solved to optimality here."""
    from ortools.sat.python import cp_model

    cand = candidates(ws)
    m = cp_model.CpModel()
    x = [m.NewBoolVar("") for _ in range(len(cand))]
    by_w = [[] for _ in range(ws.free.size)]
    for i, w4 in enumerate(cand.wedges):
        for w in w4:
            by_w[w].append(i)
    for w in np.flatnonzero(ws.free.ravel()):
        m.AddExactlyOne(x[i] for i in by_w[w])
    heading = _b2_heading(cand)
    obj = []
    for wa, wb in zip(*(v.tolist() for v in _neighbour_pairs(ws.free, ws.shape[1])),
                      strict=True):
        for values, weight, levels in ((cand.morph, 4, len(MORPHOLOGIES)), (heading, 1, 4)):
            d = m.NewBoolVar("")
            for v in range(levels):
                m.Add(sum(x[i] for i in by_w[wa] if values[i] == v)
                      - sum(x[i] for i in by_w[wb] if values[i] == v) <= d)
            obj.append(weight * d)
    m.Minimize(sum(obj))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 60.0
    assert solver.Solve(m) == cp_model.OPTIMAL
    return solver.ObjectiveValue()


def _random_tileable(seed, nx=5, ny=4):
    """Free space = the union of randomly dropped non-overlapping placements."""
    rng = np.random.default_rng(seed)
    used = np.zeros((ny, nx, 4), dtype=bool)
    full = Workspace(np.ones((ny, nx, 4), dtype=bool), CELL)
    cand = candidates(full)
    for i in rng.permutation(len(cand)):
        cx, cy, d = full.wedge_of(cand.wedges[i])
        if not used[cy, cx, d].any():
            used[cy, cx, d] = True
    return Workspace(used, CELL)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_same_optimum_as_the_plain_formulation(seed):
    ws = _random_tileable(seed)
    t = tile_cpsat(ws, time_limit=5.0)
    check_tiling(t)
    assert t.stats["status"] == "OPTIMAL"
    assert t.stats["objective"] == _changes(t) == _plain_optimum(ws)


@pytest.mark.parametrize("name", ["scenario1", "scenario2"])
def test_builtin_maps_proved_optimal_within_the_default_limit(robot, name):
    ws = load_map(name, robot.cell_size_m)
    t = tile_cpsat(ws)  # the default deterministic limit
    check_tiling(t)
    assert t.exact and t.n_covered == ws.n_free
    assert t.stats["status"] == "OPTIMAL"
    assert t.stats["objective"] == t.stats["bound"] == _changes(t)
    assert t.stats["first_cover"]["status"] in ("OPTIMAL", "FEASIBLE")  # the hint's cover


def test_same_seed_same_tiling(robot):
    ws = load_map("scenario2", robot.cell_size_m)
    a, b = tile_cpsat(ws, time_limit=0.5, seed=7), tile_cpsat(ws, time_limit=0.5, seed=7)
    assert np.array_equal(a.wedges, b.wedges) and np.array_equal(a.morph, b.morph)


def test_large_region_gets_a_tiling_from_the_hint(robot):
    # a 134-tile office room: the optimisation model alone (LP kept) found no tiling of it in
    # 5 units; the hinted one starts from the exact cover found first
    ws = office_floor(0, 150, robot.cell_size_m)
    labels, _ = ws.regions()
    room = Workspace(labels == 1, ws.cell_size_m, ws.origin)
    t = tile_cpsat(room, time_limit=0.5)
    check_tiling(t)
    assert t.exact and t.n_covered == room.n_free == 4 * 134
    assert t.stats["objective"] >= _changes(t)


def test_optimisation_without_solution_keeps_the_first_cover(robot, monkeypatch):
    from htetran_opt.tiling import cpsat

    solve = cpsat._solve

    def no_solution_when_optimising(model, x, time_limit, seed, workers, linearization=1,
                                    cuts=True):
        chosen, info = solve(model, x, time_limit, seed, workers, linearization, cuts)
        return (None, dict(info, status="UNKNOWN", objective=None)) if not cuts else (chosen,
                                                                                      info)

    monkeypatch.setattr(cpsat, "_solve", no_solution_when_optimising)
    ws = load_map("scenario2", robot.cell_size_m)
    t = tile_cpsat(ws, time_limit=0.5)
    check_tiling(t)
    assert t.exact and t.n_covered == ws.n_free
    assert t.stats["kept_first_cover"] and t.stats["objective"] is None
