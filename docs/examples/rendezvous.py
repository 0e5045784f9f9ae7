"""Bring your own environment: a PettingZoo task of your own, trained with HGATSAC.

Rendezvous: N agents on a plane must gather within 0.1 of their centroid. Each agent observes
itself (its position) and the others (their positions relative to it), described to sb3-hgat as
an EntityLayout in a GraphBox; registering the task gives it sb3-hgat's team VecEnv, evaluation
and command line::

    from sb3_hgat import HGATSAC, make_vec_env, register
    register("rendezvous", "rendezvous:Rendezvous", default_agents=3, min_agents=2)
    model = HGATSAC("MlpPolicy", make_vec_env("rendezvous", n_agents=3, n_envs=4, seed=0)).learn(3_000)
"""

from __future__ import annotations

import functools

import numpy as np
from gymnasium.spaces import Box
from pettingzoo import ParallelEnv

from sb3_hgat import EntityGroup, EntityLayout, GraphBox

RADIUS = 0.1  # success: every agent this close to the team's centroid


class Rendezvous(ParallelEnv):
    metadata = {"name": "rendezvous_v0"}
    render_mode = None

    def __init__(self, n_agents: int, max_cycles: int = 25) -> None:
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self.max_cycles = max_cycles
        # self: own position (2); group "others": each teammate's relative position, all visible
        self.layout = EntityLayout(self_dim=2, groups=(EntityGroup("others", n_agents - 1, 2),))
        self.rng = np.random.default_rng()

    @functools.cache  # noqa: B019 (one space per agent, as PettingZoo recommends)
    def observation_space(self, agent: str) -> GraphBox:
        return GraphBox(self.layout)

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> Box:
        return Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:  # a reset without a seed goes on with the seeded stream, as gymnasium's do
            self.rng = np.random.default_rng(seed)
        self.agents = list(self.possible_agents)
        self.positions = self.rng.uniform(-1.0, 1.0, size=(len(self.agents), 2))
        self.steps = 0
        return self.observations(), {agent: {} for agent in self.agents}

    def observations(self) -> dict[str, np.ndarray]:
        n = len(self.possible_agents)
        relative = self.positions[None, :, :] - self.positions[:, None, :]  # (observer, other, 2)
        others = relative[~np.eye(n, dtype=bool)].reshape(n, n - 1, 2)
        masks = np.ones((n, n - 1))
        flat = self.layout.pack(self.positions, {"others": (others, masks)}).astype(np.float32)
        return dict(zip(self.possible_agents, flat))

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        moves = np.stack([np.clip(actions[agent], -1.0, 1.0) for agent in self.possible_agents])
        self.positions = self.positions + 0.1 * moves
        self.steps += 1
        distances = np.linalg.norm(self.positions - self.positions.mean(0), axis=1)
        success = bool((distances < RADIUS).all())
        reward = -float(distances.mean())
        terminated, truncated = success, self.steps >= self.max_cycles
        names = self.possible_agents
        infos = {agent: {"is_success": success} for agent in names}
        if terminated or truncated:
            self.agents = []
        return (
            self.observations(),
            dict.fromkeys(names, reward),
            dict.fromkeys(names, terminated),
            dict.fromkeys(names, truncated),
            infos,
        )
