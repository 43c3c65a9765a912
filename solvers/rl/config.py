"""Every hyper-parameter of the RL-PPO policy and its training, with its default."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from ..errors import OptionError

BASELINES = ("shared", "critic")
CRITIC_TARGETS = ("per_tile", "reward")
# The settings that define the network itself; a run fine-tuned from saved weights keeps them.
NETWORK_KEYS = ("embed", "hidden", "tanh_clip", "glimpses", "cost_bias")


@dataclass(frozen=True)
class PPOConfig:
    """Model and training settings (stored in every checkpoint).

    Model (after Bello et al. 2016):
      embed: width of the linear node embedding.
      hidden: LSTM width of the encoders, the decoder and the attention.
      tanh_clip: C in ``C * tanh(u)`` on the pointer logits (Bello's exploration trick).
      glimpses: glimpse steps before the pointer (decoder) and process steps (critic).
      cost_bias: subtract a learned multiple of the normalised arc cost from the current node
        from the pointer logits (see ``policy``); False gives Bello's pure pointer network.

    Training (PPO, Schulman et al. 2017, as the paper's Eqs. 8 and 9):
      lr: Adam learning rate of actor and critic (the paper's 1e-3).
      minibatch: rollouts per gradient step (the paper's 256).
      instances: tilesets drawn per batch.
      group: rollouts per tileset; each starts from a different tile when the start is free,
        else all from the fixed start (sampled). ``instances * group`` rollouts per batch.
      epochs: PPO epochs over each batch (several gradient steps on the same rollouts).
      clip: epsilon of the clipped surrogate.
      baseline: the b(O) in the advantage r - b(O). ``"shared"``: the mean reward of the
        tileset's ``group`` rollouts (a shared multi-start baseline, Kwon et al. 2020); the
        critic is still trained by Eq. 9 beside it and logged. ``"critic"``: the critic's
        b(O), as the paper.
      critic_target: what the critic regresses on. ``"per_tile"``: the reward per tile
        (-L / n, one scale for every tile count); ``"reward"``: r(pi | O) = -L itself, as
        the paper's Eq. 9.
      critic_coef: weight of the critic's MSE (Eq. 9) in the summed loss.
      entropy_coef: weight of an entropy bonus (0: none).
      max_grad_norm: gradient-norm clip per network.
      open_share: share of tilesets trained as open paths (the rest closed tours).
      fixed_start_share: share of open-path tilesets given a fixed start.
      val_every: batches between validation runs (greedy gap to the caller's baseline).
      checkpoint_every_s: seconds between periodic checkpoints.
      threads: ``torch.set_num_threads`` while training (1: under contention two threads on
        two shared cores can be 5-15x slower than one).
      seed: seeds the model initialisation, the data and the sampling.
    """

    embed: int = 128
    hidden: int = 128
    tanh_clip: float = 10.0
    glimpses: int = 1
    cost_bias: bool = True
    lr: float = 1e-3
    minibatch: int = 256
    instances: int = 32
    group: int = 8
    epochs: int = 3
    clip: float = 0.2
    baseline: str = "shared"
    critic_target: str = "per_tile"
    critic_coef: float = 1.0
    entropy_coef: float = 0.0
    max_grad_norm: float = 1.0
    open_share: float = 0.2
    fixed_start_share: float = 0.5
    val_every: int = 25
    checkpoint_every_s: float = 300.0
    threads: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("embed", "hidden", "minibatch", "instances", "group", "epochs",
                     "val_every", "threads"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise OptionError(f"PPOConfig.{name}: expected a positive integer, got {v!r}")
        if not isinstance(self.glimpses, int) or self.glimpses < 0:
            raise OptionError(f"PPOConfig.glimpses: expected an integer >= 0, got "
                              f"{self.glimpses!r}")
        for name in ("lr", "clip", "tanh_clip", "max_grad_norm", "checkpoint_every_s"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not v > 0:
                raise OptionError(f"PPOConfig.{name}: expected a positive number, got {v!r}")
        for name in ("open_share", "fixed_start_share"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not 0 <= v <= 1:
                raise OptionError(f"PPOConfig.{name}: expected a share in 0..1, got {v!r}")
        if self.baseline not in BASELINES:
            raise OptionError(f"PPOConfig.baseline: expected one of {', '.join(BASELINES)}, "
                              f"got {self.baseline!r}")

        if self.critic_target not in CRITIC_TARGETS:
            raise OptionError(f"PPOConfig.critic_target: expected one of "
                              f"{', '.join(CRITIC_TARGETS)}, got {self.critic_target!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PPOConfig:
        """Build from a dict; unknown keys are an error naming them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise OptionError(f"PPOConfig: unknown setting(s) {', '.join(unknown)}")
        return cls(**data)

    def replace(self, **changes: Any) -> PPOConfig:
        return PPOConfig.from_dict(self.to_dict() | changes)


#: Named variants: the settings each changes from the defaults. ``shipped`` is the policy in
#: ``weights/rl_ppo.pt``; ``pure`` is the paper's network as written (Bello's pointer network
#: on the node features alone, no cost prior; the critic's b(O) as the baseline of Eq. 8; the
#: critic regressed on r(pi | O) as Eq. 9; decoded greedily, see ``infer.rl_ppo_pure``).
VARIANTS: dict[str, dict[str, Any]] = {
    "shipped": {},
    "pure": {"cost_bias": False, "baseline": "critic", "critic_target": "reward"},
}
