"""Cooperative navigation (MPE2 ``simple_spread_v3``): N agents must cover N landmarks.

Observation: self [position, velocity]; groups ``agents`` (the N - 1 teammates) and
``landmarks`` (N), each entity as [relative position, velocity].
Reward: MPE2's (half the shared negative sum of landmark-to-nearest-agent distances, half the
agent's own collision penalty).
Success: every landmark within 0.1 of some agent; the episode ends there.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from mpe2 import simple_spread_v3

from sb3_hgat.mpe import MPEGraphEnv

COVER_RADIUS = 0.1


class NavigationEnv(MPEGraphEnv):
    def __init__(self, n_agents: int = 3, max_cycles: int = 25, render_mode: str | None = None, **kwargs: Any):
        raw = simple_spread_v3.raw_env(N=n_agents, max_cycles=max_cycles, continuous_actions=True)
        groups = {"agents": range(n_agents), "landmarks": range(n_agents, 2 * n_agents)}
        super().__init__(raw, groups=groups, max_cycles=max_cycles, render_mode=render_mode, **kwargs)
        self.metadata = {**self.metadata, "name": "navigation"}
        self.n_agents = n_agents

    def is_success(self) -> bool:
        n = self.n_agents
        agents, landmarks = self.pos[:n], self.pos[n:]
        dist = np.linalg.norm(landmarks[:, None, :] - agents[None, :, :], axis=-1)  # (L, A)
        return bool((dist.min(axis=1) < COVER_RADIUS).all())
