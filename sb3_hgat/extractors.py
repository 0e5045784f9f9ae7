"""SB3 features extractors over graph observations: HGAT, its single-level ablation, and flat MLP.

Any SB3 algorithm takes them through ``policy_kwargs``::

    SAC("MlpPolicy", env, policy_kwargs={"features_extractor_class": HGATExtractor})
    PPO("MlpPolicy", env, policy_kwargs={"features_extractor_class": GraphAttentionExtractor})
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_hgat.hgat import HGAT, mlp
from sb3_hgat.layout import EntityLayout, layout_of


def require_layout(observation_space: gym.Space) -> EntityLayout:
    """The space's :class:`EntityLayout`, or a clear error saying how to get one."""
    layout = layout_of(observation_space)
    if layout is None:
        raise ValueError(
            f"the observation space {observation_space} carries no EntityLayout, so graph attention "
            "cannot read it: build the env with envs.make_vec_env(...), wrap an MPE2 env in "
            "sb3_hgat.mpe.MPEGraphEnv, or give your env a sb3_hgat.GraphBox observation space"
        )
    return layout


class HGATExtractor(BaseFeaturesExtractor):
    """Hierarchical graph attention (inter-agent, then inter-group) over the observation's entities.

    :param embed_dim: embedding size, also the features size (paper: 128).
    :param n_heads: heads of the inter-agent attention.
    :param hops: message-passing rounds in the observer's ego graph (paper: 3).
    """

    hierarchical = True

    def __init__(self, observation_space: gym.Space, embed_dim: int = 128, n_heads: int = 4, hops: int = 3) -> None:
        layout = require_layout(observation_space)
        super().__init__(observation_space, embed_dim)
        self.hgat = HGAT(layout, embed_dim, n_heads, hops, hierarchical=self.hierarchical)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.hgat(observations)


class GraphAttentionExtractor(HGATExtractor):
    """Single-level graph attention over all entities of all groups (DGN-style baseline/ablation)."""

    hierarchical = False


class DGNExtractor(BaseFeaturesExtractor):
    """DGN's encoder (Jiang et al., ICLR 2020) over the observation's entities: one level of graph
    attention over all entities (no groups), ``hops`` stacked convolution layers, and the encoding
    with every layer's output concatenated for the heads ((hops + 1) * embed_dim features).

    :param hops: convolution layers (DGN: 2).
    """

    def __init__(self, observation_space: gym.Space, embed_dim: int = 128, n_heads: int = 4, hops: int = 2) -> None:
        layout = require_layout(observation_space)
        hgat = HGAT(layout, embed_dim, n_heads, hops, hierarchical=False, readout="concat")
        super().__init__(observation_space, hgat.out_dim)
        self.hgat = hgat

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.hgat(observations)


class FlatExtractor(BaseFeaturesExtractor):
    """A plain MLP on the flat observation, the same size as the HGAT embedding (baseline)."""

    def __init__(self, observation_space: gym.Space, embed_dim: int = 128) -> None:
        super().__init__(observation_space, embed_dim)
        self.net = mlp([int(observation_space.shape[0]), embed_dim, embed_dim])

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.net(observations)
