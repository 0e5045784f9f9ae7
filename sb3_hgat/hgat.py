"""The hierarchical graph attention network (paper, section 4.2), in plain torch.

For an observer i with state s_i and, per group g, visible entities j with states s_j:

    inter-agent attention   h_ij^g = W_v^g s_j,  e_ij^g = (W_q^g s_i) . (W_k^g s_j) / sqrt(d)   (per head k)
                            alpha_ij^g = softmax_j e_ij^g                                    (masked)
                            h_i^g = concat_k sum_j alpha_ij^g h_ij^g
    inter-group attention   beta_i = softmax_g f_beta([h_i^1 .. h_i^G])          (visible groups only)
                            h_i = sum_g beta_i^g h_i^g

``hops`` rounds refine the observer's embedding inside its ego graph, s_i <- s_i + f_u(h_i), so
later rounds attend with what earlier rounds gathered; the read-out is the final s_i.

Speed: the groups are padded to one entity axis, ``(B, G, K, ...)``, so each hop is a handful of
batched ops whatever the number of groups; entity keys and values, masks and group visibility do
not depend on the hop and are computed once per forward pass.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn

from sb3_hgat.layout import EntityLayout

NEG_INF = -1e9


def masked_softmax(logits: torch.Tensor, mask: torch.Tensor, dim: int) -> torch.Tensor:
    """Softmax over ``dim`` where ``mask`` is 1; all-masked slices give all zeros (not NaN).

    Masked logits become -1e9, whose exponential is exactly 0 next to any visible logit, so only
    the all-masked slices need the final product.
    """
    weights = torch.softmax(logits.masked_fill(mask == 0, NEG_INF), dim=dim)
    return weights * mask.amax(dim=dim, keepdim=True)


def masked_attention(
    query: torch.Tensor,
    keys: torch.Tensor,
    values: torch.Tensor,
    mask: torch.Tensor,
    gate: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Multi-head scaled dot-product attention of each query over its own set of entities.

    query (*, H, d), keys and values (*, K, H, d), mask (*, K) (broadcastable) ->
    output (*, H * d) with heads concatenated, and weights (*, K, H). ``gate (*, K)``, if given,
    scales the weights after the softmax (G2ANet's hard attention).
    The products are elementwise, not einsum/bmm: on CPU a bmm over (batch * heads) tiny
    matrices is several times slower.
    """
    scores = (query.unsqueeze(-3) * keys).sum(-1) * query.shape[-1] ** -0.5  # (*, K, H)
    weights = masked_softmax(scores, mask.unsqueeze(-1), dim=-2)
    if gate is not None:
        weights = weights * gate.unsqueeze(-1)
    return (weights.unsqueeze(-1) * values).sum(-3).flatten(-2), weights


def mlp(sizes: list[int], activation: type[nn.Module] = nn.ReLU) -> nn.Sequential:
    """Linear layers of ``sizes``, each followed by ``activation`` (the last one too)."""
    return nn.Sequential(*create_mlp(sizes[0], sizes[-1], list(sizes[1:-1]), activation), activation())


