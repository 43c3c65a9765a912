"""Time-optimal rest-to-rest phases in batches: the profiles of many phases at once, in numpy.

What :class:`trajectories.profile.RuckigPlanner` computes phase by phase (one ruckig call
each), for whole arrays of phases. A time-optimal rest-to-rest profile of one axis under
``(v, a, j)`` is symmetric, seven pieces of constant jerk ``+j, 0, -j, 0, -j, 0, +j`` lasting
``t_j, t_a, t_j, t_v, t_j, t_a, t_j`` (the times of :func:`profile_times`, the same closed
form :mod:`trajectories.closed_form` prices with). A phase moving several axes is
phase-synchronised as ruckig does it (``Synchronization.Phase``): the axis that needs the
longest (the lead) gets its time-optimal profile, every other axis the lead's profile scaled
by its share of the displacement. Where a scaled copy would break that axis's own bounds
ruckig synchronises in time instead, a profile this module does not compute: those phases are
flagged (``exact`` False) and the caller plans them with ruckig.

Pieces come in the format of :mod:`trajectories.profile`: per axis a ``(5, m)`` array (rows:
start local to the phase, p, v, a, jerk; the last column the hold at the goal), zero-length
pieces left out.
"""

from __future__ import annotations

import math

import numpy as np

#: Relative slack on a scaled copy's bounds before the phase counts as time-synchronised.
SYNC_TOL = 1e-9


def cruise_times(v: float, a: float, j: float) -> tuple[float, float, float]:
    """``(t_j, t_a, T1)`` of the speed-up to the cruise rate ``v``: ``T1 = 2 t_j + t_a``."""
    if v * j >= a * a:
        tj, ta = a / j, v / a - a / j
    else:
        tj, ta = math.sqrt(v / j), 0.0
    return tj, ta, 2.0 * tj + ta


def short_times(ds: np.ndarray, a: float, j: float) -> tuple[np.ndarray, np.ndarray]:
    """``(t_j, t_a)`` of profiles too short to cruise (``ds < v T1``): the acceleration bound
    reached (``ds >= 2 a^3 / j^2``) or not."""
    reach_a = ds >= 2.0 * a**3 / j**2
    tj_a = a / j
    tj = np.where(reach_a, tj_a, np.cbrt(ds / (2.0 * j)))
    ta = 0.5 * (-3.0 * tj_a + np.sqrt(np.maximum(tj_a * tj_a + 4.0 * ds / a, 0.0)))
    return tj, np.where(reach_a, np.maximum(ta, 0.0), 0.0)


