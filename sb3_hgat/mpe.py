"""A PettingZoo ``ParallelEnv`` over an MPE2 scenario that observes the world as an entity graph.

It steps MPE2's own world (physics, rewards) but replaces MPE2's observation vectors with graph
observations, and decides termination from the task's success rule on the scenario's state.
MPE2 itself reports a success on the last step as a truncation; here success always wins, so
``terminated`` and ``truncated`` are never both true and ``info["is_success"]`` is exact.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from pettingzoo import ParallelEnv

from sb3_hgat.graph_obs import GraphObservation
from sb3_hgat.layout import GraphBox
from sb3_hgat.physics import WorldArrays, unsupported


def force_to_action(force: np.ndarray) -> np.ndarray:
    """MPE2 continuous actions ``(..., 5)`` = [no-op, -x, +x, -y, +y] for a force ``(..., 2)`` whose
    components lie in [-1, 1] (MPE2 multiplies by the agent's acceleration)."""
    action = np.zeros(force.shape[:-1] + (5,), dtype=np.float32)
    action[..., 1], action[..., 2] = np.maximum(-force[..., 0], 0), np.maximum(force[..., 0], 0)
    action[..., 3], action[..., 4] = np.maximum(-force[..., 1], 0), np.maximum(force[..., 1], 0)
    return action


ACTIONS = ("mpe", "force")


def default_groups(world: Any) -> dict[str, list[int]]:
    """Group an arbitrary MPE2 world by entity kind: agents, adversaries, landmarks."""
    groups: dict[str, list[int]] = {"agents": [], "adversaries": [], "landmarks": []}
    for i, entity in enumerate(world.entities):
        if i >= len(world.agents):
            groups["landmarks"].append(i)
        elif getattr(entity, "adversary", False):
            groups["adversaries"].append(i)
        else:
            groups["agents"].append(i)
    return {name: members for name, members in groups.items() if members}


class MPEGraphEnv(ParallelEnv):
    """MPE2 world + graph observations + a task's success rule, as a PettingZoo parallel env.

    A task subclasses it and overrides :meth:`is_success` (and :meth:`rewards` where it departs
    from MPE2's); used as it is on any MPE2 env, episodes never succeed and rewards are MPE2's.

    :param raw_env: an MPE2 env (``raw_env``, ``env`` or ``parallel_env``; it is unwrapped) built
        with ``continuous_actions=True``.
    :param groups: group name -> indices into ``world.entities``; defaults to :func:`default_groups`.
    :param max_cycles: episode length; defaults to the MPE2 env's.
    :param action: ``"mpe"`` for MPE2's own continuous action (5 numbers in [0, 1]: no-op, -x, +x,
        -y, +y) or ``"force"`` for the paper's (a force in [-1, 1]^2, X and Y acceleration, which
        can hold an agent still with zeros); every agent of the env gets it.
    :param observation_kwargs: ``radius``, ``nearest_k``, ``max_entities`` for :class:`GraphObservation`.
    """

    metadata = {"render_modes": ["rgb_array"], "name": "mpe_graph", "is_parallelizable": True}
    # group -> task features appended to each of its entities' observations (see entity_features)
    extra_features: dict[str, int] = {}

    def __init__(
        self,
        raw_env: Any,
        *,
        groups: Mapping[str, Sequence[int]] | None = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
        action: str = "mpe",
        **observation_kwargs: Any,
    ) -> None:
        raw = getattr(raw_env, "unwrapped", raw_env)
        if not hasattr(raw, "world") or not hasattr(raw, "scenario"):
            raise TypeError(
                f"{type(raw_env).__name__} is not an MPE2 env (it has no .world/.scenario); "
                "pass an mpe2 raw_env / env / parallel_env, or wrap your own env in an "
                "sb3_hgat-compatible ParallelEnv whose observation space is a GraphBox"
            )
        if not raw.continuous_actions:
            raise ValueError(
                f"{raw.metadata.get('name', 'this MPE2 env')} was built with discrete actions; "
                "SAC needs continuous ones: build it with continuous_actions=True"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {ACTIONS}, got {action!r}")
        self.raw = raw
        self.action = action
        self.world = raw.world
        self.metadata = {**self.metadata, "name": f"{raw.metadata.get('name', 'mpe')}_graph"}
        self.max_cycles = raw.max_cycles if max_cycles is None else max_cycles
        self.render_mode = render_mode
        self.possible_agents = [agent.name for agent in self.world.agents]
        self.agents: list[str] = []
        self.groups = dict(default_groups(self.world) if groups is None else groups)
        self._builders = self._make_builders(observation_kwargs)
        self.observation_spaces = {}
        for builder in self._builders:
            space = GraphBox(builder.layout)
            for i in builder.observers:
                self.observation_spaces[self.possible_agents[i]] = space
        if action == "force":
            force = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
            self.action_spaces = dict.fromkeys(self.possible_agents, force)
        else:
            self.action_spaces = {name: raw.action_space(name) for name in self.possible_agents}
        self.steps = 0
        self.pos = self.vel = np.zeros((len(self.world.entities), 2))
        # MPE2's physics as array arithmetic where it covers the world, else MPE2's own step
        self.physics = None if unsupported(raw) else WorldArrays(self.world)

    def _make_builders(self, observation_kwargs: dict[str, Any]) -> list[GraphObservation]:
        """One builder per set of agents that belong to the same groups."""
        classes: dict[tuple[str, ...], list[int]] = {}
        for i in range(len(self.world.agents)):
            key = tuple(name for name, members in self.groups.items() if i in members)
            classes.setdefault(key, []).append(i)
        return [
            GraphObservation(self.groups, obs, extra_features=self.extra_features, **observation_kwargs)
            for obs in classes.values()
        ]

    def observation_space(self, agent: str) -> gym.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gym.Space:
        return self.action_spaces[agent]

    def from_force(self, force: np.ndarray) -> np.ndarray:
        """Actions in this env's action space ``(..., 5)`` or ``(..., 2)`` that push with
        ``force (..., 2)`` (clipped to [-1, 1]): how scripted agents act under either action."""
        force = np.clip(force, -1.0, 1.0).astype(np.float32)
        return force if self.action == "force" else force_to_action(force)

    def _to_mpe(self, action: np.ndarray) -> np.ndarray:
        if self.action == "force":
            return force_to_action(np.clip(action, -1.0, 1.0))
        return np.clip(action, 0.0, 1.0)

    def _read_state(self) -> None:
        if self.physics is None:
            self.pos = np.array([e.state.p_pos for e in self.world.entities])
            self.vel = np.array([e.state.p_vel for e in self.world.entities])
        else:
            self.pos, self.vel = self.physics.pos.copy(), self.physics.vel.copy()
        self.update_task_state()

    def update_task_state(self) -> None:
        """Called whenever the state has been read (at reset and after every step): where a task
        computes once what both its success rule and its rewards need."""

    def entity_features(self) -> dict[str, np.ndarray]:
        """The task features of the groups in ``extra_features``: group -> (entities, F), rows in
        ``world.entities`` order (what the state holds that positions and velocities do not)."""
        return {}

    def _observations(self) -> dict[str, np.ndarray]:
        obs = {}
        extra = self.entity_features()
        for builder in self._builders:
            flat = builder.observe(self.pos, self.vel, extra)
            for row, i in enumerate(builder.observers):
                obs[self.possible_agents[i]] = flat[row]
        return obs

    def is_success(self) -> bool:
        """The task's success rule on the current state (``self.pos``, ``self.vel``)."""
        return False

    def success_distance(self) -> float | None:
        """How far the team is from a distance rule's success: the distance the rule's radius is
        held against (None where success is not a distance). Reported in ``info``, so that an
        evaluation can count near misses at looser radii."""
        return None

    def rewards(self) -> Sequence[float]:
        """Per-agent rewards for the step just taken, in ``possible_agents`` order: MPE2's."""
        if self.physics is None:  # MPE2's own step has computed them
            return [self.raw.rewards[name] for name in self.possible_agents]
        raw, world = self.raw, self.world
        if raw.local_ratio is None:
            return [float(raw.scenario.reward(agent, world)) for agent in world.agents]
        shared = float(raw.scenario.global_reward(world)) * (1 - raw.local_ratio)
        return [shared + float(raw.scenario.reward(agent, world)) * raw.local_ratio for agent in world.agents]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.raw.reset(seed=seed, options=options)
        if self.physics is not None:
            self.physics.refresh()  # a scenario's reset may change entity properties
        self.agents = self.possible_agents[:]
        self.steps = 0
        self._read_state()
        return self._observations(), {name: {} for name in self.agents}

    def step(self, actions: Mapping[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        raw = self.raw
        if self.physics is None:
            for i, name in enumerate(self.possible_agents):
                raw.current_actions[i] = self._to_mpe(actions[name])
            raw._execute_world_step()
        else:
            self.physics.step(self._to_mpe(np.stack([actions[name] for name in self.possible_agents])))
        raw.steps += 1
        self.steps += 1
        self._read_state()
        success = bool(self.is_success())
        truncated = (not success) and self.steps >= self.max_cycles
        names = self.possible_agents
        rewards = dict(zip(names, map(float, self.rewards())))
        terminations = dict.fromkeys(names, success)
        truncations = dict.fromkeys(names, truncated)
        distance = self.success_distance()
        info = {"is_success": success} if distance is None else {"is_success": success, "success_distance": distance}
        infos = {name: dict(info) for name in names}
        observations = self._observations()
        if success or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() needs render_mode='rgb_array'")
            return None
        self.raw.render_mode = "rgb_array"
        return self.raw.render()

    def close(self) -> None:
        self.raw.close()

    def state(self) -> np.ndarray:
        return np.concatenate([self.pos, self.vel], axis=1).ravel().astype(np.float32)
