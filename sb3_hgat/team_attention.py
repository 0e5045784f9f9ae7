"""Attention among a team's agents: the critic's attention over teammates (MAAC's, and G2ANet's
two-stage form) and the actor's message rounds (the paper's communication module), with the
stacked linear layers that run several critics' heads in one batched product."""

from __future__ import annotations

import torch
from torch import nn

from sb3_hgat.hgat import masked_attention


class StackedLinear(nn.Module):
    """``n`` independent linear layers, initialised as ``nn.Linear`` is, applied to ``n`` inputs in
    one batched matmul: (n, R, in) -> (n, R, out). The twin Q heads run through these together,
    half the operations of running them one after the other."""

    def __init__(self, n: int, in_features: int, out_features: int) -> None:
        super().__init__()
        bound = in_features**-0.5
        self.weight = nn.Parameter(torch.empty(n, in_features, out_features).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, 1, out_features).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


def stacked_mlp(n: int, sizes: list[int], activation_fn: type[nn.Module]) -> nn.Sequential:
    """``n`` MLPs of ``sizes`` (no activation after the last layer) as stacked layers."""
    layers: list[nn.Module] = []
    for n_in, n_out in zip(sizes[:-1], sizes[1:]):
        layers += [StackedLinear(n, n_in, n_out), activation_fn()]
    return nn.Sequential(*layers[:-1])


