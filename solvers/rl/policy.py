"""Actor-critic pointer network (Vinyals et al. 2015; Bello et al. 2016) in torch.

Actor: a linear embedding of each node's inputs, an LSTM encoder over the nodes (in
canonical order), and an LSTM decoder fed the embedding of the last chosen node. Each step
the decoder state queries the encoder outputs with ``glimpses`` attention glimpses, then a
pointer attention gives logits ``C * tanh(u)`` over the nodes; visited nodes are masked, so
no node is ever chosen twice. With ``cost_bias`` (the default; a deviation from Bello, who
had only coordinates) a learned multiple of the arc cost from the current node, normalised by
the instance's mean nearest-neighbour arc, is subtracted from the logits: a nearest-neighbour
prior that the policy learns to weigh and to overrule, which is what makes the policy learn
within the few thousand batches these CPUs allow. The first node is always given (a fixed
start, or a start tile chosen by the caller), so a tour of n nodes takes n - 1 decisions.

Critic: the same kind of encoder (its own weights), ``glimpses`` process steps of attention
from the encoder's last state, and a two-layer head giving the baseline b(O).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from .config import PPOConfig
from .features import IN_DIM

_MASKED = -1e4  # logit of a visited node: probability exactly 0 after softmax in float32


class Attention(nn.Module):
    """Bello's A(ref, q): scores ``v . tanh(W_ref ref_i + W_q q)`` (ref projection cached)."""

    def __init__(self, hidden: int):
        super().__init__()
        self.w_ref = nn.Linear(hidden, hidden, bias=False)
        self.w_q = nn.Linear(hidden, hidden)
        self.v = nn.Parameter(torch.empty(hidden).uniform_(-1 / math.sqrt(hidden),
                                                           1 / math.sqrt(hidden)))

    def project(self, ref: torch.Tensor) -> torch.Tensor:
        return self.w_ref(ref)

    def scores(self, ref_proj: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        return torch.tanh(ref_proj + self.w_q(q).unsqueeze(1)) @ self.v


class Encoder(nn.Module):
    """Node embedding and an LSTM over the nodes: (embeddings, outputs, final (h, c))."""

    def __init__(self, embed: int, hidden: int):
        super().__init__()
        self.embed = nn.Linear(IN_DIM, embed)
        self.lstm = nn.LSTM(embed, hidden, batch_first=True)

    def forward(self, x: torch.Tensor):
        e = self.embed(x)
        ref, (h, c) = self.lstm(e)
        return e, ref, (h[0], c[0])


def _glimpse(att: Attention, ref: torch.Tensor, q: torch.Tensor,
             mask: torch.Tensor | None) -> torch.Tensor:
    proj = att.project(ref)
    s = att.scores(proj, q)
    if mask is not None:
        s = s.masked_fill(mask, _MASKED)
    p = torch.softmax(s, dim=-1)
    return torch.einsum("bn,bnh->bh", p, proj)


class PointerPolicy(nn.Module):
    """The actor p_theta(pi | O)."""

    def __init__(self, cfg: PPOConfig):
        super().__init__()
        self.cfg = cfg
        self.encoder = Encoder(cfg.embed, cfg.hidden)
        self.decoder = nn.LSTMCell(cfg.embed, cfg.hidden)
        self.glimpse = Attention(cfg.hidden)
        self.pointer = Attention(cfg.hidden)
        if cfg.cost_bias:
            self.cost_weight_log = nn.Parameter(torch.tensor(math.log(3.0)))

    def forward(self, x: torch.Tensor, start: torch.Tensor, *,
                cost: torch.Tensor | None = None, inst: torch.Tensor | None = None,
                actions: torch.Tensor | None = None, greedy: bool = False,
                generator: torch.Generator | None = None, temperature: float = 1.0):
        """Decode (or, given ``actions``, evaluate) tours.

        x: (B, n, IN_DIM) inputs; start: (B,) first node of each tour.
        cost: normalised arc costs (``features.normalise_cost``), (n, n) shared by the batch
            or (I, n, n) with ``inst`` (B,) naming each rollout's matrix (default: its row);
            required when the config has ``cost_bias``.
        actions: (B, n) tours to evaluate (teacher forcing), first column == start.
        temperature: sampling draws from softmax(logits / temperature) (the returned
            log-probabilities are those of the policy itself, temperature 1).
        Returns tours (B, n), log-probabilities (B, n - 1) of the n - 1 decisions and their
        entropies (B, n - 1).
        """
        b, n, _ = x.shape
        emb, ref, (h, c) = self.encoder(x)
        g_proj = self.glimpse.project(ref)
        p_proj = self.pointer.project(ref)
        rows = torch.arange(b, device=x.device)
        visited = torch.zeros(b, n, dtype=torch.bool, device=x.device)
        cur = start.to(x.device).long()
        visited[rows, cur] = True
        tours = [cur]
        logps, ents = [], []
        clip = self.cfg.tanh_clip
        bias = self.cfg.cost_bias
        if bias:
            if cost is None:
                raise ValueError("this policy has cost_bias: pass the normalised cost matrix")
            cost = cost.to(x.device)
            if cost.dim() == 3 and inst is None:
                inst = rows
            weight = self.cost_weight_log.exp()
        for t in range(1, n):
            h, c = self.decoder(emb[rows, cur], (h, c))
            q = h
            for _ in range(self.cfg.glimpses):
                s = self.glimpse.scores(g_proj, q).masked_fill(visited, _MASKED)
                q = torch.einsum("bn,bnh->bh", torch.softmax(s, dim=-1), g_proj)
            logits = clip * torch.tanh(self.pointer.scores(p_proj, q))
            if bias:
                arc = cost[cur] if cost.dim() == 2 else cost[inst, cur]
                logits = logits - weight * arc
            logits = logits.masked_fill(visited, _MASKED)
            logp_all = torch.log_softmax(logits, dim=-1)
            if actions is not None:
                nxt = actions[:, t].to(x.device).long()
            elif greedy:
                nxt = logp_all.argmax(dim=-1)
            else:
                probs = logp_all.exp() if temperature == 1.0 else torch.softmax(
                    logits / temperature, dim=-1)
                nxt = torch.multinomial(probs, 1, generator=generator).squeeze(1)
            logps.append(logp_all[rows, nxt])
            ents.append(-(logp_all.exp() * logp_all).sum(-1))
            visited = visited.clone()
            visited[rows, nxt] = True
            tours.append(nxt)
            cur = nxt
        tour = torch.stack(tours, dim=1)
        if n == 1:
            empty = x.new_zeros(b, 0)
            return tour, empty, empty
        return tour, torch.stack(logps, dim=1), torch.stack(ents, dim=1)


class Critic(nn.Module):
    """The baseline b(O): encoder, process glimpses, two-layer head."""

    def __init__(self, cfg: PPOConfig):
        super().__init__()
        self.cfg = cfg
        self.encoder = Encoder(cfg.embed, cfg.hidden)
        self.process = Attention(cfg.hidden)
        self.head = nn.Sequential(nn.Linear(cfg.hidden, cfg.hidden), nn.ReLU(),
                                  nn.Linear(cfg.hidden, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        _, ref, (h, _) = self.encoder(x)
        q = h
        for _ in range(self.cfg.glimpses):
            q = _glimpse(self.process, ref, q, None)
        return self.head(q).squeeze(-1)
