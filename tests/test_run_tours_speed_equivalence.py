"""The fast valuation of run_tours against plain loops: RunValue's exact values are the
driven value computed move by move, the prefix-sum values of a step pick the same candidate
as valuing every candidate exactly, and refine walks the same tours as a plain re-ordering
that values each candidate with the loop."""

import math
from functools import cache

import numpy as np
import pytest

import htetran_opt.planning.pipeline as pipeline
import htetran_opt.planning.run_tours as run_tours
from htetran_opt.instances import random_room
from htetran_opt.motion.pricing import MovePricing
from htetran_opt.planning.objectives import combine
from htetran_opt.planning.params import PlanParams
from htetran_opt.planning.run_tours import (
    COLLINEAR_SIN,
    MARGIN,
    MAX_STEPS,
    RunValue,
    _assemble,
    _candidates,
    _pieces,
    _pieces_at,
    refine,
)


@pytest.fixture(scope="module", params=["time", "weighted:0.3"])
def region(request, robot):
    """The matrix, tiles and pricing of the first region of a small generated room."""
    objective = request.param
    ws = random_room(4, 22, robot.cell_size_m)
    seen = []
    params = PlanParams(objective=objective, solver="nearest+oropt", seed=0, pose_choice=False)
    p = pipeline.plan(ws, robot, params, problem_hook=seen.append)
    sub = p.tiles.take(np.flatnonzero(p.tiling.region == p.tours[0].region))
    return seen[0].cost, sub, MovePricing.of(robot), objective


@cache
def _one(pricing, objective, length):
    """One straight drive of ``length`` as the objective values it (one profile)."""
    t, e = pricing.drive(np.array([length]))
    return float(combine(objective, pricing, t, e)[0])


def reference_value(v: RunValue, order) -> float:
    """The driven value of one tour, move by move: the stop prices, less per straight run
    (consecutive straight moves one way along a line) its moves driven apart minus the run
    driven as one profile."""
    order = list(order)
    moves = list(zip(order[:-1], order[1:], strict=True))
    if v.closed:
        moves.append((order[-1], order[0]))
    total = sum(float(v.stop[a, b]) for a, b in moves)
    runs, run = [], [moves[0]]
    for (a, b), (_, c) in zip(moves[:-1], moves[1:], strict=True):
        ux, uy = v.xy[b] - v.xy[a]
        wx, wy = v.xy[c] - v.xy[b]
        along = (abs(ux * wy - uy * wx) <= COLLINEAR_SIN * math.hypot(ux, uy) * math.hypot(wx, wy)
                 and ux * wx + uy * wy > 0.0)
        if v.straight[a, b] and v.straight[b, c] and along:
            run.append((b, c))
        else:
            runs.append(run)
            run = [(b, c)]
    runs.append(run)
    for run in runs:
        if len(run) < 2:
            continue
        lengths = [math.hypot(*(v.xy[b] - v.xy[a])) for a, b in run]
        apart = sum(_one(v.pricing, v.objective, d) for d in lengths)
        total -= apart - _one(v.pricing, v.objective, sum(lengths))
    return total


def _tours(n, count, seed):
    rng = np.random.default_rng(seed)
    return np.array([[0, *rng.permutation(np.arange(1, n))] for _ in range(count)])


@pytest.mark.parametrize("closed", [True, False])
def test_values_are_the_move_by_move_driven_value(region, closed):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, closed)
    # random tours and a re-ordered one (straight runs in it)
    good = refine(_tours(len(sub), 1, 3)[0], cost, sub, pricing, objective, closed)[0]
    tours = np.vstack([_tours(len(sub), 12, 5), [good]])
    got = v(tours)
    want = [reference_value(v, t) for t in tours]
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
    nxt = np.roll(good, -1) if closed else good[1:]
    stops = float(sum(v.stop[a, b] for a, b in zip(good, nxt, strict=False)))
    assert want[-1] < stops - 1e-9  # the runs' savings are in the values
    # tour by tour: the values do not depend on how many are valued at once
    assert np.array_equal(np.array([v(t)[0] for t in tours]), got)


