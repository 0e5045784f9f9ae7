"""What every team algorithm of sb3-hgat shares: the team VecEnv, the team replay buffer, logging
per game, and loading onto another team size.

:class:`TeamAlgorithm` goes before an SB3 off-policy algorithm in the bases
(``class HGATSAC(TeamAlgorithm, SAC)``); it needs the env's ``n_agents`` and graph observations.
"""

from __future__ import annotations

import io
import pathlib
from typing import TYPE_CHECKING, Any, TypeVar

import torch
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, is_vecenv_wrapped

from sb3_hgat.buffers import MultiAgentReplayBuffer
from sb3_hgat.extractors import FlatExtractor
from sb3_hgat.layout import layout_of
from sb3_hgat.mpe import MPEGraphEnv
from sb3_hgat.normalize import check_masks_survive
from sb3_hgat.vec_env import MultiAgentVecEnv


def as_team_vec_env(env: Any) -> VecEnv:
    """A PettingZoo parallel env (MPE2 or one with GraphBox spaces) -> a monitored team VecEnv;
    a team VecEnv passes through (monitored if it is not yet). Anything else: a clear error."""
    if isinstance(env, AECEnv):
        raise TypeError(
            f"{type(env).__name__} is a PettingZoo AEC env; sb3-hgat's algorithms need a parallel one "
            "(the env's parallel_env(), or pettingzoo.utils.conversions.aec_to_parallel)"
        )
    if isinstance(env, ParallelEnv):
        game = env
        first = env.possible_agents[0]
        if layout_of(env.observation_space(first)) is None:
            game = MPEGraphEnv(env)
        env = MultiAgentVecEnv(lambda: game, n_envs=1)
    if not isinstance(env, VecEnv):
        raise TypeError(
            f"sb3-hgat's algorithms need a team VecEnv (sb3_hgat.make_vec_env(...), sb3_hgat.MultiAgentVecEnv) or a "
            f"PettingZoo parallel MPE2 env, got {type(env).__name__}"
        )
    check_team_env(env)
    if not is_vecenv_wrapped(env, VecMonitor):
        env = VecMonitor(env)
    return env


def check_team_env(env: VecEnv) -> int:
    """Validate what sb3-hgat's algorithms need of an env; return its number of agents per game."""
    n_agents = getattr(env, "n_agents", None)
    if n_agents is None:
        raise ValueError(
            f"{type(env).__name__} has no n_agents: sb3-hgat trains teams, so the env must be a "
            "sb3_hgat.MultiAgentVecEnv (sb3_hgat.make_vec_env builds one), possibly under VecMonitor/VecNormalize"
        )
    if not isinstance(env.action_space, spaces.Box):
        raise ValueError(
            f"sb3-hgat's algorithms need continuous (Box) actions, the env has {env.action_space}: build MPE2 envs "
            "with continuous_actions=True"
        )
    if layout_of(env.observation_space) is None:
        raise ValueError(
            f"the observation space {env.observation_space} carries no EntityLayout: sb3-hgat's algorithms need graph "
            "observations; build the env with sb3_hgat.make_vec_env(...) or wrap an MPE2 env in sb3_hgat.MPEGraphEnv"
        )
    check_masks_survive(env)
    return int(n_agents)


class IncompatibleEnvError(ValueError):
    """A saved model cannot run the env it is loaded with (another task, a team size it cannot take)."""


if TYPE_CHECKING:  # what the mixin is mixed into, for the type checker only
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm as _Algorithm
else:
    _Algorithm = object


SelfTeamAlgorithm = TypeVar("SelfTeamAlgorithm", bound="TeamAlgorithm")


class TeamAlgorithm(_Algorithm):
    """Mixin for an SB3 off-policy algorithm that trains one policy shared by a team."""

    n_agents: int
    # the run a model comes from (task, n_agents, env_kwargs, algo), set by sb3_hgat.experiment
    # and saved with the model, so that evaluate/render/curriculum rebuild its env; None if unknown
    task_config: dict[str, Any] | None = None

    @staticmethod
    def _wrap_env(env: GymEnv, verbose: int = 0, monitor_wrapper: bool = True) -> VecEnv:
        return as_team_vec_env(env)

    def _setup_model(self) -> None:
        if self.env is not None:
            self.n_agents = check_team_env(self.env)
        self.replay_buffer_class = self.replay_buffer_class or MultiAgentReplayBuffer
        if not issubclass(self.replay_buffer_class, MultiAgentReplayBuffer):
            raise ValueError(
                f"{type(self).__name__} needs a MultiAgentReplayBuffer, got {self.replay_buffer_class.__name__}"
            )
        self.replay_buffer_kwargs = {**self.replay_buffer_kwargs, "n_agents": self.n_agents}
        super()._setup_model()

    def learn(
        self: SelfTeamAlgorithm,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTeamAlgorithm:
        """SB3's ``learn``; ``log_interval`` counts episodes of each game, not of each agent slot
        (SB3 would count every slot's episode and log ``n_envs`` times per round), and TensorBoard
        runs are named after the class (``HGATSAC_1``), as every SB3 algorithm names its own."""
        return super().learn(
            total_timesteps,
            callback=callback,
            log_interval=log_interval * self.n_envs if log_interval else log_interval,
            tb_log_name=tb_log_name or type(self).__name__,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    @classmethod
    def check_new_env(cls, data: dict[str, Any], env: VecEnv) -> None:
        """Refuse an env the saved model cannot run, with the reason (``data``: what was saved)."""
        saved, new = layout_of(data["observation_space"]), layout_of(env.observation_space)
        if saved is None or new is None or not saved.is_compatible(new):
            raise IncompatibleEnvError(
                f"this model was trained on observations {data['observation_space']} but the env gives "
                f"{env.observation_space}: a model transfers across team sizes (entity counts), not "
                "across tasks with other groups or feature sizes"
            )
        flat = data.get("policy_kwargs", {}).get("features_extractor_class") is FlatExtractor
        if flat and data["observation_space"].shape != env.observation_space.shape:
            trained = (data.get("task_config") or {}).get("n_agents", data.get("n_agents"))
            n_agents = check_team_env(env)
            raise IncompatibleEnvError(
                f"this {cls.__name__} model was trained on teams of {trained} and cannot run {n_agents} agents: "
                "its MLP reads the whole flat observation, whose size grows with the team. Train a new model for this "
                "size, or one whose features_extractor_class reads entities (HGATExtractor), which transfers"
            )
        if data["action_space"] != env.action_space:
            raise IncompatibleEnvError(f"the model acts in {data['action_space']}, the env expects {env.action_space}")

    @classmethod
    def load(  # type: ignore[override]
        cls,
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | ParallelEnv | None = None,
        device: torch.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ):
        """SB3's ``load``; an env with another team size (other entity counts, same groups and
        features) is accepted where the model allows it, and the weights carry over unchanged.
        Another task is refused."""
        if env is not None:
            env = as_team_vec_env(env)
            data, _, _ = load_from_zip_file(path, device=device, load_data=True)
            if data is None:
                raise ValueError(f"{path} holds no saved model data: give a model.zip that {cls.__name__}.save wrote")
            cls.check_new_env(data, env)
            custom_objects = {**(custom_objects or {}), "observation_space": env.observation_space}
        return super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)
