"""Decoding a trained policy, and the ``rl-ppo`` entry point of the solver registry.

The policy reads the node features (x, y, shape, heading) and, when its config has
``cost_bias`` (the shipped ``rl-ppo``), the problem's cost matrix too: the arc costs from the
current tile, normalised, enter the pointer logits. The ``pure`` variant (``rl-ppo-pure``)
reads the node features only. Every tour it proposes is scored with the problem's own cost
matrix and the cheapest is kept, so any matrix with features works, and any tile count (the
networks are recurrent over the nodes).

decode:
* ``"greedy"``: one greedy tour from the fixed start, or, with no fixed start, from the first
  tile in canonical order (the bottom-left corner row).
* ``"sample"``: that greedy tour plus ``samples`` sampled tours (from the fixed start, else
  from start tiles drawn at random; drawn from softmax(logits / ``temperature``)), the
  cheapest kept.
* ``"multistart"``: one greedy tour from every tile when the start is free (only the fixed
  start otherwise), the cheapest kept.

augment: run the chosen decoding on each of the 4 quarter turns of the tileset (positions
and headings turned together; never mirrored), so ``samples`` is per turn.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..problem import Problem
from ..result import Outcome, Status

DECODES = ("greedy", "sample", "multistart")
_BATCH_ENTRIES = 64_000  # rollouts x nodes per forward pass (bounds memory)
_CACHE: dict[tuple, tuple] = {}


def load_policy(path: str | Path):
    """(config, policy in eval mode) from a checkpoint, cached by path, size and mtime."""
    from . import checkpoint

    path = Path(path)
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    except OSError:
        key = None
    if key is not None and key in _CACHE:
        return _CACHE[key]
    cfg, policy, _, _ = checkpoint.load_models(path)
    policy.eval()
    if key is not None:
        _CACHE.clear()
        _CACHE[key] = (cfg, policy)
    return cfg, policy


def decode_tours(policy, features: np.ndarray, cost: np.ndarray, closed: bool,
                 start: int | None, *, decode: str = "sample", samples: int = 64,
                 augment: bool = True, temperature: float = 1.0, rng: np.random.Generator,
                 deadline: float | None = None) -> tuple[np.ndarray, float, int, bool]:
    """Best tour found: (order in problem indices, its cost, rollouts run, stopped early)."""
    import torch

    from .features import encode, normalise_cost, rotate

    n = len(cost)
    cost = np.asarray(cost, dtype=float)
    gen = torch.Generator().manual_seed(int(rng.integers(2**62)))
    base = normalise_cost(cost)
    jobs = []  # (x, canonical costs, order, starts, greedy); greedy jobs of every turn first
    for k in (range(4) if augment else range(1)):
        x, order = encode(rotate(features, k), closed)
        cin = torch.from_numpy(np.ascontiguousarray(base[np.ix_(order, order)]))
        pos = np.empty(n, dtype=np.int64)
        pos[order] = np.arange(n)
        if start is not None:
            firsts = np.array([pos[start]])
        elif decode == "multistart":
            firsts = np.arange(n)
        else:
            firsts = np.array([0])
        jobs.append((x, cin, order, firsts, True))
    if decode == "sample":
        for x, cin, order, _, _ in list(jobs):
            pos = np.empty(n, dtype=np.int64)
            pos[order] = np.arange(n)
            firsts = (np.full(samples, pos[start]) if start is not None
                      else rng.integers(n, size=samples))
            jobs.append((x, cin, order, firsts, False))
    best_order, best_cost, count, stopped = None, math.inf, 0, False
    chunk = max(1, _BATCH_ENTRIES // max(n, 1))
    with torch.no_grad():
        for x, cin, order, firsts, greedy in jobs:
            for lo in range(0, len(firsts), chunk):
                if deadline is not None and best_order is not None and \
                        time.perf_counter() > deadline:
                    stopped = True
                    break
                s = torch.from_numpy(np.ascontiguousarray(firsts[lo:lo + chunk]))
                xb = torch.from_numpy(x).unsqueeze(0).expand(len(s), -1, -1)
                tours, _, _ = policy(xb, s, cost=cin, greedy=greedy, generator=gen,
                                     temperature=temperature)
                t = order[tours.numpy()]
                c = cost[t[:, :-1], t[:, 1:]].sum(1)
                if closed:
                    c = c + cost[t[:, -1], t[:, 0]]
                i = int(np.argmin(c))
                count += len(t)
                if c[i] < best_cost:
                    best_cost, best_order = float(c[i]), t[i]
    assert best_order is not None
    return best_order, best_cost, count, stopped


def rl_ppo(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
           decode: str = "sample", samples: int = 64, augment: bool = True,
           temperature: float = 1.0, weights: str | None = None,
           threads: int = 1) -> Outcome:
    """Registry entry point: decode the policy in ``weights`` (default: the shipped file)."""
    import torch

    from .checkpoint import DEFAULT_WEIGHTS

    path = Path(weights) if weights is not None else DEFAULT_WEIGHTS
    t0 = time.perf_counter()
    _, policy = load_policy(path)
    deadline = None if time_limit is None else t0 + float(time_limit)
    old = torch.get_num_threads()
    torch.set_num_threads(int(threads))
    try:
        order, cost, count, stopped = decode_tours(
            policy, np.asarray(problem.features), problem.cost, problem.closed, problem.start,
            decode=decode, samples=int(samples), augment=bool(augment),
            temperature=float(temperature), rng=rng, deadline=deadline)
    finally:
        torch.set_num_threads(old)
    turns = "4 quarter turns" if augment else "no augmentation"
    msg = (f"policy's own tour: cost {cost:.6g}, best of {count} rollout(s) "
           f"(decode={decode}, {turns}, weights {path.name})")
    if stopped:
        msg += "; stopped by the time limit"
    return Outcome(tuple(int(v) for v in order),
                   Status.TIME_LIMIT if stopped else Status.FEASIBLE, message=msg)


PURE_WEIGHTS_NAME = "rl_ppo_pure.pt"


def rl_ppo_pure(problem: Problem, *, init=None, time_limit=None, rng: np.random.Generator,
                decode: str = "greedy", samples: int = 64, augment: bool = False,
                temperature: float = 1.0, weights: str | None = None,
                threads: int = 1) -> Outcome:
    """Registry entry point of ``rl-ppo-pure``: the paper's network as written (config
    variant ``pure``), decoded greedily by default, weights ``weights/rl_ppo_pure.pt``."""
    from .checkpoint import WEIGHTS_DIR

    path = weights if weights is not None else str(WEIGHTS_DIR / PURE_WEIGHTS_NAME)
    return rl_ppo(problem, init=init, time_limit=time_limit, rng=rng, decode=decode,
                  samples=samples, augment=augment, temperature=temperature, weights=path,
                  threads=threads)