def test_without_runs_the_value_is_the_sum_of_stop_prices(region):
    cost, sub, pricing, objective = region
    # a matrix pricing no move as the straight drive: no move can join a run
    v = RunValue(np.asarray(cost) + 1.0, sub, pricing, objective, True)
    assert not v.straight.any()
    tours = _tours(len(sub), 6, 7)
    want = [float(sum(v.stop[a, b] for a, b in zip(t, np.roll(t, -1), strict=True)))
            for t in tours]
    assert v(tours) == pytest.approx(want, rel=1e-12)
    assert [reference_value(v, t) for t in tours] == pytest.approx(want, rel=1e-12)
    for t in tours[:2]:
        cand = _candidates(t)
        exact = v(cand)
        k, row, val = v.best_neighbour(t)
        assert k == int(np.argmin(exact)) and val == exact[k] and np.array_equal(row, cand[k])


def test_pieces_make_the_candidates():
    for n in (4, 5, 9):
        order = np.arange(n) * 3 + 1
        pieces, rev = _pieces(n)
        assert np.array_equal(_assemble(order, pieces, rev), _candidates(order))


@pytest.mark.parametrize("closed", [True, False])
def test_best_neighbour_is_the_argmin_of_the_exact_values(region, closed):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, closed)
    pieces, rev = _pieces(len(sub))
    for t in _tours(len(sub), 8, 11):
        cand = _candidates(t)
        exact = v(cand)
        assert np.abs(v._approx(t, pieces, rev) - exact).max() <= MARGIN * v.scale
        k, row, val = v.best_neighbour(t)
        assert k == int(np.argmin(exact))
        assert val == exact[k] and np.array_equal(row, cand[k])


def _reference_refine(v: RunValue, order) -> list[int]:
    """Best-improvement re-ordering, each candidate valued by the loop; equal values within
    rounding count as equal and the first is taken (as argmin takes the first)."""
    order = np.asarray(order)
    best = reference_value(v, order)
    for _ in range(MAX_STEPS):
        cand = _candidates(order)
        vals = np.array([reference_value(v, c) for c in cand])
        low = vals.min()
        k = int(np.flatnonzero(vals <= low + 1e-12 * v.scale)[0])
        if vals[k] >= best - 1e-9 * max(1.0, abs(best)):
            break
        order, best = cand[k], vals[k]
    return order.tolist()


@pytest.mark.parametrize("closed", [True, False])
def test_refine_walks_the_reference_tours(region, closed):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, closed)
    start = _tours(len(sub), 1, 3)[0]
    order, before, after = refine(start, cost, sub, pricing, objective, closed)
    assert after < before  # the start is improved: the comparison is not of two no-ops
    assert order == _reference_refine(v, start)
    assert after == pytest.approx(reference_value(v, order), rel=1e-12)


def test_best_neighbour_refuses_a_tour_of_other_tiles(region):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, True)
    with pytest.raises(ValueError, match="one tour of all"):
        v.best_neighbour(np.arange(len(sub) - 1))


def _counting_assemble(monkeypatch):
    """run_tours._assemble, recording the rows of each call."""
    calls, plain = [], run_tours._assemble

    def counted(order, pieces, rev):
        calls.append(len(pieces))
        return plain(order, pieces, rev)

    monkeypatch.setattr(run_tours, "_assemble", counted)
    return calls


def _moves(t, closed):
    nxt = np.roll(t, -1) if closed else t[1:]
    return {(int(a), int(b)) for a, b in zip(t, nxt, strict=False)}


