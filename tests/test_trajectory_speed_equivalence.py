"""The fast paths of the trajectory stage give what the plain ones give, bit for bit: the batch
planner's piece table against the one read from its phases, the energy integration from either,
the vectorised idle split against a loop over the phases, the per-segment coefficients against
each segment's own, and the garbage-collector pause leaves the collector as it found it."""

import dataclasses
import gc
import importlib
import math

import numpy as np
import pytest

from trajectories import Limits, Loads, PowerModel, Trajectory, build_trajectory, energy
from trajectories.power import GROUP_NAMES, N_FEATURES, SERVO_GROUPS
from trajectories.profile import BLENDED, ORIENTATION, PHASE_KINDS, TRANSFORMATION, TRANSLATION
from trajectories.trajectory import PieceTable, _gc_paused

energy_module = importlib.import_module("trajectories.energy")

SHAPES = np.radians([[270, 270, 270], [270, 180, 270], [270, 180, 90], [90, 180, 270]])


def _walk(n: int, seed: int) -> np.ndarray:
    """Poses of a tour-like walk on a 0.297 m grid: straight stretches (runs), turns, shape
    changes, diagonals and repeated poses."""
    rng = np.random.default_rng(seed)
    steps = np.array([[1, 0], [0, 1], [-1, 0], [1, 1], [2, -1], [0, 0]])
    out = np.zeros((n + 1, 6))
    p, psi, shape, step = np.zeros(2), 0.0, SHAPES[0], steps[0]
    for i in range(n + 1):
        out[i, :2], out[i, 2], out[i, 3:] = p, psi, shape
        if rng.random() < 0.4:
            step = steps[rng.integers(len(steps))]
            psi = (math.pi / 2) * rng.integers(-2, 2)
            shape = SHAPES[rng.integers(len(SHAPES))]
        p = p + 0.297 * step
    return out


def _builds():
    q = _walk(300, 3)
    return {
        "sequential": build_trajectory(q, Limits.default()),
        "runs": build_trajectory(q, Limits.default(), pass_through=[True] * 299),
        "blended": build_trajectory(q, Limits.default(), mode="blended"),
    }


def _unprimed(traj: Trajectory) -> Trajectory:
    """The same trajectory without the piece table its planner left (read from the phases)."""
    return Trajectory(traj.q0, traj.segments, traj.limits, traj.speed, traj.method, traj.runs)


def _assert_tables_equal(a: PieceTable, b: PieceTable) -> None:
    for f in dataclasses.fields(PieceTable):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, tuple):
            assert x == y, f.name
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)


@pytest.mark.parametrize("name", ["sequential", "runs"])
def test_batch_piece_table_is_the_phases_table(name):
    traj = _builds()[name]
    assert "_piece_table" in traj.__dict__  # left by the batch planner
    table = traj._piece_table
    assert table.entry_phase.size > len(traj.segments)
    _assert_tables_equal(table, PieceTable.of(traj.phases))


def test_piece_table_read_from_phases_holds_every_piece():
    traj = _unprimed(_builds()["blended"])
    table = traj._piece_table
    entries = [(i, d, pc) for i, p in enumerate(traj.phases) for d, pc in p.pieces.items()]
    assert table.entry_phase.tolist() == [e[0] for e in entries]
    assert table.entry_dof.tolist() == [e[1] for e in entries]
    ends = np.cumsum(table.entry_count)
    for (_, _, pc), hi, m in zip(entries, ends, table.entry_count, strict=True):
        np.testing.assert_array_equal(table.pieces[:, hi - m:hi], pc)
    assert table.kinds == tuple(p.kind for p in traj.phases)


# a blended build keeps no batch table (both sides would read the phases): not compared here
@pytest.mark.parametrize("name", ["sequential", "runs"])
@pytest.mark.parametrize("rate", [None, 50.0])
def test_energy_same_from_batch_table_and_phases(name, rate):
    traj = _builds()[name]
    loads = [Loads.example(), Loads(planar=((4.0, 1.0),), h2=((1.0, 0.2),))]
    per_seg = [loads[k % 2] for k in range(len(traj.segments))]
    a = energy(traj, per_seg, PowerModel(), rate_hz=rate)
    b = energy(_unprimed(traj), per_seg, PowerModel(), rate_hz=rate)
    for f in dataclasses.fields(a):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name), err_msg=f.name)
    assert a.energy_J > a.idle_J > 0.0


def _idle_by_loop(kinds, idle_ph, per_ph_group):
    """The idle split phase by phase, as a loop over the phases adds it."""
    cat = np.zeros(3)
    kind_cat = {TRANSLATION: 0, TRANSFORMATION: 1, ORIENTATION: 2}
    for i, kind in enumerate(kinds):
        if idle_ph[i] == 0.0:
            continue
        if kind != BLENDED:
            cat[kind_cat[kind]] += idle_ph[i]
            continue
        share = np.zeros(3)
        for g, c in enumerate((0, 2, 1, 1, 1)):
            share[c] += per_ph_group[i, g]
        if share.sum() <= 0.0:
            share = np.array([1.0, 0.0, 0.0])
        cat += idle_ph[i] * share / share.sum()
    return cat


def test_idle_split_is_the_loop_bit_for_bit():
    rng = np.random.default_rng(7)
    n = 5000
    kinds = tuple(rng.choice(PHASE_KINDS, n))
    idle = rng.random(n) * 3.0
    idle[rng.random(n) < 0.2] = 0.0
    group = rng.random((n, 5)) * 10.0 ** rng.integers(-6, 3, (n, 5))
    group[rng.random(n) < 0.1] = 0.0  # blended phases that move nothing: all to translation
    where, amount = energy_module._idle_shares(kinds, idle, group)
    got = np.zeros(3)
    np.add.at(got, where, amount)
    want = _idle_by_loop(kinds, idle, group)
    assert got.tolist() == want.tolist()
    assert np.all(want > 0.0)


def test_coefficient_rows_are_each_segments_own():
    shared, other = Loads.example(), Loads(heading=((2.0, 0.1),), h1=((1.0, 0.1),))
    seg = [shared, other, shared, Loads.example(), other]  # an equal but distinct object too
    model = PowerModel(servo_hold_W=0.7)
    coef, hold = energy_module._coef_table(seg, len(seg), model)
    for k, ld in enumerate(seg):
        np.testing.assert_array_equal(coef[k], ld.coefficients(model))
        want = [model.servo_hold_W if g in SERVO_GROUPS and getattr(ld, f) else 0.0
                for g, f in enumerate(GROUP_NAMES)]
        assert hold[k].tolist() == want
    assert coef.shape == (5, 5, N_FEATURES)


def test_gc_pause_restores_the_collector():
    was = gc.isenabled()
    try:
        gc.enable()
        with _gc_paused():
            assert not gc.isenabled()
        assert gc.isenabled()
        with pytest.raises(RuntimeError), _gc_paused():
            raise RuntimeError("inside")
        assert gc.isenabled()
        gc.disable()
        with _gc_paused():
            pass
        assert not gc.isenabled()  # left off, as it was
    finally:
        (gc.enable if was else gc.disable)()
