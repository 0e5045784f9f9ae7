"""MADDPG (Lowe et al., NeurIPS 2017) for parameter-shared teams, on SB3's TD3/DDPG machinery.

A deterministic actor reads each agent's own observation; a centralised MLP critic reads every
agent's observation and action. One critic serves every agent: agent i's input is the team's
(o_j, a_j) pairs in slot order starting from i's own, so Q_i(o, a) = MLP([o_i, a_i, o_i+1,
a_i+1, ...]). Targets as in DDPG, y_i = r_i + gamma (1 - d) Qbar_i(o', mu'(o'_1), ..., mu'(o'_N));
the actor follows grad_a_i Q_i with the teammates' actions from the replay buffer, as in the paper.

The critic's input grows with the team, so a model runs only teams of the size it was trained
on (the paper's Table 2 has no MADDPG at 11 and 15 agents); :meth:`MADDPG.load` says so.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import TD3
from stable_baselines3.common.noise import ActionNoise, NormalActionNoise, VectorizedActionNoise
from stable_baselines3.common.policies import BaseModel, BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.td3.policies import TD3Policy
from torch import nn
from torch.nn import functional as F

from sb3_hgat.policies import soft_update
from sb3_hgat.team import IncompatibleEnvError, TeamAlgorithm, check_team_env


def own_first(team: torch.Tensor) -> torch.Tensor:
    """(B, N, F) -> (B, N_i, N, F): row i holds the team in slot order starting from agent i."""
    n = team.shape[1]
    order = (torch.arange(n, device=team.device)[:, None] + torch.arange(n, device=team.device)) % n
    return team[:, order]


class CentralisedCritic(BaseModel):
    """MADDPG's critic, one MLP per critic shared by the agents: (B, N, D), (B, N, A) -> (B, N, 1)."""

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        n_agents: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 1,
        share_features_extractor: bool = False,
    ) -> None:
        super().__init__(observation_space, action_space, features_extractor=features_extractor)
        self.n_agents = n_agents
        pair_dim = int(np.prod(observation_space.shape)) + int(action_space.shape[0])
        self.q_networks = nn.ModuleList(
            nn.Sequential(*create_mlp(n_agents * pair_dim, 1, net_arch, activation_fn)) for _ in range(n_critics)
        )

    def inputs(self, obs: torch.Tensor, actions: torch.Tensor, own_actions: torch.Tensor | None) -> torch.Tensor:
        if obs.shape[1] != self.n_agents:
            raise ValueError(f"this critic reads teams of {self.n_agents} agents, got {obs.shape[1]}")
        rolled_obs, rolled_actions = own_first(obs), own_first(actions)
        if own_actions is not None:  # agent i's own action replaced, its teammates' kept
            rolled_actions = torch.cat([own_actions.unsqueeze(2), rolled_actions[:, :, 1:]], dim=2)
        return torch.cat([rolled_obs, rolled_actions], dim=-1).flatten(2)

    def forward(
        self, obs: torch.Tensor, actions: torch.Tensor, own_actions: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, ...]:
        x = self.inputs(obs, actions, own_actions)
        return tuple(q(x) for q in self.q_networks)

    def q1_forward(
        self, obs: torch.Tensor, actions: torch.Tensor, own_actions: torch.Tensor | None = None
    ) -> torch.Tensor:
        return self.q_networks[0](self.inputs(obs, actions, own_actions))


class MADDPGPolicy(TD3Policy):
    """TD3's policy (deterministic actor, target networks) with the centralised team critic.

    :param n_agents: the team size the critic reads (MADDPG sets it from its env).
    """

    def __init__(self, *args: Any, n_agents: int = 1, n_critics: int = 1, **kwargs: Any) -> None:
        self.n_agents = n_agents
        kwargs.setdefault("net_arch", [128, 128])
        super().__init__(*args, n_critics=n_critics, **kwargs)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> CentralisedCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return CentralisedCritic(**critic_kwargs, n_agents=self.n_agents).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "n_agents": self.n_agents}


