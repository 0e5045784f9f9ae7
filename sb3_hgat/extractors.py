"""SB3 features extractors over graph observations: HGAT, its single-level ablation, DGN, and flat MLP.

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
from sb3_hgat.relation import RelationConvolution
from sb3_hgat.vec_env import team_shape


def require_layout(observation_space: gym.Space) -> EntityLayout:
    """The space's :class:`EntityLayout`, or a clear error saying how to get one."""
    layout = layout_of(observation_space)
    if layout is None:
        raise ValueError(
            f"the observation space {observation_space} carries no EntityLayout, so graph attention "
            "cannot read it: build the env with sb3_hgat.make_vec_env(...), wrap an MPE2 env in "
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
    """DGN's features (Jiang et al., ICLR 2020) for each agent of a team: a shared encoder of the
    agent's own observation, then ``hops`` relation kernels over the ``neighbours`` nearest
    teammates' latent features (:class:`sb3_hgat.relation.RelationConvolution`), the encoding and
    every layer's output concatenated ((hops + 1) * embed_dim features).

    It reads whole teams: rows of ``n_agents`` observations one after the other (the team VecEnv's
    slot order and the replay buffer's), or one agent alone (which then hears nobody). The
    encoder is one level of attention over the observation's entities instead of DGN's MLP, so
    that no weight depends on the team size; neighbours are ranked by the agents' positions, the
    first two self features of the layout.

    :param hops: relation kernels, one hop of the team graph each (DGN: 2).
    :param neighbours: k, the nearest teammates each agent attends over besides itself (DGN: 3).
    """

    def __init__(
        self, observation_space: gym.Space, embed_dim: int = 128, n_heads: int = 4, hops: int = 2, neighbours: int = 3
    ) -> None:
        layout = require_layout(observation_space)
        convolution = RelationConvolution(embed_dim, n_heads, hops, neighbours)
        super().__init__(observation_space, convolution.out_dim)
        self.encoder = HGAT(layout, embed_dim, n_heads, hops=1, hierarchical=False)
        self.convolution = convolution
        self.n_agents = 1  # the team size: the algorithm sets it from its env

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        shape = team_shape(observations.shape[0], self.n_agents, "DGN")
        teams = observations.view(*shape, -1)  # (B, N, D)
        h = self.encoder(observations).view(*shape, -1)  # (B, N, E)
        return self.convolution(h, teams[..., :2]).flatten(0, 1)


class FlatExtractor(BaseFeaturesExtractor):
    """A plain MLP on the flat observation, the same size as the HGAT embedding (baseline)."""

    def __init__(self, observation_space: gym.spaces.Box, embed_dim: int = 128) -> None:
        super().__init__(observation_space, embed_dim)
        self.net = mlp([int(observation_space.shape[0]), embed_dim, embed_dim])

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.net(observations)