def _with_inf(region, closed, set_inf):
    """A region's RunValue with ``set_inf(cost, tour)`` making some prices infinite, the
    tour, its candidates and their exact values (some infinite, some not)."""
    cost, sub, pricing, objective = region
    t = _tours(len(sub), 1, 13)[0]
    cost = np.array(cost, dtype=float)
    set_inf(cost, t)
    v = RunValue(cost, sub, pricing, objective, closed)
    cand = _candidates(t)
    exact = v(cand)
    assert np.isinf(exact).any() and np.isfinite(exact).any()
    return v, t, cand, exact


@pytest.mark.parametrize("closed", [True, False])
def test_a_move_without_a_finite_price_is_left_out_not_valued_exactly(region, closed,
                                                                      monkeypatch):
    def outside(cost, t):  # a pair the tour does not move between: some candidates do
        moves = _moves(t, closed)
        a, b = next((a, b) for a in range(1, len(t)) for b in range(a + 1, len(t))
                    if (a, b) not in moves and (b, a) not in moves)
        cost[a, b] = cost[b, a] = np.inf

    v, t, cand, exact = _with_inf(region, closed, outside)
    assert np.isfinite(v.scale)
    calls = _counting_assemble(monkeypatch)
    k, row, val = v.best_neighbour(t)
    assert k == int(np.argmin(exact)) and val == exact[k] and np.array_equal(row, cand[k])
    # only the candidates within the rounding margin of the best are built, not all
    assert 1 <= sum(calls) <= len(cand) // 100
    # near candidates only: the same, from the rows near_rows gives
    rows = v.near_rows(t, 4)
    near_exact = exact[rows]
    assert np.isinf(near_exact).any()
    calls.clear()
    k, row, val = v.best_neighbour(t, neighbours=4)
    assert k == rows[int(np.argmin(near_exact))] and val == near_exact.min()
    assert np.array_equal(row, cand[k]) and 1 <= sum(calls) <= len(rows) // 10


@pytest.mark.parametrize("closed", [True, False])
def test_a_tour_with_a_move_without_a_finite_price_is_valued_in_chunks(region, closed,
                                                                       monkeypatch):
    def own(cost, t):  # the tour's own move: its prefix sums are no longer finite
        cost[t[3], t[4]] = np.inf

    v, t, cand, exact = _with_inf(region, closed, own)
    n = len(t)
    want = v.best_neighbour(t)
    assert want[0] == int(np.argmin(exact)) and want[2] == exact[want[0]]
    assert np.array_equal(want[1], cand[want[0]])
    # a few candidates per chunk: the same answer to the bit, no chunk above its size
    calls = _counting_assemble(monkeypatch)
    monkeypatch.setattr(run_tours, "CHUNK_MOVES", 7 * n)
    assert _same(v.best_neighbour(t), want)
    assert len(calls) > 1 and max(calls) <= 7


def test_a_matrix_without_finite_prices_gives_the_first_candidate(region):
    cost, sub, pricing, objective = region
    v = RunValue(np.full(np.shape(cost), np.inf), sub, pricing, objective, True)
    t = _tours(len(sub), 1, 13)[0]
    k, row, val = v.best_neighbour(t)
    assert np.isinf(v(_candidates(t))).all()
    assert k == 0 and val == np.inf and np.array_equal(row, _candidates(t)[0])


def test_pieces_at_rows_make_those_candidates():
    for n in (4, 5, 9, 23):
        order = np.arange(n) * 3 + 1
        cand = _candidates(order)
        pick = np.arange(len(cand))[::3][::-1]
        got, got_rev = _pieces_at(n, pick)
        assert np.array_equal(_assemble(order, got, got_rev), cand[pick])


def _near_reference(v: RunValue, order, k) -> list[int]:
    """The rows of _candidates(order) with a new move between a tile and one of its k
    nearest, found by comparing each candidate's moves with the tour's."""
    order = list(order)
    near = v.neighbours(k)

    def moves(t):
        m = list(zip(t[:-1], t[1:], strict=True))
        return set(m + [(t[-1], t[0])] if v.closed else m)

    old = moves(order)
    out = []
    for row, cand in enumerate(_candidates(np.array(order))):
        new = moves(list(cand)) - old
        if any(b in near[a] or a in near[b] for a, b in new):
            out.append(row)
    return out


