"""The optimal control problem of a list of phase specs, in casadi (Opti + IPOPT, multiple
shooting): the transcription, the solve and the realised pieces.

Each phase of a segment is one *stage*: its axes (the same as ruckig's, see
:mod:`trajectories.profile`) are triple integrators ``p' = v, v' = a, a' = u`` with the jerk
``u`` constant over each of ``N`` equal intervals of length ``T_s / N``. States at every node
are decision variables and the intervals are joined by the exact constant-jerk transition
(multiple shooting), so the solution *is* a piecewise-constant-jerk profile, realised without
further discretisation error. Bounds: ``|v|`` at nodes and interval midpoints, ``|a|`` at
nodes (linear in between, hence everywhere), ``|u|``.

Objectives:

- ``time``: minimise ``sum T_s``; on a grid the switching instants cannot be placed exactly,
  so it is slightly above ruckig's optimum (about 0.2 % at N = 50, well inside 1 %).
- ``energy``: minimise the power model of :mod:`trajectories.power` (``|v|`` and
  ``max(0, a v)`` smoothed by a tiny epsilon; interval integrals by Simpson's rule) plus
  ``P_idle * sum T_s``, either at a fixed total duration (``duration``: the point of the
  time-energy curve at that T) or under a duration budget ``sum T_s <= budget``
  (the epsilon-constraint form, whose optimum is non-increasing as the budget grows).
  Sequential stages share the total time as the optimiser sees fit.

The energy reported with every result is recomputed exactly from the realised profile.
Segment-level entry points (poses in, a trade-off curve, the realisation that
``build_trajectory`` uses) are in :mod:`trajectories.ocp`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from trajectories.errors import TrajectoryError
from trajectories.power import N_FEATURES
from trajectories.profile import PhaseSpec, RuckigPlanner
from trajectories.sample import Track

DEFAULT_NODES = 50


@dataclass(frozen=True, eq=False)
class OcpResult:
    """One solved segment.

    ``duration`` = sum of ``stage_durations`` [s] (one per phase, 0 where a phase has nothing to
    move); ``energy_J`` the exact power-model energy of the realised profile including idle;
    ``ruckig_duration`` the time-optimal duration for comparison. ``stage_pieces`` holds, per
    stage, the ``(5, N + 1)`` axis pieces (see :mod:`trajectories.profile`).
    """

    objective: str
    duration: float
    stage_durations: tuple[float, ...]
    energy_J: float
    ruckig_duration: float
    solve_time_s: float
    iterations: int
    status: str
    stage_pieces: tuple[tuple[np.ndarray, ...], ...]
    kinds: tuple[str, ...]


def _check_nodes(nodes: object) -> int:
    if not isinstance(nodes, int | np.integer) or isinstance(nodes, bool) or nodes < 2:
        raise TrajectoryError(f"nodes must be an integer >= 2, got {nodes!r}")
    return int(nodes)


def _axis_energy(pc: np.ndarray, coef: np.ndarray, duration: float, rate: float) -> float:
    """Exact-model motion energy of one axis from its pieces (trapezoid on a fine grid)."""
    if duration <= 0.0:
        return 0.0
    n = max(int(math.ceil(duration * rate)), 8)
    t = np.linspace(0.0, duration, n + 1)
    _, v, a, _ = Track(*pc).evaluate(t)
    f = (
        coef[0] * np.abs(v)
        + coef[1] * np.maximum(a * v, 0.0)
        + coef[2] * a * a
        + coef[3] * a * np.sign(v)
    )
    return float(np.sum(0.5 * (f[1:] + f[:-1])) * (t[1] - t[0])) + coef[4] * duration


def _guess(
    planner: RuckigPlanner, spec: PhaseSpec, duration: float, nodes: int, where: str
) -> tuple[float, np.ndarray, np.ndarray]:
    """Ruckig profile of the stage stretched to ``duration``, sampled at the nodes."""
    dur, pieces = planner.plan(spec, min_duration=duration, where=where)
    t = np.linspace(0.0, dur, nodes + 1)
    k = len(spec.axes)
    x = np.zeros((3 * k, nodes + 1))
    for i, pc in enumerate(pieces):
        p, v, a, _ = Track(*pc).evaluate(t)
        x[i], x[k + i], x[2 * k + i] = p, v, a
    h = dur / nodes
    u = np.diff(x[2 * k :], axis=1) / h if h > 0 else np.zeros((k, nodes))
    return dur, x, u


def solve_specs(
    specs: list[PhaseSpec],
    *,
    objective: str = "time",
    duration: float | None = None,
    budget: float | None = None,
    coef: np.ndarray | None = None,
    idle_W: float = 0.0,
    nodes: int = DEFAULT_NODES,
    planner: RuckigPlanner | None = None,
    where: str = "",
    energy_rate_hz: float = 400.0,
) -> OcpResult:
    """Solve the OCP of a segment given as phase specs (:func:`profile.phase_specs`).

    ``coef``: (5, 5) power coefficients per group (:meth:`Loads.coefficients`), needed for the
    energy objective and for the reported energy (zeros when None: idle only).
    """
    import casadi as ca  # here, not at the top: 0.15 s to load, and only the OCP needs it

    nodes = _check_nodes(nodes)
    if objective not in ("time", "energy"):
        raise TrajectoryError(f"objective must be 'time' or 'energy', got {objective!r}")
    coef = np.zeros((5, N_FEATURES)) if coef is None else np.asarray(coef, dtype=float)
    planner = planner or RuckigPlanner()
    tmin = [planner.plan(s, where=where)[0] for s in specs]
    t_ruckig = float(sum(tmin))
    if objective == "energy":
        if (duration is None) == (budget is None):
            raise TrajectoryError(f"{where}energy objective needs exactly one of duration, budget")
        target = float(duration if duration is not None else budget)
        if not math.isfinite(target) or target < t_ruckig * (1.0 - 1e-9):
            raise TrajectoryError(
                f"{where}duration {target:.6g} s is below the minimum time {t_ruckig:.6g} s"
            )
    active = [i for i, s in enumerate(specs) if s.axes and tmin[i] > 0.0]
    t0 = time.perf_counter()
    if not active:
        return OcpResult(
            objective,
            0.0,
            tuple(0.0 for _ in specs),
            0.0,
            0.0,
            0.0,
            0,
            "no motion",
            tuple(() for _ in specs),
            tuple(s.kind for s in specs),
        )
    if objective == "energy":
        scale = target / t_ruckig
    else:
        scale = 1.0
    opti = ca.Opti()
    stage_vars = []
    total_T = 0
    cost_energy = 0
    for i in active:
        spec = specs[i]
        k = len(spec.axes)
        lim = np.array([a.limits for a in spec.axes])
        delta = np.array([a.delta for a in spec.axes])
        T = opti.variable()
        X = opti.variable(3 * k, nodes + 1)
        U = opti.variable(k, nodes)
        h = T / nodes
        P, V, A = X[:k, :], X[k : 2 * k, :], X[2 * k :, :]
        opti.subject_to(P[:, 1:] == P[:, :-1] + h * V[:, :-1] + h**2 / 2 * A[:, :-1] + h**3 / 6 * U)
        opti.subject_to(V[:, 1:] == V[:, :-1] + h * A[:, :-1] + h**2 / 2 * U)
        opti.subject_to(A[:, 1:] == A[:, :-1] + h * U)
        opti.subject_to(X[:, 0] == 0)
        opti.subject_to(P[:, -1] == delta)
        opti.subject_to(V[:, -1] == 0)
        opti.subject_to(A[:, -1] == 0)
        vm = ca.repmat(ca.DM(lim[:, 0]), 1, nodes + 1)
        am = ca.repmat(ca.DM(lim[:, 1]), 1, nodes + 1)
        jm = ca.repmat(ca.DM(lim[:, 2]), 1, nodes)
        # v is quadratic on an interval: bounding it at both ends and the midpoint by
        # v_max - j_max h^2 / 32 bounds it everywhere.
        vb = vm - ca.repmat(ca.DM(lim[:, 2]), 1, nodes + 1) * h**2 / 32
        opti.subject_to(ca.vec(V - vb) <= 0)
        opti.subject_to(ca.vec(V + vb) >= 0)
        opti.subject_to(opti.bounded(-am, A, am))
        opti.subject_to(opti.bounded(-jm, U, jm))
        Vmid = V[:, :-1] + h / 2 * A[:, :-1] + h**2 / 8 * U
        opti.subject_to(ca.vec(Vmid - vb[:, :-1]) <= 0)
        opti.subject_to(ca.vec(Vmid + vb[:, :-1]) >= 0)
        opti.subject_to(T >= 0.2 * tmin[i])
        if objective == "energy":
            Amid = A[:, :-1] + h / 2 * U
            for r, ax in enumerate(spec.axes):
                c = coef[ax.group]
                if not np.any(c):
                    continue
                ev = 1e-3 * ax.limits[0]
                ep = 1e-3 * ax.limits[0] * ax.limits[1]

                def f(v, a, c=c, ev=ev, ep=ep):
                    av = a * v
                    return (
                        c[0] * ca.sqrt(v * v + ev * ev)
                        + c[1] * 0.5 * (av + ca.sqrt(av * av + ep * ep))
                        + c[2] * a * a
                    )

                fn = f(V[r, :], A[r, :])
                fm = f(Vmid[r, :], Amid[r, :])
                cost_energy += h / 6 * ca.sum2(fn[:-1] + 4 * fm + fn[1:])
                # the time-bound terms (friction copper loss, servo hold); the al sgn(w) term
                # integrates to zero on a motion that does not reverse and is left out
                cost_energy += c[4] * T
        dur_g, xg, ug = _guess(planner, spec, tmin[i] * scale, nodes, where)
        opti.set_initial(T, dur_g)
        opti.set_initial(X, xg)
        opti.set_initial(U, ug)
        stage_vars.append((i, T, X, U, k))
        total_T = total_T + T
    if objective == "time":
        opti.minimize(total_T)
    else:
        opti.minimize(cost_energy + idle_W * total_T)
        if duration is not None:
            opti.subject_to(total_T == target)
        else:
            opti.subject_to(total_T <= target)
    opti.solver(
        "ipopt",
        {"print_time": False, "ipopt.sb": "yes"},
        {"print_level": 0, "max_iter": 1000, "tol": 1e-9, "acceptable_tol": 1e-7},
    )
    try:
        sol = opti.solve()
        stats = sol.stats()
        val = sol.value
    except RuntimeError as exc:
        stats = opti.stats()
        msg = stats.get("return_status", str(exc).splitlines()[0] if str(exc) else "failed")
        raise TrajectoryError(f"{where}casadi/IPOPT failed: {msg}") from None
    solve_s = time.perf_counter() - t0
    stage_T = [0.0] * len(specs)
    stage_pieces: list[tuple[np.ndarray, ...]] = [() for _ in specs]
    e_motion = 0.0
    for i, T, X, U, k in stage_vars:
        Tv = float(val(T))
        Xv = np.asarray(val(X)).reshape(3 * k, nodes + 1)
        Uv = np.asarray(val(U)).reshape(k, nodes)
        h = Tv / nodes
        pcs = []
        for r, ax in enumerate(specs[i].axes):
            pc = np.empty((5, nodes + 1))
            pc[0, :-1] = np.arange(nodes) * h
            pc[1, :-1] = Xv[r, :-1]
            pc[2, :-1] = Xv[k + r, :-1]
            pc[3, :-1] = Xv[2 * k + r, :-1]
            pc[4, :-1] = Uv[r]
            pc[:, -1] = (Tv, ax.delta, 0.0, 0.0, 0.0)
            pcs.append(pc)
            e_motion += _axis_energy(pc, coef[ax.group], Tv, energy_rate_hz)
        stage_T[i] = Tv
        stage_pieces[i] = tuple(pcs)
    total = float(sum(stage_T))
    return OcpResult(
        objective=objective,
        duration=total,
        stage_durations=tuple(stage_T),
        energy_J=e_motion + idle_W * total,
        ruckig_duration=t_ruckig,
        solve_time_s=solve_s,
        iterations=int(stats.get("iter_count", -1)),
        status=str(stats.get("return_status", "")),
        stage_pieces=tuple(stage_pieces),
        kinds=tuple(s.kind for s in specs),
    )
