"""Move planning that scales: bounded searches on windows, tabled clearances, blocked-wedge
look-ups by cell, and the units of the planner's cost matrix. Each fast path is checked
against the plain computation it replaces."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull

from htetran_opt import instances
from htetran_opt.maps.builtin import load_map
from htetran_opt.model.energy import EnergyModel
from htetran_opt.model.robot import load_robot
from htetran_opt.motion.audit import triangle_depth, wedge_triangles
from htetran_opt.motion.moves import MoveGraph
from htetran_opt.motion.sweep import part_hulls
from htetran_opt.planning.move_costs import SEARCH_FACTOR, SEARCH_SLACK, MovePricer, TileNodes
from htetran_opt.planning.travel import nearest
from htetran_opt.tiling import tile
from htetran_opt.tiling.waypoints import tiles_from_tiling


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def office(robot):
    """A generated office (rooms, doors, furniture): its graph, tiles and pricer."""
    ws = instances.office_floor(2, 300, robot.cell_size_m)
    model = EnergyModel.build(robot, "paper")
    g = MoveGraph(ws, robot, model)
    tiles = tiles_from_tiling(tile(ws, "coverage"))
    nodes = TileNodes.of(g, tiles)
    keep = np.flatnonzero(nodes.node >= 0)
    tiles = tiles.take(keep)
    return ws, model, g, tiles, MovePricer(g, tiles, TileNodes.of(g, tiles))


def test_windowed_distances_equal_the_whole_graph(office):
    _, _, g, tiles, pricer = office
    n = pricer.nodes
    rng = np.random.default_rng(0)
    nb = nearest(tiles.xy, 8)
    a = np.repeat(np.arange(len(tiles)), nb.shape[1])
    b = nb.ravel()
    far = rng.integers(0, len(tiles), size=(200, 2))  # far pairs too, most beyond the limits
    a, b = np.r_[a, far[:, 0]], np.r_[b, far[:, 1]]
    limit = 3.0 * pricer.lower_bound(a, b) + 3.0
    got = g.distances(n.node[a], n.node[b], limit)
    _assert_whole_graph_distances(g, n.node[a], n.node[b], limit, got)
    assert np.isfinite(got).sum() > len(nb.ravel()) // 2


def _assert_whole_graph_distances(g, src, dst, limit, got):
    full = dijkstra(g.graph, directed=True, indices=np.unique(src))
    want = full[np.searchsorted(np.unique(src), src), dst]
    want = np.where(want <= limit + 1e-9, want, np.inf)
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    fin = np.isfinite(want)
    assert np.abs(got[fin] - want[fin]).max() < 1e-9


def test_bounded_searches_touch_only_their_window(robot, monkeypatch):
    # on a large floor the near pairs' searches run on small windows of the graph, with the
    # distances of the whole graph
    ws = instances.office_floor(4, 3000, robot.cell_size_m)
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    rng = np.random.default_rng(4)
    src = rng.choice(g.n_nodes, size=150, replace=False)
    # destinations: legal placements within three cells of each source
    step = rng.integers(-3, 4, size=(len(src), 2))
    dst = g.nodes_of(g.node_cfg[src], g.node_off[src] + step)
    keep = dst >= 0
    src, dst = src[keep], dst[keep]
    windows = []
    real = g._dijkstra

    def spy(ids, sources, lim, predecessors=False):
        windows.append(g.n_nodes if ids is None else len(ids))
        return real(ids, sources, lim, predecessors)

    monkeypatch.setattr(g, "_dijkstra", spy)
    got = g.distances(src, dst, 10.0)
    _assert_whole_graph_distances(g, src, dst, 10.0, got)
    assert np.isfinite(got).mean() > 0.5
    assert max(windows) < 0.25 * g.n_nodes


def test_bounded_search_finds_the_shortest_path(office):
    _, _, g, tiles, pricer = office
    n = pricer.nodes
    rng = np.random.default_rng(1)
    labels = g.components()
    for i, j in rng.integers(0, len(tiles), size=(12, 2)):
        if i == j or labels[n.node[i]] != labels[n.node[j]]:
            continue
        d = dijkstra(g.graph, directed=True, indices=int(n.node[i]))[n.node[j]]
        lb = float(pricer.lower_bound([i], [j])[0])
        for limit in (3.0 * lb + 3.0, lb + 0.5, np.inf):  # found in the window, or after it
            nodes = g._path(g._window(*_box(g, n.node[i], limit)), int(n.node[i]),
                            int(n.node[j]), limit)
            if nodes is None:
                assert d > limit - 1e-9
                nodes = g._path(None, int(n.node[i]), int(n.node[j]), np.inf)
            cost = sum(g.graph[u, v] for u, v in zip(nodes[:-1], nodes[1:], strict=True))
            assert cost == pytest.approx(d, abs=1e-9)
        assert g.search(int(n.node[i]), int(n.node[j]), 3.0 * lb + 3.0) is not None


def _box(g, node, limit):
    r = g._reach_cells(limit)
    o = g.node_off[node]
    return o - r, o + r


def test_tabled_clearances_equal_the_swept_hulls(robot):
    # every kind of part: direct moves at both ends (spins both ways, half turns, swings
    # before and after the drive) and searched moves; reference: the hulls of every part
    ws = load_map("scenario2", robot.cell_size_m)
    g = MoveGraph(ws, robot, EnergyModel.build(robot, "paper"))
    tiles = tiles_from_tiling(tile(ws, "coverage"))
    nodes = TileNodes.of(g, tiles)
    keep = np.flatnonzero(nodes.node >= 0)
    pricer = MovePricer(g, tiles.take(keep), TileNodes.of(g, tiles.take(keep)))
    labels = g.components()
    nn = pricer.nodes
    pairs = [(i, j) for i in range(len(keep)) for j in range(len(keep))
             if i != j and labels[nn.node[i]] == labels[nn.node[j]]][::13]
    moves = pricer.plan_many(pairs)
    kinds = {(m.method, p.kind, round(abs(p.q_to[2] - p.q_from[2]), 6)) for m in moves
             for p in m.parts}
    assert {m.method for m in moves} == {"direct-source", "direct-target", "search"}
    assert any(k[1] == "spin" and k[0] == "direct-target" for k in kinds)
    tabled = g.clearances_m(moves)
    plain = np.array([g.clearance_m(m) for m in moves])
    assert np.abs(tabled - plain).max() < 1e-9
    assert (plain < 0.5 * g.cell - 1e-9).sum() > len(moves) // 4  # walls are near, not capped
    assert (plain >= 0).all()
    # a move is exactly as near as its nearest part
    for m, c in zip(moves[:20], tabled[:20], strict=True):
        h = np.concatenate([part_hulls(p.q_from, p.q_to) for p in m.parts])
        assert g.grid.clearance(h) * g.cell == pytest.approx(c, abs=1e-9)


def test_blocked_wedge_look_up_matches_every_wedge(office):
    # groups_hit meets only the blocked wedges in each hull's box: compare with testing every
    # blocked wedge of the map and of a border around it, by the audit's exact depth
    ws, _, g, _, _ = office
    rng = np.random.default_rng(2)
    ny, nx, _ = ws.free.shape
    centre = rng.uniform([-1.0, -1.0], [nx + 1.0, ny + 1.0], size=(160, 1, 2))
    hulls = centre + rng.uniform(-1.2, 1.2, size=(160, 6, 2))
    group = rng.integers(0, 60, size=160)
    fast = g.grid.groups_hit(hulls, group, 60)
    cy, cx, d = np.nonzero(np.pad(~ws.free, ((3, 3), (3, 3), (0, 0)), constant_values=True))
    tri = wedge_triangles(cx - 3, cy - 3, d, 1.0, (0.0, 0.0))
    slow = np.zeros(60, dtype=bool)
    for k, h in enumerate(hulls):
        # the convex hull of the points as a fan of triangles
        ring = h[ConvexHull(h).vertices]
        for t in range(1, len(ring) - 1):
            piece = np.repeat(np.stack([ring[0], ring[t], ring[t + 1]])[None], len(tri), axis=0)
            if (triangle_depth(piece, tri) > 1e-6).any():
                slow[group[k]] = True
    assert fast.tolist() == slow.tolist()
    assert 0 < fast.sum() < 60


def test_the_cost_matrix_prices_translation_in_kg_m(office, robot):
    # a pure translation (same shape and heading) costs total mass x distance in metres in
    # the energy model; the planner's matrix must say the same for near pairs (planned
    # moves) and far pairs (its lower bound). Pricing far pairs in cell units (distance in
    # cells x mass) made them 1 / cell_size = 3.37 times dearer than the same move planned.
    _, model, _, tiles, pricer = office
    m = pricer.dense(k=8)
    want = model.matrix(tiles)
    same = ((tiles.morph[:, None] == tiles.morph[None, :])
            & (np.abs(tiles.heading[:, None] - tiles.heading[None, :]) < 1e-9))
    np.fill_diagonal(same, False)
    nb = nearest(tiles.xy, 8)
    near = np.zeros_like(same)
    near[np.repeat(np.arange(len(tiles)), nb.shape[1]), nb.ravel()] = True
    far = same & ~near
    assert far.sum() > 1000
    assert np.allclose(m[far], want[far], rtol=1e-9)
    direct = same & near & (m <= want * (1 + 1e-9))  # near pairs driven straight
    assert direct.sum() > 50 and np.allclose(m[direct], want[direct], rtol=1e-9)
    # and every price is a lower bound of the move planned for it (kg m, like the bound)
    rng = np.random.default_rng(3)
    idx = rng.integers(0, len(tiles), size=(40, 2))
    idx = idx[idx[:, 0] != idx[:, 1]]
    labels = pricer.g.components()
    idx = idx[labels[pricer.nodes.node[idx[:, 0]]] == labels[pricer.nodes.node[idx[:, 1]]]]
    for (i, j), mv in zip(idx, pricer.plan_many(idx), strict=True):
        assert m[i, j] <= mv.cost + 1e-9


def test_route_drawing_takes_each_moves_samples(robot):
    # plan.png's route: per move the trajectory samples strictly inside the move's time span,
    # found by slicing the sorted sample times (as a mask over all samples gives)
    from htetran_opt.files.render import route_paths
    from htetran_opt.motion.assemble import plan_motion
    from htetran_opt.planning.params import PlanParams
    from htetran_opt.planning.pipeline import plan

    ws = load_map("scenario2", robot.cell_size_m)
    p = plan(ws, robot, PlanParams(tiling="coverage"))
    motion = plan_motion(p)
    polys = route_paths(p, motion, rate_hz=20.0)
    tm = motion.tours[0]
    s = tm.trajectory.sample(20.0)
    ends = {}
    for rec, seg in zip(tm.records, tm.trajectory.segments, strict=True):
        t0, t1 = ends.get((rec.src, rec.dst), (seg.t_start, seg.t_start + seg.duration))
        ends[(rec.src, rec.dst)] = (min(t0, seg.t_start), max(t1, seg.t_start + seg.duration))
    stops = list(p.tours[0].order) + [p.tours[0].order[0]]
    assert len(polys[0]) == len(stops) - 1
    for (a, b), poly in zip(zip(stops[:-1], stops[1:], strict=True), polys[0], strict=True):
        t0, t1 = ends[(a, b)]
        inside = s.q[(s.t > t0) & (s.t < t1), :2]
        assert np.array_equal(poly[1:-1], inside)
        assert np.array_equal(poly[0], p.tiles.xy[a]) and np.array_equal(poly[-1], p.tiles.xy[b])


def test_a_body_past_the_blocked_border_is_blocked():
    from htetran_opt.motion.sweep import BlockedGrid

    grid = BlockedGrid(np.ones((10, 10, 4), dtype=bool))
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0], [1, 1]], dtype=float)
    hulls = np.stack([square + c for c in ((5, 5), (-5, 5), (-20, 5), (40, 40))])
    assert grid.groups_hit(hulls, np.arange(4), 4).tolist() == [False, True, True, True]
    clear = grid.clearances(hulls, np.arange(4), 4)
    assert clear[0] == pytest.approx(0.5) and (clear[1:] <= 0).all()


def test_drives_checked_in_rounds_equal_every_piece_checked(office):
    # drives_clear leaves the later pieces of a drive found blocked unchecked; the answer is
    # the one of checking every piece's hulls at once
    from htetran_opt.motion.footprint import block_vertices
    from htetran_opt.motion.moves import PIECE_CELLS

    _, _, g, _, _ = office
    rng = np.random.default_rng(5)
    src = rng.choice(g.n_nodes, size=300, replace=False)
    q0 = np.array([g.pose(int(g.node_cfg[u]), g.node_off[u]) for u in src])
    q1 = q0.copy()
    q1[:, :2] += rng.uniform(-12, 12, size=(len(src), 2))  # up to a dozen pieces
    hulls, owner = [], []
    for i in range(len(src)):
        k = max(1, int(np.ceil(np.hypot(*(q1[i, :2] - q0[i, :2])) / PIECE_CELLS)))
        tri = block_vertices(q0[i:i + 1], 1.0)[0]
        d = q1[i, :2] - q0[i, :2]
        for j in range(k):
            hulls.append(np.concatenate([tri + j / k * d, tri + (j + 1) / k * d], axis=1))
            owner += [i] * 4
    want = ~g.grid.groups_hit(np.concatenate(hulls), np.array(owner), len(src))
    got = g.drives_clear(q0, q1)
    assert np.array_equal(got, want)
    assert 0 < got.sum() < len(got)  # clear and blocked drives both
    # memoised checks give the same answers, twice
    assert np.array_equal(g._drives_clear_memo(q0, q1), want)
    assert np.array_equal(g._drives_clear_memo(q0[::-1], q1[::-1]), want[::-1])


def test_straightened_runs_take_the_farthest_clear_drive(office, monkeypatch):
    # each run of drives of a searched path becomes drives that are clear, each to the
    # farthest end of its run that is clear from its start (the plain greedy, one check at a
    # time); the other parts stay as they are
    from htetran_opt.motion.parts import Part

    _, _, g, tiles, pricer = office
    n = pricer.nodes
    raw, out = [], []
    real = g._straighten
    monkeypatch.setattr(g, "_straighten", lambda parts: raw.append(parts) or out.append(
        real(parts)) or out[-1])
    rng = np.random.default_rng(6)
    labels = g.components()
    for i, j in rng.integers(0, len(tiles), size=(40, 2)):
        if i != j and labels[n.node[i]] == labels[n.node[j]]:
            g.search(int(n.node[i]), int(n.node[j]))
    assert len(raw) > 10
    for parts, got in zip(raw, out, strict=True):
        k, want = 0, []
        while k < len(parts):
            if parts[k].kind != "drive":
                want.append(parts[k])
                k += 1
                continue
            j = k
            while j + 1 < len(parts) and parts[j + 1].kind == "drive":
                j += 1
            e = next((c for c in range(j, k, -1)
                      if g.drives_clear(parts[k].q_from, parts[c].q_to)[0]), k)
            want.append(Part("drive", parts[k].q_from, parts[e].q_to, parts[k].morph_from,
                             parts[k].morph_to))
            k = e + 1
        assert len(got) == len(want)
        for p, w in zip(got, want, strict=True):
            assert (p.kind, p.morph_from, p.morph_to) == (w.kind, w.morph_from, w.morph_to)
            assert np.array_equal(p.q_from, w.q_from) and np.array_equal(p.q_to, w.q_to)
    assert sum(len(p) - len(q) for p, q in zip(raw, out, strict=True)) > 0  # some joined


def test_searched_together_as_one_at_a_time(office, robot):
    # search_many straightens many paths' drives in shared batches: the moves of search,
    # pair by pair; plan_searched keeps them like plan (None where no motion is found)
    ws, model, g, tiles, pricer = office
    rng = np.random.default_rng(7)
    src, dst = rng.integers(0, g.n_nodes, size=(2, 80))
    limit = rng.uniform(5.0, 40.0, size=80)
    limit[::4] = np.inf
    alone = MoveGraph(ws, robot, model)  # its own memo of drive checks
    many = g.search_many(src, dst, limit)
    assert sum(mv is not None for mv in many) > 40
    for s, d, lim, mv in zip(src, dst, limit, many, strict=True):
        one = alone.search(int(s), int(d), float(lim))
        assert (one is None) == (mv is None)
        if one is not None:
            assert (one.method, one.terms) == (mv.method, mv.terms)
            assert len(one.parts) == len(mv.parts)
            for x, y in zip(one.parts, mv.parts, strict=True):
                assert x.kind == y.kind and np.array_equal(x.q_from, y.q_from)
                assert np.array_equal(x.q_to, y.q_to)
    fresh = MovePricer(g, tiles, pricer.nodes)
    pairs = [tuple(p) for p in rng.integers(0, len(tiles), size=(30, 2)) if p[0] != p[1]]
    got = fresh.plan_searched(pairs + pairs[:3])
    direct = MovePricer(g, tiles, pricer.nodes)  # plan() of a fresh pricer: the reference
    for (i, j), mv in zip(pairs, got, strict=False):
        if mv is not None:
            assert fresh.plan(i, j) is mv  # kept: plan answers from its cache
            if mv.method != "search":  # a direct move joins them: plan_searched keeps it
                want = direct.plan(i, j)
                assert want.method == mv.method and want.terms == mv.terms
                continue
            lb = float(fresh.lower_bound([i], [j])[0])
            want = alone.search(int(pricer.nodes.node[i]), int(pricer.nodes.node[j]),
                                SEARCH_FACTOR * lb + SEARCH_SLACK)
            assert want is not None and want.terms == mv.terms
    assert got[-3:] == got[:3]