def _near_rule_reference(v: RunValue, order, k) -> list[int]:
    """The rows of _candidates(order) near_rows documents, by plain loops over the moves in
    the order of their rows (each loop's tour checked against its row): a 2-opt reversing
    positions i..j whose new move o[i-1] -> o[j] goes to one of o[i-1]'s k nearest or
    o[i] -> o[j+1] to one of o[i]'s; an or-opt whose segment (first tile f, last l, as
    driven) goes right after one of f's k nearest or right before one of l's."""
    o = [int(x) for x in order]
    n = len(o)
    near = [set(r) for r in v.neighbours(k).tolist()]
    cand = _candidates(np.array(o)).tolist()
    rows = []

    def after(p):
        """The tile after position p of the tour (the first after a closed tour's last)."""
        return o[p + 1] if p + 1 < n else (o[0] if v.closed else None)

    def take(tour, hit):
        assert cand[len(take.seen)] == tour
        if hit:
            rows.append(len(take.seen))
        take.seen.append(tour)

    take.seen = []
    for i in range(1, n - 1):
        for j in range(i + 1, n):
            nxt = after(j)
            take(o[:i] + o[i:j + 1][::-1] + o[j + 1:],
                 o[j] in near[o[i - 1]] or (nxt is not None and nxt in near[o[i]]))
    for size, rv in ((1, False), (2, False), (2, True), (3, False), (3, True)):
        for i in range(1, n - size + 1):
            seg = o[i:i + size][::-1] if rv else o[i:i + size]
            rest = o[:i] + o[i + size:]
            for kk in range(n):  # the segment goes right after o[kk]
                if i - 1 <= kk < i + size:
                    continue
                at = rest.index(o[kk]) + 1
                nxt = after(kk)
                take(rest[:at] + seg + rest[at:],
                     o[kk] in near[seg[0]] or (nxt is not None and nxt in near[seg[-1]]))
    assert len(take.seen) == len(cand)
    return rows


@pytest.mark.parametrize("closed", [True, False])
def test_near_rows_have_a_new_move_to_a_near_tile(region, closed):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, closed)
    n = len(sub)
    t = _tours(n, 1, 17)[0]
    assert np.array_equal(v.near_rows(t, n - 1), np.arange(len(_candidates(t))))
    for k in (1, 3, 6):
        rows = v.near_rows(t, k)
        assert 0 < len(rows) < len(_candidates(t)) and np.all(np.diff(rows) > 0)
        # exactly the rows of the documented rule, 2-opt and or-opt rows both
        want = _near_rule_reference(v, t, k)
        assert rows.tolist() == want
        two_opt = (n - 1) * (n - 2) // 2
        assert np.any(rows < two_opt) and np.any(rows >= two_opt)
        # each puts a near tile next to a moved end: a new move between near tiles
        assert set(want) <= set(_near_reference(v, t, k))


@pytest.mark.parametrize("closed", [True, False])
def test_best_neighbour_of_near_rows(region, closed):
    cost, sub, pricing, objective = region
    v = RunValue(cost, sub, pricing, objective, closed)
    n = len(sub)
    for t in _tours(n, 4, 19):
        # every neighbour: the dense answer, to the bit
        assert _same(v.best_neighbour(t, neighbours=n - 1), v.best_neighbour(t))
        rows = v.near_rows(t, 4)
        cand = _candidates(t)[rows]
        exact = v(cand)
        k, row, val = v.best_neighbour(t, neighbours=4)
        assert k == rows[int(np.argmin(exact))] and val == exact.min()
        assert np.array_equal(row, cand[int(np.argmin(exact))])


def _same(a, b) -> bool:
    return a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]