class HGAT(nn.Module):
    """Hierarchical graph attention over an :class:`EntityLayout`: flat observations (B, D) -> (B, E).

    :param layout: how observations split into self features and entity groups.
    :param embed_dim: size of every embedding (paper: 128).
    :param n_heads: attention heads of the inter-agent attention.
    :param hops: rounds of message passing in the observer's ego graph (paper: K = 3).
    :param hierarchical: False gives the single-level ablation (DGN-style): one attention over
        all entities of all groups, no inter-group attention.
    :param readout: ``"last"``: the final s_i (E); ``"concat"``: s_i before and after every hop
        concatenated ((hops + 1) E), DGN's read-out of its stacked convolutions.
    """

    fold_min_entities = 8  # groups this large attend in the folded order (see inter_agent_attention)

    def __init__(
        self,
        layout: EntityLayout,
        embed_dim: int = 128,
        n_heads: int = 4,
        hops: int = 3,
        hierarchical: bool = True,
        readout: str = "last",
    ) -> None:
        super().__init__()
        if hops < 1:
            raise ValueError(f"hops must be >= 1, got {hops}")
        if readout not in ("last", "concat"):
            raise ValueError(f"readout must be 'last' or 'concat', got {readout!r}")
        if embed_dim % n_heads:
            raise ValueError(f"embed_dim ({embed_dim}) must be divisible by n_heads ({n_heads})")
        self.layout = layout
        self.embed_dim = embed_dim
        self.n_heads = n_heads
        self.hops = hops
        self.hierarchical = hierarchical
        self.readout = readout
        self.out_dim = embed_dim * (hops + 1 if readout == "concat" else 1)
        self.attention_groups = layout.group_names if hierarchical else ("all",)
        n_attention = len(self.attention_groups)
        self.self_encoder = mlp([layout.self_dim, embed_dim, embed_dim])
        self.entity_encoders = nn.ModuleDict({g.name: mlp([g.n_features, embed_dim]) for g in layout.groups})
        # W_k^g, W_v^g of every attention group, and W_q^g of all groups in one matrix
        self.key_value = nn.ModuleDict({name: nn.Linear(embed_dim, 2 * embed_dim) for name in self.attention_groups})
        self.query = nn.Linear(embed_dim, n_attention * embed_dim)
        self.inter_group_attention = nn.Linear(n_attention * embed_dim, n_attention) if hierarchical else None  # f_beta
        self.update = nn.ModuleList([mlp([embed_dim, embed_dim]) for _ in range(hops)])  # f_u per hop
        self.alpha: dict[str, torch.Tensor] = {}
        self.beta: torch.Tensor | None = None

    def encode_entities(self, groups: dict) -> tuple[list[torch.Tensor], torch.Tensor, list[int]]:
        """Per attention group its entity embeddings (B, K_g, E); the masks (B, G, K) padded to the
        largest group's K; and each group's own entity count K_g."""
        encoded = [(self.entity_encoders[name](view.features), view.mask) for name, view in groups.items()]
        if not self.hierarchical:
            encoded = [(torch.cat([e for e, _ in encoded], dim=1), torch.cat([m for _, m in encoded], dim=1))]
        sizes = [mask.shape[-1] for _, mask in encoded]
        masks = torch.stack([nn.functional.pad(m, (0, max(sizes) - m.shape[-1])) for _, m in encoded], dim=1)
        return [e for e, _ in encoded], masks, sizes

    def inter_agent_attention(
        self, entities: list[torch.Tensor], mask: torch.Tensor
    ) -> Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]:
        """Every group's inter-agent attention as a function of its queries (B, G, H, d) ->
        (h_i^g (B, G, E), alpha (B, G, K, H)); what does not depend on the hop is computed once here.

        Two orders of the same sums. With few entities, keys and values are projected once for each
        entity. With many (``fold_min_entities`` or more), W_k folds into the query and W_v applies
        after the weighted sum, q . (W_k x + b_k) = (W_k^T q) . x + q . b_k and
        sum_j alpha_j (W_v x_j + b_v) = W_v (sum_j alpha_j x_j) + b_v sum_j alpha_j,
        which trades projecting K entities (K E x 2E) for two E x E products per hop.
        """
        k_max = mask.shape[-1]
        padded = [(x, k_max - x.shape[1]) for x in entities]
        if k_max < self.fold_min_entities:
            projected = [
                nn.functional.pad(self.key_value[n](x), (0, 0, 0, pad))
                for n, (x, pad) in zip(self.attention_groups, padded)
            ]
            batch = mask.shape[0]
            keys, values = (
                torch.stack(projected, dim=1).view(batch, len(projected), k_max, 2, self.n_heads, -1).unbind(3)
            )
            return lambda query: masked_attention(query, keys, values, mask)

        x = torch.stack([nn.functional.pad(e, (0, 0, 0, pad)) for e, pad in padded], dim=1)  # (B, G, K, E)
        weight = torch.stack([self.key_value[n].weight for n in self.attention_groups])  # (G, 2E, E)
        bias = torch.stack([self.key_value[n].bias for n in self.attention_groups])  # (G, 2E)
        n_groups, e = weight.shape[0], self.embed_dim
        w_k, w_v = weight.view(n_groups, 2, self.n_heads, -1, e).unbind(1)  # (G, H, d, E)
        b_k, b_v = bias.view(n_groups, 2, self.n_heads, -1).unbind(1)  # (G, H, d)
        visible = mask.unsqueeze(-1)

        def attend(query: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            query_k = torch.einsum("bghd,ghde->bghe", query, w_k)  # W_k^T q (B, G, H, E)
            scores = torch.einsum("bgke,bghe->bgkh", x, query_k) + (query * b_k).sum(-1).unsqueeze(2)
            alpha = masked_softmax(scores * query.shape[-1] ** -0.5, visible, dim=2)  # (B, G, K, H)
            gathered = torch.einsum("bgkh,bgke->bghe", alpha, x)  # sum_j alpha_j x_j
            h = torch.einsum("bghe,ghde->bghd", gathered, w_v) + alpha.sum(2).unsqueeze(-1) * b_v
            return h.flatten(-2), alpha

        return attend

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        own, groups = self.layout.unpack(observations)
        observer = self.self_encoder(own)  # s_i (B, E)
        entities, mask, sizes = self.encode_entities(groups)  # per group (B, K_g, E); (B, G, K)
        attend = self.inter_agent_attention(entities, mask)
        batch, n_groups = mask.shape[:2]
        visible = mask.amax(dim=-1)  # (B, G): groups with at least one visible entity
        states = [observer]
        for hop in range(self.hops):
            query = self.query(observer).view(batch, n_groups, self.n_heads, -1)  # (B, G, H, d)
            h_groups, alpha = attend(query)  # (B, G, E), (B, G, K, H)
            if self.hierarchical:
                beta = masked_softmax(self.inter_group_attention(h_groups.flatten(1)), visible, dim=1)  # (B, G)
                h_i = (beta.unsqueeze(-1) * h_groups).sum(1)  # (B, E)
            else:
                h_i = h_groups.squeeze(1)
            observer = observer + self.update[hop](h_i)
            states.append(observer)
        alpha = alpha.detach().transpose(2, 3)  # (B, G, H, K)
        self.alpha = {name: alpha[:, g, :, :k] for g, (name, k) in enumerate(zip(self.attention_groups, sizes))}
        self.beta = beta.detach() if self.hierarchical else None
        return torch.cat(states, dim=-1) if self.readout == "concat" else observer
