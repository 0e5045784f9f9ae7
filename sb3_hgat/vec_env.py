"""PettingZoo parallel envs as one SB3 ``VecEnv`` with a slot per controlled agent.

One shared policy acts for every controlled agent of every game: slot ``game * n_agents + agent``.
What SuperSuit 3.11 gets wrong with SB3 2.9 and gymnasium 1.x is right here: ``seed()`` seeds the
next reset of every game (``seed + game``), ``TimeLimit.truncated`` marks time-outs (and only
them), and every slot's last info carries ``terminal_observation`` and ``is_success``. Agents that
are not controlled (the prey in pursuit) act through an opponent policy.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from pettingzoo import AECEnv, ParallelEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn


class Opponent(Protocol):
    """Acts for the agents that are not controlled: ``(game env, their observations) -> actions``."""

    def __call__(self, env: ParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]: ...


class ModelOpponent:
    """An opponent from anything with SB3's ``predict`` (a frozen model of an earlier run, say)."""

    def __init__(self, model: Any, deterministic: bool = True) -> None:
        self.model = model
        self.deterministic = deterministic

    def __call__(self, env: ParallelEnv, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        names = list(observations)
        actions, _ = self.model.predict(np.stack([observations[n] for n in names]), deterministic=self.deterministic)
        return dict(zip(names, actions))


def _as_opponent(opponent: Any) -> Opponent | None:
    if opponent is None or callable(opponent) and not hasattr(opponent, "predict"):
        return opponent
    if hasattr(opponent, "predict"):
        return ModelOpponent(opponent)
    raise TypeError(f"opponent must be callable (env, observations) -> actions or have predict(), got {opponent!r}")


def team_shape(rows: int, n_agents: int, reader: str) -> tuple[int, int]:
    """(teams, agents) of ``rows`` observations that a module reading whole teams gets: teams of
    ``n_agents`` one after the other (the team VecEnv's slot order and the replay buffer's), or a
    single agent alone; anything else is refused, naming the ``reader``."""
    if rows % n_agents == 0:
        return rows // n_agents, n_agents
    if rows == 1:
        return 1, 1
    raise ValueError(
        f"{reader} reads whole teams of {n_agents} agents, one after the other, or a single agent; "
        f"got {rows} observations"
    )


class MultiAgentVecEnv(VecEnv):
    """An SB3 ``VecEnv`` over ``n_envs`` PettingZoo parallel games, one slot per controlled agent.

    :param env_fn: builds one game (a ``pettingzoo.ParallelEnv``); called ``n_envs`` times.
    :param n_envs: number of games stepped together.
    :param controlled: which agents the policy controls: a list of names, or a predicate on the
        name; all agents by default. They must share one observation and one action space.
    :param opponent: acts for the other agents: a callable ``(env, observations) -> actions`` or
        a model with ``predict``; defaults to the game's ``default_opponent`` attribute.
    """

    task: str | None = None  # the registered task's name, where sb3_hgat.make_vec_env built it

    def __init__(
        self,
        env_fn: Callable[[], ParallelEnv],
        n_envs: int = 1,
        controlled: Sequence[str] | Callable[[str], bool] | None = None,
        opponent: Opponent | Any | None = None,
    ) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self.games = [env_fn() for _ in range(n_envs)]
        first = self.games[0]
        if isinstance(first, AECEnv):
            raise TypeError(
                f"{type(first).__name__} is a PettingZoo AEC env; MultiAgentVecEnv needs a parallel "
                "one: use the env's parallel_env() or pettingzoo.utils.conversions.aec_to_parallel(env)"
            )
        if not isinstance(first, ParallelEnv):
            raise TypeError(f"env_fn must build a pettingzoo.ParallelEnv, got {type(first).__name__}")
        agents = list(first.possible_agents)
        if controlled is None:
            names = agents
        elif callable(controlled):
            names = [a for a in agents if controlled(a)]
        else:
            unknown = sorted(set(controlled) - set(agents))
            if unknown:
                raise ValueError(f"controlled agents {unknown} are not in the env; its agents: {agents}")
            names = [a for a in agents if a in set(controlled)]
        if not names:
            raise ValueError(f"no agent is controlled; the env's agents: {agents}")
        self.controlled = names
        self.uncontrolled = [a for a in agents if a not in set(names)]
        self.n_agents = len(names)
        self.n_envs = n_envs
        observation_space = first.observation_space(names[0])
        action_space = first.action_space(names[0])
        for name in names[1:]:
            if first.observation_space(name) != observation_space or first.action_space(name) != action_space:
                raise ValueError(
                    f"controlled agents must share one observation and one action space for a shared "
                    f"policy: {names[0]!r} has {observation_space} / {action_space} but {name!r} has "
                    f"{first.observation_space(name)} / {first.action_space(name)}; control a subset "
                    "with `controlled=` and drive the others with `opponent=`"
                )
        self.opponent = _as_opponent(opponent if opponent is not None else getattr(first, "default_opponent", None))
        if self.uncontrolled and self.opponent is None:
            raise ValueError(
                f"agents {self.uncontrolled} are not controlled and the env has no default_opponent: "
                "pass opponent=(env, observations) -> actions, or a model with predict()"
            )
        self.render_mode = getattr(first, "render_mode", None)
        super().__init__(n_envs * self.n_agents, observation_space, action_space)
        self._game_seeds: list[int | None] = [None] * n_envs
        self._last_obs: list[dict[str, np.ndarray]] = [{} for _ in range(n_envs)]
        self._actions: np.ndarray | None = None
        self._obs = np.zeros((self.num_envs,) + observation_space.shape, dtype=observation_space.dtype)

    # -- seeding and reset -------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed the next reset: game ``g`` resets with ``seed + g``; returns each slot's seed."""
        self._game_seeds = [None if seed is None else seed + g for g in range(self.n_envs)]
        return [s for s in self._game_seeds for _ in range(self.n_agents)]

    def _reset_game(self, g: int, seed: int | None = None) -> None:
        options = self._options[g * self.n_agents] or None
        observations, infos = self.games[g].reset(seed=seed, options=options)
        self._last_obs[g] = observations
        self._write_obs(g, observations)
        for i in range(self.n_agents):
            self.reset_infos[g * self.n_agents + i] = infos.get(self.controlled[i], {})

    def reset(self) -> np.ndarray:
        for g in range(self.n_envs):
            self._reset_game(g, self._game_seeds[g])
        self._game_seeds = [None] * self.n_envs
        self._reset_options()
        return self._obs.copy()

    def _write_obs(self, g: int, observations: dict[str, np.ndarray]) -> None:
        base = g * self.n_agents
        for i, name in enumerate(self.controlled):
            self._obs[base + i] = observations[name]

    # -- stepping ------------------------------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"expected actions for {self.num_envs} slots, got shape {actions.shape}")
        if np.issubdtype(actions.dtype, np.floating) and not np.isfinite(actions).all():
            bad = sorted({int(s) for s in np.flatnonzero(~np.isfinite(actions).reshape(self.num_envs, -1).all(1))})
            raise ValueError(f"actions for slots {bad[:10]} are NaN or infinite: the policy has diverged")
        self._actions = actions.reshape((self.n_envs, self.n_agents) + actions.shape[1:])

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async() must come first"
        n = self.n_agents
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for g, game in enumerate(self.games):
            actions = dict(zip(self.controlled, self._actions[g]))
            if self.uncontrolled:
                previous = self._last_obs[g]
                actions.update(self.opponent(game, {a: previous[a] for a in self.uncontrolled}))
            observations, reward, terminated, truncated, info = game.step(actions)
            self._last_obs[g] = observations
            base = g * n
            ends = [terminated[a] or truncated[a] for a in self.controlled]
            game_over = not game.agents or all(ends)
            if any(ends) and not game_over:
                raise NotImplementedError(
                    "some controlled agents finished before the others; MultiAgentVecEnv needs "
                    "every controlled agent of a game to finish at the same step"
                )
            for i, name in enumerate(self.controlled):
                rewards[base + i] = reward[name]
                slot_info = dict(info.get(name, {}))
                if game_over:
                    slot_info["TimeLimit.truncated"] = bool(truncated[name] and not terminated[name])
                    slot_info["terminal_observation"] = observations[name]
                    slot_info["is_success"] = bool(slot_info.get("is_success", False))
                infos[base + i] = slot_info
            dones[base : base + n] = game_over
            if game_over:
                self._reset_game(g)
            else:
                self._write_obs(g, observations)
        return self._obs.copy(), rewards, dones, infos

    # -- the rest of the VecEnv API --------------------------------------------------------------
    def _game_indices(self, indices: VecEnvIndices) -> list[int]:
        """Slots -> the games they belong to (each game once, in order)."""
        slots: Iterable[int] = self._get_indices(indices)
        return list(dict.fromkeys(s // self.n_agents for s in slots))

    def _per_slot(self, indices: VecEnvIndices, values: dict[int, Any]) -> list[Any]:
        return [values[s // self.n_agents] for s in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        values = {g: getattr(self.games[g], attr_name) for g in self._game_indices(indices)}
        return self._per_slot(indices, values)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for g in self._game_indices(indices):
            setattr(self.games[g], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        values = {
            g: getattr(self.games[g], method_name)(*method_args, **method_kwargs) for g in self._game_indices(indices)
        }
        return self._per_slot(indices, values)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [game.render() for game in self.games]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """The rgb_array frame of game 0."""
        return self.games[0].render()

    def close(self) -> None:
        for game in self.games:
            game.close()
