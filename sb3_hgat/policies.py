"""HGATPolicy: SB3's squashed-Gaussian actor on HGAT features and a team critic.

The actor is decentralised: it reads only its own observation. The critic takes the whole team,
observations ``(B, N, D)`` and actions ``(B, N, A)``, and returns per-agent Q values ``(B, N, 1)``:

- ``critic="central"`` (the paper's, MAAC-style): Q_i(o, a) = f(g(e_i, a_i), x_i), where e_i is the
  HGAT embedding of o_i and x_i is what g(e_i, a_i) gathers by attention over its teammates'
  g(e_j, a_j), j != i; so every agent's value sees the whole team.
- ``critic="local"``: Q_i(o_i, a_i) on HGAT features, SB3's per-agent critic (an ablation).

The twin Q heads share one embedding of the observations, computed once per call.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import SACPolicy
from torch import nn

from sb3_hgat.extractors import HGATExtractor
from sb3_hgat.hgat import masked_softmax, mlp

CRITICS = ("central", "local")


class TeamAttention(nn.Module):
    """Each agent's (embedding, action) code attends over its teammates' codes (never itself)."""

    def __init__(self, dim: int, n_heads: int) -> None:
        super().__init__()
        if dim % n_heads:
            raise ValueError(f"critic embedding ({dim}) must be divisible by critic_heads ({n_heads})")
        self.n_heads = n_heads
        self.query = nn.Linear(dim, dim)
        self.key_value = nn.Linear(dim, 2 * dim)

    def forward(self, codes: torch.Tensor) -> torch.Tensor:
        """codes (B, N, C) -> gathered teammate information (B, N, C)."""
        batch, n, dim = codes.shape
        head = dim // self.n_heads
        query = self.query(codes).view(batch, n, 1, self.n_heads, head)
        keys, values = self.key_value(codes).view(batch, 1, n, 2, self.n_heads, head).unbind(3)
        scores = (query * keys).sum(-1) * head**-0.5  # (B, N_i, N_j, H)
        teammates = 1.0 - torch.eye(n, device=codes.device)[None, :, :, None]
        weights = masked_softmax(scores, teammates.expand_as(scores), dim=2)
        return (weights[..., None] * values).sum(2).reshape(batch, n, dim)


class TeamCritic(BaseModel):
    """``n_critics`` Q heads over one embedding of the team's observations (see module docstring)."""

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        critic: str = "central",
        critic_heads: int = 4,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.central = critic == "central"
        self.share_features_extractor = share_features_extractor
        self.n_critics = n_critics
        action_dim = int(action_space.shape[0])
        code_dim = features_dim
        self.encoders = nn.ModuleList()
        self.attention = nn.ModuleList()
        self.q_networks = nn.ModuleList()
        for _ in range(n_critics):
            head_in = features_dim + action_dim
            if self.central:
                self.encoders.append(mlp([features_dim + action_dim, code_dim], activation_fn))  # g
                self.attention.append(TeamAttention(code_dim, critic_heads))
                head_in = 2 * code_dim
            self.q_networks.append(
                nn.Sequential(
                    *mlp([head_in, *net_arch], activation_fn), nn.Linear(net_arch[-1] if net_arch else head_in, 1)
                )
            )

    def embed(self, observations: torch.Tensor) -> torch.Tensor:
        """Team observations (B, N, D) -> embeddings (B, N, E), computed once for every Q head."""
        batch, n = observations.shape[:2]
        with torch.set_grad_enabled(not self.share_features_extractor and torch.is_grad_enabled()):
            features = self.extract_features(observations.flatten(0, 1), self.features_extractor)
        return features.view(batch, n, -1)

    def q_values(self, embeddings: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Embeddings (B, N, E) and actions (B, N, A) -> one (B, N, 1) tensor per Q head."""
        pairs = torch.cat([embeddings, actions], dim=-1)
        out = []
        for k in range(self.n_critics):
            if self.central:
                codes = self.encoders[k](pairs)
                out.append(self.q_networks[k](torch.cat([codes, self.attention[k](codes)], dim=-1)))
            else:
                out.append(self.q_networks[k](pairs))
        return tuple(out)

    def forward(self, observations: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return self.q_values(self.embed(observations), actions)


class HGATPolicy(SACPolicy):
    """SAC policy for teams: an HGAT actor and a team critic (``"MlpPolicy"`` for :class:`HGATSAC`).

    Takes SACPolicy's arguments, with HGAT as the default features extractor and ``[128, 128]``
    networks (paper), plus:

    :param critic: ``"central"`` (MAAC-style attention over teammates, the paper's) or ``"local"``.
    :param critic_heads: attention heads of the central critic.
    """

    critic: TeamCritic
    critic_target: TeamCritic

    def __init__(
        self,
        *args: Any,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        features_extractor_class: type[BaseFeaturesExtractor] = HGATExtractor,
        critic: str = "central",
        critic_heads: int = 4,
        **kwargs: Any,
    ) -> None:
        if critic not in CRITICS:
            raise ValueError(f"critic must be one of {CRITICS}, got {critic!r}")
        self.critic_type = critic
        self.critic_heads = critic_heads
        super().__init__(
            *args,
            net_arch=[128, 128] if net_arch is None else net_arch,
            features_extractor_class=features_extractor_class,
            **kwargs,
        )

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> TeamCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return TeamCritic(**critic_kwargs, critic=self.critic_type, critic_heads=self.critic_heads).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            share_features_extractor=self.share_features_extractor,
            critic=self.critic_type,
            critic_heads=self.critic_heads,
        )
        return data