def profile_times(
    distance: np.ndarray, v: float, a: float, j: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_j, t_a, t_v)`` of time-optimal rest-to-rest profiles over ``|distance|`` (1-D)
    under ``(v, a, j)``: the duration is ``4 t_j + 2 t_a + t_v``; zero distance gives zeros."""
    d = np.abs(np.asarray(distance, dtype=float))
    tj_c, ta_c, t1 = cruise_times(v, a, j)
    tj = np.full(d.shape, tj_c)
    ta = np.full(d.shape, ta_c)
    tv = d / v - t1
    short = np.flatnonzero(d < v * t1)
    if short.size:
        tj[short], ta[short] = short_times(d[short], a, j)
        tv[short] = 0.0
    return tj, ta, tv


_JERK_SIGN = np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])


def unit_pieces(dt: np.ndarray, jerk: np.ndarray) -> np.ndarray:
    """(m, 5, 8): pieces of m positive profiles (rows: start, p, v, a, jerk) from their
    lengths ``dt`` (m, 7) and jerks ``jerk`` (m, 7); column 7 is the state at the end. A
    piece of zero length leaves the state exactly as it is."""
    m = dt.shape[0]
    out = np.empty((5, 8, m))
    t = p = v = a = np.zeros(m)
    for i in range(7):
        out[0, i], out[1, i], out[2, i], out[3, i] = t, p, v, a
        h, jj = dt[:, i], jerk[:, i]
        p = p + h * (v + h * (0.5 * a + jj * h / 6.0))
        v = v + h * (a + 0.5 * jj * h)
        a = a + jj * h
        t = t + h
    out[0, 7], out[1, 7], out[2, 7], out[3, 7] = t, p, v, a
    out[4, :7] = jerk.T
    out[4, 7] = 0.0
    return out.transpose(2, 0, 1)


def plan_phases(deltas: np.ndarray, limits: np.ndarray) -> dict[str, np.ndarray]:
    """Phase-synchronised time-optimal profiles of m phases moving k axes.

    ``deltas`` (m, k): signed displacement per axis (0 where it stays); ``limits`` (k, 3):
    ``(v, a, j)`` per axis. Returns arrays: ``duration`` (m,), ``scale`` (m, k) (each axis is
    ``scale`` times the unit profile), ``pieces`` (m, 5, 8) the unit profile (its
    ``n_pieces`` (m,) pieces of positive length, then the hold at the end, at rest), and
    ``exact`` (m,) False where ruckig would synchronise in time (see the module docs).
    """
    dl = np.asarray(deltas, dtype=float)
    m, k = dl.shape
    lim = np.asarray(limits, dtype=float).reshape(k, 3)
    mag = np.abs(dl)
    tj, ta, tv = np.empty((m, k)), np.empty((m, k)), np.empty((m, k))
    for i in range(k):
        tj[:, i], ta[:, i], tv[:, i] = profile_times(mag[:, i], *lim[i])
    times = 4.0 * tj + 2.0 * ta + tv
    lead = np.argmax(times, axis=1)
    rows = np.arange(m)
    d_lead = mag[rows, lead]
    jerk = lim[lead, 2]
    tjl, tal, tvl = tj[rows, lead], ta[rows, lead], tv[rows, lead]
    dt = np.stack([tjl, tal, tjl, tvl, tjl, tal, tjl], axis=1)
    # without a constant-acceleration or cruise piece ruckig keeps the two jerk-down pieces as
    # one (jerk -j for 2 t_j); so do the pieces here
    merge = (tal <= 0.0) & (tvl <= 0.0)
    dt[merge, 2] *= 2.0
    dt[merge, 4] = 0.0
    # pieces of positive length first, in order (the others, of zero length, after them)
    drop = dt <= 0.0
    order = np.argsort(drop, axis=1, kind="stable")
    n_pieces = 7 - drop.sum(axis=1)
    dt = np.take_along_axis(dt, order, axis=1)
    jk = np.where(np.take_along_axis(drop, order, axis=1), 0.0,
                  _JERK_SIGN[order] * jerk[:, None])
    pieces = unit_pieces(dt, jk)
    # the hold at the end and after it: at rest
    after = np.arange(8)[None, :] >= n_pieces[:, None]
    pieces[:, 2, :][after] = 0.0
    pieces[:, 3, :][after] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(d_lead[:, None] > 0.0, dl / d_lead[:, None], 0.0)
    # a scaled copy keeps its axis inside its own bounds? (peak rate, acceleration, jerk)
    a_peak = jerk * tjl
    peaks = np.stack([a_peak * (tjl + tal), a_peak, jerk], axis=1)
    share = np.abs(scale)[:, :, None] * peaks[:, None, :]
    exact = np.all(share <= lim[None, :, :] * (1.0 + SYNC_TOL), axis=(1, 2))
    return {"duration": times[rows, lead], "scale": scale, "pieces": pieces,
            "n_pieces": n_pieces, "exact": exact}


def continuous_headings(psi: np.ndarray) -> np.ndarray:
    """Each heading moved to the previous one's plus the shortest wrapped turn, in order (as
    :func:`trajectories.profile.continuous_goal` does segment by segment)."""
    out = np.asarray(psi, dtype=float).tolist()
    two_pi = 2.0 * math.pi
    for k in range(1, len(out)):
        prev = out[k - 1]
        out[k] = prev + ((out[k] - prev + math.pi) % two_pi - math.pi)
    return np.array(out)


#: kinds of the phase rows of :func:`chain_phases`: 0..2 the sequential phases, 3 blended
SEQ_ROWS = 3


def chain_phases(
    starts: np.ndarray,
    goals: np.ndarray,
    limits: np.ndarray,
    blended: np.ndarray,
    eps: float,
    runs: tuple[np.ndarray, ...] | None = None,
) -> dict[str, np.ndarray]:
    """The phases of n segments ``starts[i] -> goals[i]`` ((n, 6), continuous headings), in
    order: three (transformation, orientation, translation) for a sequential segment, one for
    a ``blended[i]`` one.

    ``limits`` (5, 3): planar, heading, h1..h3. Returns the arrays of :func:`plan_phases` per
    phase row plus ``segment``, ``kind`` (0..2 sequential, 3 blended), ``q_from``, ``q_to``
    (rows, 6), ``deltas`` (rows, 5) and the DoF entries ``entry_phase``, ``entry_dof`` and
    ``entry_pieces`` (entries, 5, 8): each moving DoF of each phase, its pieces in the first
    ``n_pieces[entry_phase] + 1`` columns.

    ``runs``: (segments, durations, axis pieces (K, 5, c), columns (K,)) of pure translations
    that drive on without stopping (:func:`trajectories.runs.run_pieces`): the phase that
    drives each (a sequential segment's translation, a blended segment's one phase) takes these
    pieces in place of rest-to-rest ones.
    """
    n = starts.shape[0]
    blended = np.asarray(blended, dtype=bool)
    count = np.where(blended, 1, SEQ_ROWS)
    first = np.concatenate(([0], np.cumsum(count)[:-1])).astype(np.int64)
    rows = int(count.sum())
    seg = np.repeat(np.arange(n), count)
    kind = np.arange(rows) - first[seg]
    kind[blended[seg]] = SEQ_ROWS
    q_from = starts[seg].copy()
    q_to = goals[seg].copy()
    # sequential: the shape change first, then the turn, then the straight drive
    tf, orient, tr = (kind == 0), (kind == 1), (kind == 2)
    q_to[tf, 2] = q_from[tf, 2]
    q_to[tf, :2] = q_from[tf, :2]
    q_from[orient, 3:] = goals[seg[orient], 3:]
    q_to[orient, :2] = q_from[orient, :2]
    q_from[tr, 2:] = goals[seg[tr], 2:]
    diff = q_to - q_from
    deltas = np.column_stack([np.hypot(diff[:, 0], diff[:, 1]), diff[:, 2:]])
    deltas[np.abs(deltas) <= eps] = 0.0
    moving = deltas != 0.0
    act = np.flatnonzero(moving.any(axis=1))  # phases that move something
    got = plan_phases(deltas[act], limits)
    out = {"duration": np.zeros(rows), "n_pieces": np.zeros(rows, dtype=np.int64),
           "exact": np.ones(rows, dtype=bool), "scale": np.zeros((rows, 5))}
    for key in out:
        out[key][act] = got[key]
    slot = np.zeros(rows, dtype=np.int64)
    slot[act] = np.arange(act.size)
    unit = got["pieces"]
    if runs is not None and runs[0].size:
        # the phase that drives each: the translation, or a blended segment's one phase
        r_rows = first[runs[0]] + np.where(blended[runs[0]], 0, 2)
        width = max(unit.shape[2], runs[2].shape[2])
        unit = np.concatenate([unit, np.zeros((act.size, 5, width - unit.shape[2]))], axis=2)
        unit[slot[r_rows]] = runs[2]
        out["duration"][r_rows] = runs[1]
        out["n_pieces"][r_rows] = runs[3] - 1
        out["scale"][r_rows, 0] = 1.0
    # DoF entries: x and y from the planar axis (their share of the straight path), psi, h_i
    ph, grp = np.nonzero(moving)
    planar = grp == 0
    length = deltas[ph, 0]
    dof_lists = []
    for dof in (0, 1):
        c = diff[ph, dof]
        keep = planar & (c != 0.0)
        dof_lists.append((ph[keep], np.full(int(keep.sum()), dof), c[keep] / length[keep],
                          grp[keep]))
    rest = ~planar
    dof_lists.append((ph[rest], grp[rest] + 1, np.ones(int(rest.sum())), grp[rest]))
    e_ph = np.concatenate([d[0] for d in dof_lists])
    e_dof = np.concatenate([d[1] for d in dof_lists]).astype(np.int64)
    e_fac = np.concatenate([d[2] for d in dof_lists])
    e_grp = np.concatenate([d[3] for d in dof_lists])
    order = np.lexsort((e_dof, e_ph))
    e_ph, e_dof, e_fac, e_grp = e_ph[order], e_dof[order], e_fac[order], e_grp[order]
    pcs = unit[slot[e_ph]]
    pcs[:, 1:] *= out["scale"][e_ph, e_grp][:, None, None]
    pcs[:, 1:] *= e_fac[:, None, None]
    pcs[:, 1] += q_from[e_ph, e_dof][:, None]
    pcs[np.arange(e_ph.size), 1, out["n_pieces"][e_ph]] = q_to[e_ph, e_dof]
    out.update(segment=seg, kind=kind, q_from=q_from, q_to=q_to, deltas=deltas,
               entry_phase=e_ph, entry_dof=e_dof, entry_pieces=pcs)
    return out
