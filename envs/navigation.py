"""Cooperative navigation (MPE2 ``simple_spread_v3``): N agents must cover N landmarks.

Observation: self [position, velocity]; groups ``agents`` (the N - 1 teammates) and
``landmarks`` (N), each entity as [relative position, velocity].
Reward: MPE2's (half the shared negative sum of landmark-to-nearest-agent distances, half the
agent's own collision penalty).
Success: every landmark within 0.1 of some agent; the episode ends there.
Optional success bonus (``success_bonus=b``, off by default): b to every agent at the step of
success. The rule's edge is otherwise a faint signal: the distance term differs by a few hundredths
a step between 0.1 and 0.15, and learned teams came near success far more often than they met it
(benchmarks/results/ablations.md, "success bonus").
Optional coverage feature (``coverage=True``, off by default): each landmark's features gain its
distance to its nearest agent, the quantity the reward and the success rule read. An observer sees
every position, but HGAT encodes each entity alone and attends from the observer only, so without
it no layer computes how far a landmark is from a teammate: whether someone else covers it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_hgat.envs.control import steer_to_slots
from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.mpe import MPEGraphEnv, force_to_action

COVER_RADIUS = 0.1


class NavigationEnv(MPEGraphEnv):
    def __init__(
        self,
        n_agents: int = 3,
        max_cycles: int = 25,
        render_mode: str | None = None,
        success_bonus: float = 0.0,
        coverage: bool = False,
        **kwargs: Any,
    ):
        if success_bonus < 0:
            raise ValueError(f"success_bonus must be >= 0, got {success_bonus}")
        self.success_bonus = success_bonus
        self.extra_features = {"landmarks": 1} if coverage else {}  # read by the observation builders
        raw = scenario("simple_spread").raw_env(N=n_agents, max_cycles=max_cycles, continuous_actions=True)
        groups = {"agents": range(n_agents), "landmarks": range(n_agents, 2 * n_agents)}
        super().__init__(raw, groups=groups, max_cycles=max_cycles, render_mode=render_mode, **kwargs)
        self.metadata = {**self.metadata, "name": "navigation"}
        self.n_agents = n_agents
        agents = self.world.agents
        sizes = np.array([a.size for a in agents])
        self._touch = sizes[:, None] + sizes[None, :]  # MPE2's collision distance of each pair
        self._collides = np.array([a.collide for a in agents])

    def update_task_state(self) -> None:
        """Each landmark's distance to its nearest agent, which the success rule and the reward read."""
        n = self.n_agents
        agents, landmarks = self.pos[:n], self.pos[n:]
        self.nearest = np.sqrt(np.square(agents[None] - landmarks[:, None]).sum(-1)).min(axis=1)  # (L,)

    def entity_features(self) -> dict[str, np.ndarray]:
        """With ``coverage``: each landmark's distance to its nearest agent."""
        if not self.extra_features:
            return {}
        features = np.zeros((len(self.world.entities), 1), dtype=np.float32)
        features[self.n_agents : 2 * self.n_agents, 0] = self.nearest
        return {"landmarks": features}

    def success_distance(self) -> float:
        """The least covered landmark's distance to its nearest agent."""
        return float(self.nearest.max())

    def is_success(self) -> bool:
        return self.success_distance() < COVER_RADIUS

    def rewards(self) -> np.ndarray:
        """MPE2's simple_spread reward as array arithmetic (its scenario's loops over agent pairs
        and landmarks cost more than the physics), plus the success bonus."""
        n, scenario = self.n_agents, self.raw.scenario
        agents = self.pos[:n]
        shared = -np.cumsum(self.nearest)[-1]  # summed in landmark order, as MPE2 does
        stage = scenario.CURRICULUM_STAGES[scenario.curriculum_stage]
        own = np.zeros(n)
        if not scenario.curriculum or stage["collision_penalty"]:
            gap = np.sqrt(np.square(agents[:, None] - agents[None]).sum(-1))
            touching = (gap < self._touch) & ~np.eye(n, dtype=bool)
            own = -touching.sum(axis=1).astype(np.float64) * self._collides
        ratio = self.raw.local_ratio
        rewards = own if ratio is None else shared * (1 - ratio) + own * ratio
        if self.success_bonus and self.is_success():  # the episode ends here
            rewards = rewards + self.success_bonus
        return rewards


def scripted_navigation(observations: np.ndarray, n_agents: int, gain: float = 4.0, damping: float = 1.0) -> np.ndarray:
    """A controller that knows every position: each game's agents take their Hungarian-assigned
    landmarks and brake on arrival. ``observations (games * n_agents, D)`` -> actions ``(..., 5)``.

    It shows the task is solvable and checks the metric code (its S% is near 100)."""
    from sb3_hgat.layout import EntityGroup, EntityLayout

    layout = EntityLayout(4, (EntityGroup("agents", n_agents - 1, 4), EntityGroup("landmarks", n_agents, 4)))
    if observations.shape[-1] != layout.flat_dim:
        raise ValueError(
            f"observations of size {observations.shape[-1]}, but navigation with {n_agents} agents and the "
            f"default observation gives {layout.flat_dim}: the scripted team reads plain observations "
            "(no coverage, radius, nearest_k or max_entities)"
        )
    own, groups = layout.unpack(observations)
    pos, vel = own[:, :2], own[:, 2:]
    landmarks = pos[:, None, :] + groups["landmarks"].features[..., :2]  # absolute, (A, L, 2)
    actions = np.empty((len(observations), 5), dtype=np.float32)
    for game in range(len(observations) // n_agents):  # one small assignment per game
        rows = slice(game * n_agents, (game + 1) * n_agents)
        actions[rows] = force_to_action(steer_to_slots(pos[rows], vel[rows], landmarks[rows][0], gain, damping))
    return actions
