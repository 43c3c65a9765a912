"""Rollouts, advantages and the PPO update of the paper's Eqs. 8 and 9.

Reward r(pi | O) = -L(pi | O), the tour energy read from the instance's own cost matrix
(closed tour: Eq. 5 with the closing arc; open path: without it).

Advantage A = r(pi | O) - b(O) with, by ``PPOConfig.baseline``:

* ``"shared"`` (default): b(O) is the mean reward of the ``group`` rollouts drawn for the same
  tileset from different start tiles (a shared multi-start baseline, as POMO); the rewards are
  taken relative to that mean, so tilesets of any energy scale weigh the same.
* ``"critic"``: b(O) is the critic's estimate, as in the paper.

Either way the critic is trained by the mean-squared error of Eq. 9 against the reward per
tile (-L / n; ``critic_target="per_tile"``) or the reward r(pi | O) = -L itself
(``critic_target="reward"``, the paper's Eq. 9 as written). Advantages are divided by
their standard deviation over the batch. The policy loss is PPO's clipped surrogate on the
per-decision probability ratio ``p_theta(a_t | o_t) / p_theta_old(a_t | o_t)`` with the
tour's advantage for every decision, optimised for ``epochs`` passes of ``minibatch``
rollouts over each batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from .config import PPOConfig
from .features import encode, normalise_cost, rotate
from .policy import Critic, PointerPolicy


def tour_costs(cost: torch.Tensor, tours: torch.Tensor, closed: torch.Tensor) -> torch.Tensor:
    """(B,) cost of each tour under its (B, n, n) matrix; the closing arc where ``closed``."""
    b = tours.shape[0]
    rows = torch.arange(b, device=tours.device).unsqueeze(1)
    total = cost[rows, tours[:, :-1], tours[:, 1:]].sum(1)
    back = cost[rows[:, 0], tours[:, -1], tours[:, 0]]
    return total + back * closed.to(back.dtype)


@dataclass
class Prepared:
    """Instances in the policy's canonical order: inputs, matrices, node maps."""

    x: torch.Tensor  # (I, n, IN_DIM)
    cost: torch.Tensor  # (I, n, n), canonical indices
    cost_in: torch.Tensor  # (I, n, n) the policy's normalised costs, canonical indices
    closed: torch.Tensor  # (I,) bool
    order: np.ndarray  # (I, n): canonical position -> problem node


def prepare(features: np.ndarray, costs: np.ndarray, closed: np.ndarray,
            rotations: np.ndarray, device: torch.device | str = "cpu") -> Prepared:
    """Encode a batch of same-size instances (features (I, n, d), costs (I, n, n))."""
    xs, cs, orders = [], [], []
    for f, c, cl, k in zip(features, costs, closed, rotations, strict=True):
        x, order = encode(rotate(f, int(k)), bool(cl))
        xs.append(x)
        cs.append(np.asarray(c)[np.ix_(order, order)])
        orders.append(order)
    return Prepared(torch.from_numpy(np.stack(xs)).to(device),
                    torch.as_tensor(np.stack(cs), dtype=torch.float32, device=device),
                    torch.from_numpy(np.stack([normalise_cost(c) for c in cs])).to(device),
                    torch.as_tensor(np.asarray(closed, dtype=bool), device=device),
                    np.stack(orders))


@dataclass
class Rollouts:
    """One batch of rollouts with what the update needs."""

    x: torch.Tensor  # (R, n, IN_DIM)
    cost_in: torch.Tensor  # (I, n, n) normalised costs of the instances
    inst: torch.Tensor  # (R,) each rollout's instance
    start: torch.Tensor  # (R,)
    tours: torch.Tensor  # (R, n)
    logp: torch.Tensor  # (R, n - 1) under the policy that drew them
    cost: torch.Tensor  # (R,)
    adv: torch.Tensor  # (R,)
    target: torch.Tensor  # (R,) critic target: reward per tile, or the reward
    value: torch.Tensor  # (R,) critic estimate when drawn

    def __len__(self) -> int:
        return int(self.tours.shape[0])


