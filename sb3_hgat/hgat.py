"""The hierarchical graph attention network (paper, section 4.2), in plain torch.

For an observer i with state s_i and, per group g, visible entities j with states s_j:

    inter-agent attention   h_ij^g = W_v^g s_j,  e_ij^g = (W_q^g s_i) . (W_k^g s_j) / sqrt(d)   (per head k)
                            alpha_ij^g = softmax_j e_ij^g                                    (masked)
                            h_i^g = concat_k sum_j alpha_ij^g h_ij^g
    inter-group attention   beta_i = softmax_g f_beta([h_i^1 .. h_i^G])          (visible groups only)
                            h_i = sum_g beta_i^g h_i^g

``hops`` rounds refine the observer's embedding inside its ego graph, s_i <- s_i + f_u(h_i), so
later rounds attend with what earlier rounds gathered; the read-out is the final s_i. Entity
keys and values do not depend on the round and are computed once. Every op is batched over
(batch, entity); the only Python loops are over the few groups and the hops.
"""

from __future__ import annotations

import torch
from torch import nn

from sb3_hgat.layout import EntityLayout

NEG_INF = -1e9


def masked_softmax(logits: torch.Tensor, mask: torch.Tensor, dim: int) -> torch.Tensor:
    """Softmax over ``dim`` where ``mask`` is 1; all-masked slices give all zeros (not NaN)."""
    logits = logits.masked_fill(mask == 0, NEG_INF)
    weights = torch.softmax(logits, dim=dim) * mask
    return weights / weights.sum(dim=dim, keepdim=True).clamp_min(1e-9)


def mlp(sizes: list[int], activation: type[nn.Module] = nn.ReLU) -> nn.Sequential:
    layers: list[nn.Module] = []
    for n_in, n_out in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(n_in, n_out), activation()]
    return nn.Sequential(*layers)


class InterAgentAttention(nn.Module):
    """Multi-head attention of one observer over the visible entities of one group.

    e_ij = (W_q s_i) . (W_k s_j) / sqrt(d) per head and h_ij = W_v s_j, where s_j is already the
    entity's state *relative to the observer*, so both are functions of (s_i, s_j) as in the paper.
    Keys and values do not depend on the hop and are computed once by :meth:`project`.
    """

    def __init__(self, embed_dim: int, n_heads: int) -> None:
        super().__init__()
        if embed_dim % n_heads:
            raise ValueError(f"embed_dim ({embed_dim}) must be divisible by n_heads ({n_heads})")
        self.n_heads = n_heads
        self.head_dim = embed_dim // n_heads
        self.query = nn.Linear(embed_dim, embed_dim)
        self.key_value = nn.Linear(embed_dim, 2 * embed_dim)

    def project(self, entities: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Entity embeddings (B, K, E) -> keys and values (B, K, H, E/H)."""
        batch, k, _ = entities.shape
        keys, values = self.key_value(entities).view(batch, k, 2, self.n_heads, self.head_dim).unbind(2)
        return keys, values

    def forward(self, observer: torch.Tensor, keys: torch.Tensor, values: torch.Tensor, mask: torch.Tensor):
        """observer (B, E), keys/values (B, K, H, E/H), mask (B, K) -> h_i^g (B, E), alpha (B, H, K)."""
        batch = observer.shape[0]
        query = self.query(observer).view(batch, self.n_heads, self.head_dim)
        # elementwise products, not einsum: CPU bmm over (B * H) tiny matrices is several times slower
        scores = (query[:, None] * keys).sum(-1) * self.head_dim**-0.5  # (B, K, H)
        alpha = masked_softmax(scores, mask[..., None], dim=1)
        h_i = (alpha[..., None] * values).sum(1).reshape(batch, -1)  # heads concatenated
        return h_i, alpha.transpose(1, 2)


class HGAT(nn.Module):
    """Hierarchical graph attention over an :class:`EntityLayout`: flat observations (B, D) -> (B, E).

    :param layout: how observations split into self features and entity groups.
    :param embed_dim: size of every embedding (paper: 128).
    :param n_heads: attention heads of the inter-agent attention.
    :param hops: rounds of message passing in the observer's ego graph (paper: K = 3).
    :param hierarchical: False gives the single-level ablation (DGN-style): one attention over
        all entities of all groups, no inter-group attention.
    """

    def __init__(
        self,
        layout: EntityLayout,
        embed_dim: int = 128,
        n_heads: int = 4,
        hops: int = 3,
        hierarchical: bool = True,
    ) -> None:
        super().__init__()
        if hops < 1:
            raise ValueError(f"hops must be >= 1, got {hops}")
        self.layout = layout
        self.embed_dim = embed_dim
        self.hops = hops
        self.hierarchical = hierarchical
        names = layout.group_names
        self.self_encoder = mlp([layout.self_dim, embed_dim, embed_dim])
        self.entity_encoders = nn.ModuleDict({g.name: mlp([g.n_features, embed_dim]) for g in layout.groups})
        attention_groups = names if hierarchical else ("all",)
        self.inter_agent_attention = nn.ModuleDict(
            {name: InterAgentAttention(embed_dim, n_heads) for name in attention_groups}
        )
        self.inter_group_attention = nn.Linear(len(names) * embed_dim, len(names)) if hierarchical else None  # f_beta
        self.update = nn.ModuleList([mlp([embed_dim, embed_dim]) for _ in range(hops)])  # f_u per hop
        self.alpha: dict[str, torch.Tensor] = {}
        self.beta: torch.Tensor | None = None

    def encode_entities(self, groups: dict) -> dict[str, tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
        """Per attention group: keys, values (B, K, H, E/H) and masks (B, K)."""
        encoded = {name: (self.entity_encoders[name](view.features), view.mask) for name, view in groups.items()}
        if not self.hierarchical:
            encoded = {
                "all": (
                    torch.cat([e for e, _ in encoded.values()], dim=1),
                    torch.cat([m for _, m in encoded.values()], dim=1),
                )
            }
        return {name: (*self.inter_agent_attention[name].project(e), m) for name, (e, m) in encoded.items()}

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        own, groups = self.layout.unpack(observations)
        observer = self.self_encoder(own)  # s_i (B, E)
        entities = self.encode_entities(groups)
        for hop in range(self.hops):
            h_groups, alphas = [], {}
            for name, (keys, values, mask) in entities.items():
                h_g, alphas[name] = self.inter_agent_attention[name](observer, keys, values, mask)
                h_groups.append(h_g)
            h_groups = torch.stack(h_groups, dim=1)  # (B, G, E)
            visible = torch.stack([mask.amax(dim=1) for *_, mask in entities.values()], dim=1)  # (B, G)
            if self.hierarchical:
                q = self.inter_group_attention(h_groups.flatten(1))  # q_i (B, G)
                beta = masked_softmax(q, visible, dim=1)
            else:
                beta = visible
            h_i = (beta[..., None] * h_groups).sum(1)  # (B, E)
            observer = observer + self.update[hop](h_i)
        self.alpha = {name: a.detach() for name, a in alphas.items()}
        self.beta = beta.detach() if self.hierarchical else None
        return observer
