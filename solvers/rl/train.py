"""The PPO training loop over batches drawn from a caller-supplied data generator.

``solvers`` knows nothing of robots, so the caller passes ``sample(rng, count, n) ->
(features (count, n, d), costs (count, n, n))``; ``htetran-opt train`` passes random tilesets
of the project's map generator and tiler with the paper's energy matrix. Each batch draws
``cfg.instances`` instances of the curriculum's current size (equal shares of the steps per
size), makes ``cfg.open_share`` of them open paths (some with a fixed start), turns each by a
random quarter turn, collects ``cfg.group`` rollouts per instance and runs the PPO update.
Every ``cfg.val_every`` batches the greedy policy is scored on a fixed validation set against
the caller's reference costs; the best-scoring weights are kept in a ``.best.pt`` file beside
``out``. Checkpoints are written every ``cfg.checkpoint_every_s`` seconds, at the end and on
Ctrl-C; ``resume`` continues from one (weights, optimiser, step, random states).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..errors import OptionError, SolverError
from . import checkpoint
from .config import NETWORK_KEYS, PPOConfig
from .policy import Critic, PointerPolicy
from .ppo import collect, ppo_update, prepare, tour_costs

log = logging.getLogger(__name__)

Sampler = Callable[[np.random.Generator, int, int], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Validation:
    """A fixed validation set: features (V, n, d), costs (V, n, n), reference costs (V,)."""

    features: np.ndarray
    costs: np.ndarray
    reference: np.ndarray
    closed: bool = True
    label: str = "reference"


@dataclass
class TrainReport:
    """What a training run did."""

    step: int
    steps: int
    wall_s: float
    best_gap: float | None
    last_gap: float | None
    out: Path | None
    best_out: Path | None
    history: list[dict[str, float]] = field(default_factory=list)


def best_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.stem + ".best" + (out.suffix or ".pt"))


def curriculum_size(curriculum: Sequence[int], step: int, steps: int) -> int:
    """The tile count at ``step``: equal shares of ``steps`` per entry, in order."""
    k = len(curriculum)
    return int(curriculum[min(k - 1, step * k // max(steps, 1))])


def pick_device(device: str | None) -> torch.device:
    if device is None:
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


@torch.no_grad()
def greedy_costs(policy: PointerPolicy, features: np.ndarray, costs: np.ndarray,
                 closed: bool, device: torch.device | str = "cpu") -> np.ndarray:
    """(V,) cost of the greedy tour from the first tile in canonical order, no rotation."""
    policy.eval()
    v = len(features)
    prep = prepare(features, costs, np.full(v, closed), np.zeros(v, dtype=int), device)
    start = torch.zeros(v, dtype=torch.long, device=prep.x.device)
    tours, _, _ = policy(prep.x, start, cost=prep.cost_in, greedy=True)
    return tour_costs(prep.cost, tours, prep.closed).double().cpu().numpy()


def validation_gap(policy: PointerPolicy, val: Validation, device) -> float:
    c = greedy_costs(policy, val.features, val.costs, val.closed, device)
    return float(np.mean(c / val.reference - 1.0))


def _check_steps(steps: int, curriculum: Sequence[int]) -> None:
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise OptionError(f"steps: expected a positive integer, got {steps!r}")
    if not curriculum or any(not isinstance(n, (int, np.integer)) or n < 4
                             for n in curriculum):
        raise OptionError(f"curriculum: expected tile counts >= 4, got {list(curriculum)!r}")


def _fine_tune_config(cfg: PPOConfig, saved: PPOConfig) -> PPOConfig:
    """``cfg`` with the network settings of a saved policy's config (they fix its shape)."""
    net = saved.to_dict()
    return PPOConfig.from_dict(cfg.to_dict() | {k: net[k] for k in NETWORK_KEYS})