class MADDPG(TeamAlgorithm, TD3):
    """MADDPG with one actor and one centralised critic shared by a team (see the module docstring).

    Takes TD3's arguments with DDPG's choices as defaults (one critic, no target policy noise,
    an actor update every gradient step) and HGATSAC's settings otherwise (lr 1e-3, batch 1024
    agent rows, gamma 0.95). Exploration: Gaussian noise of std ``exploration_noise`` on every
    agent slot independently, unless ``action_noise`` is given. Kept of the original: the
    centralised critic of all observations and actions and the per-agent policy gradient.
    Changed: shared networks (so one critic reads the team from each agent's side), continuous
    MPE2 actions instead of Gumbel-softmax ones.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MADDPGPolicy}
    policy: MADDPGPolicy

    def __init__(
        self,
        policy: str | type[MADDPGPolicy],
        env: Any,
        learning_rate: float = 1e-3,
        buffer_size: int = 1_000_000,
        learning_starts: int = 1_000,
        batch_size: int = 1024,
        tau: float = 0.005,
        gamma: float = 0.95,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        exploration_noise: float = 0.1,
        policy_delay: int = 1,
        target_policy_noise: float = 0.0,
        target_noise_clip: float = 0.0,
        policy_kwargs: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        self.exploration_noise = exploration_noise
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            policy_delay=policy_delay,
            target_policy_noise=target_policy_noise,
            target_noise_clip=target_noise_clip,
            policy_kwargs=policy_kwargs,
            **kwargs,
        )

    def _setup_model(self) -> None:
        if self.env is not None:  # the critic's input is the whole team's: its size is fixed here
            self.policy_kwargs = {**self.policy_kwargs, "n_agents": check_team_env(self.env)}
        super()._setup_model()
        if self.action_noise is None and self.exploration_noise > 0 and self.env is not None:
            dim = self.action_space.shape[0]
            single = NormalActionNoise(np.zeros(dim), self.exploration_noise * np.ones(dim))
            self.action_noise = VectorizedActionNoise(single, self.n_envs)

    @classmethod
    def check_new_env(cls, data: dict[str, Any], env: VecEnv) -> None:
        super().check_new_env(data, env)
        trained, n_agents = data["policy_kwargs"]["n_agents"], check_team_env(env)
        if n_agents != trained:
            raise IncompatibleEnvError(
                f"this MADDPG model was trained on teams of {trained} and cannot run {n_agents} agents: "
                "its critic reads every agent's observation and action, so its input grows with the team. "
                "Train a new MADDPG for this size, or use a method that transfers (HGATSAC, MAAC, DGN, G2ANet)"
            )

    def train(self, gradient_steps: int, batch_size: int = 1024) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # (B, N, ...)
            obs, next_obs = batch.observations, batch.next_observations
            n_teams, n_agents = obs.shape[:2]

            with torch.no_grad():
                next_actions = self.actor_target(next_obs.flatten(0, 1))
                if self.target_policy_noise > 0:
                    noise = torch.randn_like(next_actions) * self.target_policy_noise
                    next_actions = next_actions + noise.clamp(-self.target_noise_clip, self.target_noise_clip)
                next_actions = next_actions.clamp(-1, 1).view(n_teams, n_agents, -1)
                next_q = torch.stack(self.critic_target(next_obs, next_actions)).min(dim=0).values
                target_q = batch.rewards + (1 - batch.dones) * self.gamma * next_q

            current_q = self.critic(obs, batch.actions)
            critic_loss = sum(F.mse_loss(q, target_q) for q in current_q)
            critic_losses.append(critic_loss.detach())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            if self._n_updates % self.policy_delay == 0:
                own_actions = self.actor(obs.flatten(0, 1)).view(n_teams, n_agents, -1)
                actor_loss = -self.critic.q1_forward(obs, batch.actions, own_actions).mean()
                actor_losses.append(actor_loss.detach())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                soft_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                soft_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/critic_loss", torch.stack(critic_losses).mean().item())
        if actor_losses:
            self.logger.record("train/actor_loss", torch.stack(actor_losses).mean().item())
