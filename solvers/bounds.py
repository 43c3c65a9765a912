"""Lower bounds on the optimal tour, for instances too large to solve exactly.

All bounds are computed on the closed-tour form of the problem (``solvers.closed_form``), so
they hold for open paths and fixed starts too.

* ``assignment_bound``: the assignment relaxation (every node one successor, one
  predecessor; subtours allowed), by ``scipy.optimize.linear_sum_assignment``. Any n; weak on
  structured instances (several % below the optimum), tight on random asymmetric ones.
* ``one_tree_bound``: Held and Karp's 1-tree bound with subgradient optimisation of node
  penalties; symmetric costs only; O(n^2) per iteration (n = 1,000: ~20 ms).
* ``subtour_lp_bound``: the subtour-elimination LP relaxation (degree constraints plus DFJ
  cuts), modelled in cvxpy and solved by HiGHS; cuts are separated with Stoer-Wagner
  minimum cuts of the support graph (every phase cut below 2 is added). Strongest (within
  ~1 % of the optimum on energy-like instances); moderate n (a few hundred).

Every bound is valid at any stopping point (an LP stopped before all cuts are in is still a
relaxation). For integer costs the bound is rounded up.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .closed_form import closed_form
from .errors import OptionError
from .problem import Problem

log = logging.getLogger(__name__)


def _round_up_if_integer(matrix: np.ndarray, value: float) -> float:
    if np.array_equal(matrix, np.rint(matrix)):
        return float(math.ceil(value - 1e-6 * max(1.0, abs(value)) ** 0.5 * 1e-3))
    return float(value)


def assignment_bound(matrix: np.ndarray) -> float:
    """Assignment relaxation of the closed tour on ``matrix`` (any n, asymmetric)."""
    from scipy.optimize import linear_sum_assignment

    c = np.array(matrix, dtype=float)
    big = (c.max() + 1.0) * c.shape[0] + 1.0
    np.fill_diagonal(c, big)
    r, k = linear_sum_assignment(c)
    return _round_up_if_integer(matrix, float(c[r, k].sum()))


def _one_tree(w: np.ndarray) -> tuple[float, np.ndarray]:
    """Minimum 1-tree (node 0 special) under weights w: (weight, degrees)."""
    m = w.shape[0]
    deg = np.zeros(m, dtype=np.int64)
    total = 0.0
    if m > 2:
        in_tree = np.zeros(m, dtype=bool)
        in_tree[0] = True
        in_tree[1] = True
        dist = w[1].copy()
        parent = np.full(m, 1)
        dist[in_tree] = np.inf
        for _ in range(m - 2):
            j = int(np.argmin(dist))
            total += dist[j]
            deg[j] += 1
            deg[parent[j]] += 1
            in_tree[j] = True
            dist[j] = np.inf
            closer = (w[j] < dist) & ~in_tree
            dist[closer] = w[j][closer]
            parent[closer] = j
    row = w[0, 1:]
    two = np.argpartition(row, 1)[:2] + 1 if m > 2 else np.array([1])
    total += float(w[0, two].sum())
    deg[0] += len(two)
    deg[two] += 1
    return total, deg


def one_tree_bound(matrix: np.ndarray, *, iterations: int = 300, upper: float | None = None,
                   time_limit: float | None = None) -> float:
    """Held-Karp 1-tree bound of a symmetric ``matrix`` (subgradient on node penalties)."""
    c = np.asarray(matrix, dtype=float)
    if not np.array_equal(c, c.T):
        raise OptionError("one_tree_bound needs a symmetric matrix; use assignment_bound")
    m = c.shape[0]
    if m < 3:
        return float(c[0, 1] + c[1, 0]) if m == 2 else 0.0
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    if upper is None:
        from .construct import nearest_paths

        _, costs = nearest_paths(c, np.array([0]), closed=True)
        upper = float(costs[0])
    pi = np.zeros(m)
    best = -np.inf
    lam = 2.0
    stall = 0
    for _ in range(iterations):
        if deadline is not None and time.perf_counter() >= deadline:
            break
        w = c + pi[:, None] + pi[None, :]
        np.fill_diagonal(w, np.inf)
        tree, deg = _one_tree(w)
        value = tree - 2.0 * pi.sum()
        if value > best + 1e-12 * abs(value):
            best, stall = value, 0
        else:
            stall += 1
            if stall >= 10:
                lam, stall = lam / 2.0, 0
        g = deg - 2
        norm = float((g * g).sum())
        if norm == 0 or lam < 1e-6:
            break
        pi += lam * (upper - value) / norm * g
    return _round_up_if_integer(c, best)


def _stoer_wagner_cuts(y: np.ndarray, limit: float) -> list[np.ndarray]:
    """Node sets S (as index arrays) whose cut weight in symmetric ``y`` is below ``limit``."""
    m = y.shape[0]
    w = y.copy()
    groups: list[list[int]] = [[i] for i in range(m)]
    active = list(range(m))
    found: list[np.ndarray] = []
    while len(active) > 1:
        idx = np.array(active)
        sub = w[np.ix_(idx, idx)]
        added = np.zeros(len(idx), dtype=bool)
        conn = np.zeros(len(idx))
        prev = last = -1
        for _ in range(len(idx)):
            cand = np.where(added, -np.inf, conn)
            k = int(np.argmax(cand))
            added[k] = True
            prev, last = last, k
            conn += sub[k]
        cut = conn[last] - sub[last, last]
        s, t = idx[prev], idx[last]
        if cut < limit:
            found.append(np.array(sorted(groups[t])))
        groups[s].extend(groups[t])
        w[s, :] += w[t, :]
        w[:, s] += w[:, t]
        w[s, s] = 0.0
        active.remove(t)
    return found


def subtour_lp_bound(matrix: np.ndarray, *, time_limit: float | None = None,
                     max_rounds: int = 200) -> float:
    """Subtour-elimination LP bound of the closed tour on ``matrix`` (cvxpy + HiGHS).

    Symmetric matrices use the undirected model (one variable per edge, degree 2, cuts
    ``x(delta(S)) >= 2``); others the directed one (out- and in-degree 1, ``x(S, V-S) >= 1``).
    """
    import cvxpy as cp
    import scipy.sparse as sp

    from ._quiet import silence_stdout

    c = np.asarray(matrix, dtype=float)
    m = c.shape[0]
    if m < 3:
        return float(c[0, 1] + c[1, 0]) if m == 2 else 0.0
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    sym = bool(np.array_equal(c, c.T))
    if sym:
        ii, jj = np.triu_indices(m, k=1)
    else:
        ii, jj = np.nonzero(~np.eye(m, dtype=bool))
    ne = len(ii)
    cols = np.arange(ne)
    x = cp.Variable(ne)
    if sym:
        inc = sp.csr_matrix((np.ones(2 * ne), (np.r_[ii, jj], np.r_[cols, cols])), shape=(m, ne))
        base = [inc @ x == 2, x >= 0, x <= 1]
        need = 2.0
    else:
        out_m = sp.csr_matrix((np.ones(ne), (ii, cols)), shape=(m, ne))
        in_m = sp.csr_matrix((np.ones(ne), (jj, cols)), shape=(m, ne))
        base = [out_m @ x == 1, in_m @ x == 1, x >= 0, x <= 1]
        need = 1.0
    objective = cp.Minimize(c[ii, jj] @ x)
    solver = "HIGHS" if "HIGHS" in cp.installed_solvers() else None
    cut_rows: list[np.ndarray] = []
    seen: set[bytes] = set()
    best = 0.0
    for _ in range(max_rounds):
        cons = list(base)
        if cut_rows:
            rows = np.concatenate([np.full(len(r), k) for k, r in enumerate(cut_rows)])
            a = sp.csr_matrix((np.ones(len(rows)), (rows, np.concatenate(cut_rows))),
                              shape=(len(cut_rows), ne))
            cons.append(a @ x >= need)
        prob = cp.Problem(objective, cons)
        with silence_stdout():
            prob.solve(solver=solver)
        if prob.status not in ("optimal", "optimal_inaccurate") or x.value is None:
            log.warning("subtour LP: status %s; returning the last bound", prob.status)
            break
        best = max(best, float(prob.value))
        if deadline is not None and time.perf_counter() >= deadline:
            break
        xv = np.clip(x.value, 0.0, None)
        y = np.zeros((m, m))
        y[ii, jj] += xv
        y[jj, ii] += xv
        added = 0
        for s in _stoer_wagner_cuts(y, 2.0 - 1e-6):
            if len(s) == 0 or len(s) == m:
                continue
            if len(s) > m // 2:
                s = np.setdiff1d(np.arange(m), s)
            inside = np.zeros(m, dtype=bool)
            inside[s] = True
            key = np.packbits(inside).tobytes()
            if key in seen:
                continue
            seen.add(key)
            crossing = (inside[ii] != inside[jj]) if sym else (inside[ii] & ~inside[jj])
            cut_rows.append(np.flatnonzero(crossing))
            added += 1
        if not added:
            break
    return _round_up_if_integer(c, best)


def lower_bound(problem: Problem, method: str = "auto", *, time_limit: float | None = None
                ) -> tuple[float, str]:
    """A lower bound on ``problem``'s optimum and the method used.

    method: "lp" (subtour LP), "1tree" (symmetric only), "assignment", or "auto": the LP up to
    150 nodes, else the 1-tree bound when the closed form is symmetric, else the assignment
    bound.
    """
    cf = closed_form(problem)
    if method == "auto":
        method = "lp" if cf.m <= 150 else ("1tree" if cf.symmetric else "assignment")
    if method == "lp":
        return subtour_lp_bound(cf.matrix, time_limit=time_limit), method
    if method == "1tree":
        return one_tree_bound(cf.matrix, time_limit=time_limit), method
    if method == "assignment":
        return assignment_bound(cf.matrix), method
    raise OptionError(f"method: expected 'auto', 'lp', '1tree' or 'assignment', got {method!r}")
