"""DGN's graph convolution over a team (Jiang et al., "Graph Convolutional Reinforcement
Learning", ICLR 2020, section 3): each agent is a node, linked to itself and its ``k`` nearest
teammates; a relation kernel is multi-head dot-product attention over a node's neighbourhood,

    h_i' = ReLU(W_o concat_m sum_{j in N(i)} softmax_j((W_q^m h_i) . (W_k^m h_j) / sqrt(d)) W_v^m h_j)

and stacked kernels read the layer before, so the receptive field grows by one hop a layer. The
read-out concatenates the encoding and every layer's output, as DGN's Q network reads them.
"""

from __future__ import annotations

import torch
from torch import nn


def nearest_neighbours(positions: torch.Tensor, k: int) -> torch.Tensor:
    """Positions (B, N, 2) -> adjacency (B, N_i, N_j), True where j is i itself or one of i's ``k``
    nearest teammates (every teammate where the team has k or fewer others)."""
    n = positions.shape[1]
    eye = torch.eye(n, dtype=torch.bool, device=positions.device)
    if n - 1 <= k:
        return torch.ones(positions.shape[0], n, n, dtype=torch.bool, device=positions.device)
    distances = torch.cdist(positions, positions).masked_fill(eye, -1.0)  # i itself always ranks first
    nearest = distances.topk(k + 1, dim=-1, largest=False).indices  # (B, N, k + 1)
    adjacency = torch.zeros(*distances.shape, dtype=torch.bool, device=positions.device)
    return adjacency.scatter_(-1, nearest, True)


class RelationKernel(nn.Module):
    """One convolution layer of DGN: multi-head attention of each agent over its neighbourhood."""

    def __init__(self, dim: int, n_heads: int) -> None:
        super().__init__()
        if dim % n_heads:
            raise ValueError(f"embed_dim ({dim}) must be divisible by n_heads ({n_heads})")
        self.n_heads = n_heads
        self.query_key_value = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)

    def forward(self, h: torch.Tensor, adjacency: torch.Tensor) -> torch.Tensor:
        """h (B, N, E), adjacency (B, N_i, N_j) with every i its own neighbour -> h' (B, N, E)."""
        batch, n, dim = h.shape
        query, key, value = self.query_key_value(h).view(batch, n, 3, self.n_heads, -1).permute(2, 0, 3, 1, 4)
        # each (B, H, N, d); the mask (B, 1, N_i, N_j) says whom each agent attends over
        gathered = nn.functional.scaled_dot_product_attention(query, key, value, attn_mask=adjacency.unsqueeze(1))
        return torch.relu(self.out(gathered.transpose(1, 2).reshape(batch, n, dim)))


class RelationConvolution(nn.Module):
    """``layers`` relation kernels over the ``neighbours`` nearest teammates: team encodings
    (B, N, E) -> the encoding and every layer's output concatenated, (B, N, (layers + 1) E).

    :param neighbours: k, the teammates each agent links to besides itself (DGN: 3).
    """

    def __init__(self, dim: int, n_heads: int, layers: int = 2, neighbours: int = 3) -> None:
        super().__init__()
        if layers < 1:
            raise ValueError(f"DGN needs at least one convolution layer, got hops={layers}")
        if neighbours < 1:
            raise ValueError(f"neighbours must be >= 1 (each agent's k nearest teammates), got {neighbours}")
        self.neighbours = neighbours
        self.kernels = nn.ModuleList(RelationKernel(dim, n_heads) for _ in range(layers))
        self.out_dim = dim * (layers + 1)

    def forward(self, h: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
        adjacency = nearest_neighbours(positions, self.neighbours)
        outputs = [h]
        for kernel in self.kernels:
            outputs.append(kernel(outputs[-1], adjacency))
        return torch.cat(outputs, dim=-1)
