"""A replay buffer that samples whole teams, so the central critic sees teammates at the same step.

It stores exactly what SB3's ``ReplayBuffer`` stores (one column per VecEnv slot, slots of a game
contiguous), and samples (time step, game) pairs: every tensor comes out ``(B, n_agents, ...)``.
``batch_size`` counts agent rows, as SB3's does: a batch holds ``batch_size // n_agents`` games,
so an update costs about the same whatever the team size.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize


class MultiAgentReplayBuffer(ReplayBuffer):
    """SB3's replay buffer, sampled by game: ``(batch, n_agents, ...)``.

    :param n_agents: controlled agents per game; ``n_envs`` (the VecEnv's slots) must be a multiple.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: torch.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_agents: int = 1,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError(
                "MultiAgentReplayBuffer does not support optimize_memory_usage=True (next observations "
                "of auto-reset games would need their own bookkeeping); leave it False"
            )
        if n_agents < 1 or n_envs % n_agents:
            raise ValueError(f"n_envs ({n_envs} slots) must be a positive multiple of n_agents ({n_agents})")
        super().__init__(
            buffer_size, observation_space, action_space, device, n_envs, False, handle_timeout_termination
        )
        self.n_agents = n_agents
        self.n_games = n_envs // n_agents

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        """``batch_size // n_agents`` (at least one) games, each a whole team at one time step."""
        n_games = max(1, batch_size // self.n_agents)
        upper = self.buffer_size if self.full else self.pos
        steps = np.random.randint(0, upper, size=n_games)
        games = np.random.randint(0, self.n_games, size=n_games)
        return self.team_samples(steps, games, env)

    def team_samples(
        self, steps: np.ndarray, games: np.ndarray, env: VecNormalize | None = None
    ) -> ReplayBufferSamples:
        """The stored transitions of ``games`` at ``steps``, shaped ``(len(steps), n_agents, ...)``."""
        slots = games[:, None] * self.n_agents + np.arange(self.n_agents)  # (B, N)
        t = steps[:, None]
        dones = self.dones[t, slots] * (1 - self.timeouts[t, slots])
        data: tuple[Any, ...] = (
            self._normalize_obs(self.observations[t, slots], env),
            self.actions[t, slots],
            self._normalize_obs(self.next_observations[t, slots], env),
            dones[..., None],
            self._normalize_reward(self.rewards[t, slots][..., None], env),
        )
        return ReplayBufferSamples(*tuple(map(self.to_torch, data)))
