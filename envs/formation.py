"""Line and regular-polygon formation (MPE2 ``simple_line_v1`` and ``simple_formation_v1``).

Line: N agents must spread evenly along the segment that starts at landmark 0 (1.25 long,
towards landmark 1). Polygon: N agents must stand on a circle of radius 0.5 around the landmark,
evenly spaced, the first slot at the smallest angle any agent has (MPE2's rule).
Observation: self [position, velocity]; groups ``agents`` (teammates) and ``landmarks``.
Reward: MPE2's shared reward, minus the mean distance of agents to their assigned slots.
Success: every agent within 0.05 of its slot under the Hungarian assignment (as MPE2 has it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.mpe import MPEGraphEnv

SLOT_RADIUS = 0.05


def assigned_slot_distances(agents: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """Distance of each agent to its slot under the Hungarian (minimum total distance) assignment."""
    dist = np.linalg.norm(agents[:, None, :] - slots[None, :, :], axis=-1)
    rows, cols = linear_sum_assignment(dist)
    return dist[rows, cols]


class _FormationEnv(MPEGraphEnv):
    def __init__(self, raw: Any, n_agents: int, n_landmarks: int, name: str, max_cycles: int, **kwargs: Any):
        groups = {"agents": range(n_agents), "landmarks": range(n_agents, n_agents + n_landmarks)}
        super().__init__(raw, groups=groups, max_cycles=max_cycles, **kwargs)
        self.metadata = {**self.metadata, "name": name}
        self.n_agents = n_agents

    def slots(self) -> np.ndarray:
        raise NotImplementedError

    def update_task_state(self) -> None:
        """Each agent's distance to its slot under the Hungarian assignment, which the success
        rule and MPE2's reward both read."""
        self.slot_distances = assigned_slot_distances(self.pos[: self.n_agents], self.slots())

    def success_distance(self) -> float:
        """The farthest agent's distance to its slot (under the Hungarian assignment)."""
        return float(self.slot_distances.max())

    def rewards(self) -> np.ndarray:
        """MPE2's shared reward (its scenario's ``global_reward``), from the assignment computed once."""
        return np.full(self.n_agents, -np.mean(np.clip(self.slot_distances, 0, 2)))

    def is_success(self) -> bool:
        return self.success_distance() < SLOT_RADIUS


class LineEnv(_FormationEnv):
    def __init__(self, n_agents: int = 5, max_cycles: int = 25, **kwargs: Any):
        raw = scenario("simple_line").raw_env(N=n_agents, max_cycles=max_cycles, continuous_actions=True)
        super().__init__(raw, n_agents, 2, "line", max_cycles, **kwargs)

    def slots(self) -> np.ndarray:
        return np.asarray(self.raw.scenario._expected_positions)


class PolygonEnv(_FormationEnv):
    def __init__(self, n_agents: int = 4, max_cycles: int = 25, **kwargs: Any):
        raw = scenario("simple_formation").raw_env(N=n_agents, max_cycles=max_cycles, continuous_actions=True)
        super().__init__(raw, n_agents, 1, "polygon", max_cycles, **kwargs)

    def slots(self) -> np.ndarray:
        centre = self.pos[self.n_agents]
        rel = self.pos[: self.n_agents] - centre
        theta_min = np.mod(np.arctan2(rel[:, 1], rel[:, 0]), 2 * np.pi).min()
        angles = theta_min + np.arange(self.n_agents) * (2 * np.pi / self.n_agents)  # as MPE2 places them
        radius = self.raw.scenario.TARGET_RADIUS
        return centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