def train(sample: Sampler, *, steps: int, cfg: PPOConfig | None = None,
          curriculum: Sequence[int] = (20,), out: str | Path | None = None,
          resume: str | Path | None = None, init: str | Path | None = None,
          validation: Validation | None = None,
          progress: Callable[[dict[str, Any]], None] | None = None,
          device: str | None = None, threads: int | None = None,
          time_limit_s: float | None = None) -> TrainReport:
    """Train (or resume) a policy for ``steps`` batches in all; returns a ``TrainReport``.

    cfg: the settings of a new run (a resumed run keeps its checkpoint's; ``threads``
    overrides the thread count either way). init: a policy file (shipped weights or a
    checkpoint) a new run starts from: its policy weights and network settings, ``cfg``'s
    training settings, a fresh critic and optimiser (fine-tuning). time_limit_s: stop (with a
    checkpoint) after this many seconds of this call.
    """
    _check_steps(steps, curriculum)
    if resume is not None and init is not None:
        raise OptionError("train: give resume (continue a run) or init (start a new run from "
                          "a policy's weights), not both")
    dev = pick_device(device)
    doc: dict[str, Any] | None = None
    if resume is not None:
        cfg0, policy, critic, doc = checkpoint.load_models(resume, critic=True)
        if "optimizer" not in doc:
            raise SolverError(f"rl-ppo checkpoint {resume}: holds no training state "
                              f"(optimizer, step) to resume from")
        cfg = cfg0
    elif init is not None:
        saved, start, _, _ = checkpoint.load_models(init)
        cfg = _fine_tune_config(cfg or PPOConfig(), saved)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            policy, critic = PointerPolicy(cfg), Critic(cfg)
        policy.load_state_dict(start.state_dict())
    else:
        cfg = cfg or PPOConfig()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            policy, critic = PointerPolicy(cfg), Critic(cfg)
    assert critic is not None
    policy.to(dev)
    critic.to(dev)
    optimizer = torch.optim.Adam(list(policy.parameters()) + list(critic.parameters()),
                                 lr=cfg.lr)
    rng = np.random.default_rng(cfg.seed)
    perm_gen = torch.Generator().manual_seed(cfg.seed)
    sample_gen = torch.Generator(device=dev).manual_seed(cfg.seed + 1)
    step, wall0, best_gap, history = 0, 0.0, None, []
    if doc is not None:
        optimizer.load_state_dict(doc["optimizer"])
        step = int(doc["step"])
        wall0 = float(doc.get("wall_s", 0.0))
        best_gap = doc.get("best_gap")
        history = list(doc.get("history", []))
        rng.bit_generator.state = doc["np_rng"]
        perm_gen.set_state(doc["perm_gen"])
        if dev.type == "cpu":
            sample_gen.set_state(doc["sample_gen"])
    out_path = Path(out) if out is not None else None
    best_out = best_path(out_path) if out_path is not None else None

    def save(path: Path, *, full: bool = True) -> None:
        extra: dict[str, Any] = {"step": step, "steps": steps, "curriculum": list(curriculum),
                                 "wall_s": wall0 + time.perf_counter() - t0,
                                 "best_gap": best_gap, "history": history}
        if full:
            extra |= {"optimizer": optimizer.state_dict(), "np_rng": rng.bit_generator.state,
                      "perm_gen": perm_gen.get_state(),
                      "sample_gen": sample_gen.get_state().cpu()}
        checkpoint.save(path, config=cfg, policy=policy, critic=critic, extra=extra)

    old_threads = torch.get_num_threads()
    torch.set_num_threads(int(threads if threads is not None else cfg.threads))
    t0 = time.perf_counter()
    last_ckpt = t0
    last_gap: float | None = None
    try:
        while step < steps:
            if time_limit_s is not None and time.perf_counter() - t0 >= time_limit_s:
                break
            ts = time.perf_counter()
            n = curriculum_size(curriculum, step, steps)
            feats, costs = sample(rng, cfg.instances, n)
            feats, costs = np.asarray(feats, dtype=float), np.asarray(costs, dtype=float)
            if feats.shape[:2] != (cfg.instances, n) or costs.shape != (cfg.instances, n, n):
                raise SolverError(f"train: sample(rng, {cfg.instances}, {n}) returned features "
                                  f"{feats.shape} and costs {costs.shape}")
            closed = rng.random(cfg.instances) >= cfg.open_share
            starts = [None if c or rng.random() >= cfg.fixed_start_share
                      else int(rng.integers(n)) for c in closed]
            prep = prepare(feats, costs, closed, rng.integers(0, 4, cfg.instances), dev)
            fixed = [None if s is None else int(np.flatnonzero(prep.order[i] == s)[0])
                     for i, s in enumerate(starts)]
            policy.eval()
            critic.eval()
            ro = collect(policy, critic, cfg, prep, fixed, rng, sample_gen)
            stats = ppo_update(policy, critic, optimizer, ro, cfg, perm_gen)
            step += 1
            info: dict[str, Any] = {"step": step, "steps": steps, "n": n,
                                    "cost": float(ro.cost.mean()),
                                    "reward_per_tile": -float(ro.cost.mean()) / n,
                                    "sec_per_step": time.perf_counter() - ts, **stats}
            if validation is not None and (step % cfg.val_every == 0 or step == steps):
                last_gap = validation_gap(policy, validation, dev)
                history.append({"step": step, "n": n, "gap": last_gap,
                                "wall_s": wall0 + time.perf_counter() - t0})
                if best_gap is None or last_gap < best_gap:
                    best_gap = last_gap
                    if best_out is not None:
                        save(best_out, full=False)
            info["gap"] = last_gap
            info["best_gap"] = best_gap
            if progress is not None:
                progress(info)
            if out_path is not None and time.perf_counter() - last_ckpt >= cfg.checkpoint_every_s:
                save(out_path)
                last_ckpt = time.perf_counter()
    except KeyboardInterrupt:
        if out_path is not None:
            save(out_path)
        raise
    finally:
        torch.set_num_threads(old_threads)
    if out_path is not None:
        save(out_path)
    return TrainReport(step, steps, wall0 + time.perf_counter() - t0, best_gap, last_gap,
                       out_path, best_out if best_gap is not None else None, history)