def group_starts(n: int, group: int, fixed: int | None, rng: np.random.Generator) -> np.ndarray:
    """Start tiles of one tileset's rollouts: the fixed start, else distinct random tiles."""
    if fixed is not None:
        return np.full(group, fixed, dtype=np.int64)
    return rng.choice(n, size=group, replace=group > n).astype(np.int64)


@torch.no_grad()
def collect(policy: PointerPolicy, critic: Critic, cfg: PPOConfig, prep: Prepared,
            fixed: list[int | None], rng: np.random.Generator,
            gen: torch.Generator) -> Rollouts:
    """Sample ``cfg.group`` rollouts per instance (fixed starts in canonical indices)."""
    i_count, n = prep.x.shape[:2]
    g = cfg.group
    starts = np.concatenate([group_starts(n, g, fixed[i], rng) for i in range(i_count)])
    dev = prep.x.device
    x = prep.x.repeat_interleave(g, dim=0)
    start = torch.from_numpy(starts).to(dev)
    inst = torch.arange(i_count, device=dev).repeat_interleave(g)
    tours, logp, _ = policy(x, start, cost=prep.cost_in, inst=inst, generator=gen)
    cost = tour_costs(prep.cost.repeat_interleave(g, dim=0), tours,
                      prep.closed.repeat_interleave(g))
    value = critic(x)
    target = -cost / n if cfg.critic_target == "per_tile" else -cost
    if cfg.baseline == "shared":
        c = cost.view(i_count, g)
        mean = c.mean(1, keepdim=True)
        adv = ((mean - c) / mean.clamp_min(1e-12)).reshape(-1)
    else:
        adv = target - value
    adv = adv / (adv.std() + 1e-8) if adv.numel() > 1 else adv
    return Rollouts(x, prep.cost_in, inst, start, tours, logp, cost, adv, target, value)


def ppo_loss(policy: PointerPolicy, critic: Critic, ro: Rollouts, idx: torch.Tensor,
             cfg: PPOConfig) -> tuple[torch.Tensor, dict[str, float]]:
    """Clipped surrogate (Eq. 8) + critic MSE (Eq. 9) - entropy bonus on rollouts ``idx``."""
    _, logp, ent = policy(ro.x[idx], ro.start[idx], cost=ro.cost_in, inst=ro.inst[idx],
                          actions=ro.tours[idx])
    ratio = torch.exp(logp - ro.logp[idx])
    a = ro.adv[idx].unsqueeze(1)
    surr = torch.minimum(ratio * a, torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * a)
    loss_pi = -surr.mean()
    loss_v = torch.mean((critic(ro.x[idx]) - ro.target[idx]) ** 2)
    entropy = ent.mean() if ent.numel() else logp.new_zeros(())
    loss = loss_pi + cfg.critic_coef * loss_v - cfg.entropy_coef * entropy
    with torch.no_grad():
        clipped = ((ratio - 1).abs() > cfg.clip).float().mean() if ratio.numel() else 0.0
    return loss, {"loss_pi": loss_pi.item(), "loss_v": loss_v.item(),
                  "entropy": float(entropy.detach()), "clip_frac": float(clipped)}


def ppo_update(policy: PointerPolicy, critic: Critic, optimizer: torch.optim.Optimizer,
               ro: Rollouts, cfg: PPOConfig, gen: torch.Generator) -> dict[str, float]:
    """``cfg.epochs`` passes of mini-batch steps over ``ro``; the mean of the logged terms."""
    policy.train()
    critic.train()
    logs: dict[str, list[float]] = {}
    r = len(ro)
    for _ in range(cfg.epochs):
        perm = torch.randperm(r, generator=gen).to(ro.x.device)
        for lo in range(0, r, cfg.minibatch):
            idx = perm[lo:lo + cfg.minibatch]
            loss, parts = ppo_loss(policy, critic, ro, idx, cfg)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), cfg.max_grad_norm)
            torch.nn.utils.clip_grad_norm_(critic.parameters(), cfg.max_grad_norm)
            optimizer.step()
            for k, v in parts.items():
                logs.setdefault(k, []).append(v)
    return {k: float(np.mean(v)) for k, v in logs.items()}