class TeamAttention(nn.Module):
    """Each agent's (embedding, action) code attends over its teammates' codes (never itself), for
    ``n_critics`` critics at once, each with its own weights.

    Teams of ``fused_min_agents`` or more go through torch's fused ``scaled_dot_product_attention``
    (3-5x faster there, measured); smaller ones through the elementwise form, faster for them.
    """

    fused_min_agents = 5

    def __init__(self, dim: int, n_heads: int, n_critics: int = 1) -> None:
        super().__init__()
        if dim % n_heads:
            raise ValueError(f"critic embedding ({dim}) must be divisible by critic_heads ({n_heads})")
        self.n_heads = n_heads
        self.query = StackedLinear(n_critics, dim, dim)
        self.key_value = StackedLinear(n_critics, dim, 2 * dim)

    @staticmethod
    def heard(n: int, mask: torch.Tensor | None, device: torch.device) -> torch.Tensor:
        """Whom each agent i hears, (N_i, N_j) or (B, N_i, N_j): its teammates j != i, within ``mask``."""
        teammates = ~torch.eye(n, dtype=torch.bool, device=device)
        return teammates if mask is None else teammates & mask

    def project(self, codes: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """codes (K, B, N, C) -> queries, keys and values, each (K, B, N, H, d)."""
        k, batch, n, _ = codes.shape
        flat = codes.reshape(k, batch * n, -1)
        query = self.query(flat).view(k, batch, n, self.n_heads, -1)
        keys, values = self.key_value(flat).view(k, batch, n, 2, self.n_heads, -1).unbind(3)
        return query, keys, values

    def forward(self, codes: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """codes (K, B, N, C), one set per critic -> gathered teammate information (K, B, N, C).

        ``mask (B, N_i, N_j)``, if given, says which teammates j each agent i hears (never
        itself); an agent that hears nobody gathers zeros."""
        n = codes.shape[2]
        query, keys, values = self.project(codes)
        teammates = self.heard(n, mask, codes.device)
        # the fused kernel gives NaN where a row hears nobody (a mask); the elementwise form gives zeros
        if mask is None and n >= self.fused_min_agents:
            heads_first = [t.flatten(0, 1).transpose(1, 2) for t in (query, keys, values)]  # (K B, H, N, d)
            out = nn.functional.scaled_dot_product_attention(*heads_first, attn_mask=teammates)
            return out.transpose(1, 2).reshape(codes.shape)
        # keys and values of every j, broadcast over the observers i
        return masked_attention(query, keys.unsqueeze(2), values.unsqueeze(2), teammates.to(codes.dtype))[0]


class TwoStageAttention(TeamAttention):
    """G2ANet's two-stage attention among teammates (Liu et al., AAAI 2020): a hard gate per pair
    (i, j), a two-way Gumbel-softmax with straight-through gradients, says whether j matters to i;
    then x_i = sum_j gate_ij * softmax_j(q_i . k_j) v_j over the teammates. G2ANet reads each pair
    with a Bi-LSTM over the team; here an MLP on (code_i, code_j) decides, so the gate does not
    depend on slot order and works at any team size.
    """

    def __init__(self, dim: int, n_heads: int, n_critics: int = 1, temperature: float = 1.0) -> None:
        super().__init__(dim, n_heads, n_critics)
        self.temperature = temperature
        self.gate = nn.Sequential(StackedLinear(n_critics, 2 * dim, dim), nn.ReLU(), StackedLinear(n_critics, dim, 2))

    def gate_logits(self, codes: torch.Tensor) -> torch.Tensor:
        """codes (K, B, N, C) -> the gate MLP's logits on every pair (code_i, code_j), (K, B, N_i, N_j, 2).

        Its first layer runs on code_i and on code_j apart, and each pair sums the two halves: the
        product of the concatenated pair, N times fewer operations (the gate's forward and backward
        1.3x faster at 3 agents, 2x at 4-7, 3x at 15, measured at batch 256)."""
        k, batch, n, c = codes.shape
        first, activation, last = self.gate
        flat = codes.reshape(k, batch * n, c)
        own = torch.baddbmm(first.bias, flat, first.weight[:, :c]).view(k, batch, n, 1, -1)
        other = torch.bmm(flat, first.weight[:, c:]).view(k, batch, 1, n, -1)
        hidden = activation(own + other).view(k, batch * n * n, -1)
        return last(hidden).view(k, batch, n, n, 2)

    def hard_gate(self, logits: torch.Tensor) -> torch.Tensor:
        """The two-way Gumbel-softmax's hard sample of "keep" (``logits (..., 2)`` -> 0/1 ``(...)``)
        with straight-through gradients. The difference of two Gumbel variables is logistic, so one
        logistic draw z and soft = sigmoid((l_1 - l_0 + z) / tau) give the distribution and the
        gradient of ``gumbel_softmax(logits, tau, hard=True)[..., 1]``, about 4x faster (measured:
        its forward and backward 3.2 -> 0.7 ms at 5 agents, batch 256, twin critics)."""
        margin = logits[..., 1] - logits[..., 0]
        uniform = torch.rand_like(margin)
        soft = torch.sigmoid((margin + torch.log(uniform) - torch.log1p(-uniform)) / self.temperature)
        hard = (soft > 0.5).to(soft.dtype)
        return hard - soft.detach() + soft

    def forward(self, codes: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        n = codes.shape[2]
        gate = self.hard_gate(self.gate_logits(codes))  # (K, B, N_i, N_j)
        query, keys, values = self.project(codes)
        teammates = self.heard(n, mask, codes.device)
        out, _ = masked_attention(query, keys.unsqueeze(2), values.unsqueeze(2), teammates.to(codes.dtype), gate)
        return out


class TeamCommunication(nn.Module):
    """``hops`` rounds of messages among a team's agents (the paper's communication module, from
    Agarwal et al.): agent i attends over its teammates' current embeddings h_j, j != i, and
    updates h_i = ReLU(W [h_i, m_i]). One attention and one update layer serve every round, as in
    Agarwal et al.'s message passing, so the module is the same at any team size.

    :param radius: agents hear only teammates within this distance (positions from the first two
        self features); None: every teammate.
    """

    def __init__(self, dim: int, n_heads: int, hops: int, radius: float | None = None) -> None:
        super().__init__()
        if hops < 1:
            raise ValueError(f"hops must be >= 1, got {hops}")
        if radius is not None and radius <= 0:
            raise ValueError(f"communication_radius must be positive, got {radius}")
        self.hops = hops
        self.radius = radius
        self.attention = TeamAttention(dim, n_heads)
        self.update = nn.Sequential(nn.Linear(2 * dim, dim), nn.ReLU())

    def forward(self, h: torch.Tensor, positions: torch.Tensor | None = None) -> torch.Tensor:
        """Team embeddings h (B, N, E) [and positions (B, N, 2)] -> embeddings after the rounds."""
        mask = None
        if self.radius is not None:
            if positions is None:
                raise ValueError("a communication radius needs the agents' positions")
            mask = torch.cdist(positions, positions) <= self.radius  # (B, N_i, N_j)
        for _ in range(self.hops):
            messages = self.attention(h.unsqueeze(0), mask).squeeze(0)
            h = self.update(torch.cat([h, messages], dim=-1))
        return h
