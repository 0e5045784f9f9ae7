"""The paper's metrics: success rate (S%), mean episode length of successful episodes (MEL), return.

An episode is one game's (the team's), not one agent's: it succeeds when the task's success rule
holds (``info["is_success"]`` on its last step), and its return is the sum over steps of the
team's mean reward.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import EveryNTimesteps
from stable_baselines3.common.vec_env import VecEnv

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Evaluation:
    """Metrics over ``n_episodes`` team episodes (MEL over the successful ones only; NaN if none)."""

    n_episodes: int
    success_rate: float
    success_std: float
    mel: float
    mel_std: float
    mean_return: float
    return_std: float
    mean_length: float
    # S% had the rule's radius been each of these (a task with a distance rule; empty otherwise)
    within: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def __str__(self) -> str:
        return (
            f"S% {100 * self.success_rate:.1f}  MEL {self.mel:.2f} ± {self.mel_std:.2f}  "
            f"return {self.mean_return:.2f} ± {self.return_std:.2f}  ({self.n_episodes} episodes)"
        )


LOOSER_RADII = (0.1, 0.2)


def evaluate(
    model: Any,
    env: VecEnv,
    n_episodes: int = 100,
    deterministic: bool = True,
    radii: tuple[float, ...] = LOOSER_RADII,
) -> Evaluation:
    """Run ``model`` (anything with SB3's ``predict``, or a callable obs -> actions) on a team VecEnv.

    Each game plays ``n_episodes / n_games`` episodes (the first games one more when it does not
    divide), so short episodes are not over-counted, as in SB3's ``evaluate_policy``. Where the
    task's success is a distance, ``within`` also gives the share of episodes that came within
    each of ``radii`` at some step: a near miss shows.
    """
    n_agents = int(getattr(env, "n_agents", 0))
    if n_agents < 1:
        raise ValueError("evaluate() needs a team VecEnv with n_agents (sb3_hgat.make_vec_env builds one)")
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    n_games = env.num_envs // n_agents
    targets = np.array([(n_episodes + g) // n_games for g in range(n_games)])
    if hasattr(model, "predict"):
        acts_in = getattr(model, "action_space", env.action_space)
        if acts_in.shape != env.action_space.shape:
            raise ValueError(
                f"the model acts in {acts_in} but the env takes {env.action_space}: build the env with "
                f"the model's settings, make_vec_env(..., **model.task_config['env_kwargs']) "
                f"(the action is one of them: 'force' or 'mpe')"
            )
        policy: Policy = lambda obs: model.predict(obs, deterministic=deterministic)[0]  # noqa: E731
    else:
        policy = model
    counts = np.zeros(n_games, dtype=int)
    episodes: list[tuple[float, int, bool, float]] = []  # return, length, success, nearest distance
    running_return = np.zeros(n_games)
    running_length = np.zeros(n_games, dtype=int)
    running_nearest = np.full(n_games, np.inf)  # the episode's least success distance so far
    obs = env.reset()
    while (counts < targets).any():
        obs, rewards, dones, infos = env.step(policy(np.asarray(obs)))
        running_return += rewards.reshape(n_games, n_agents).mean(1)
        running_length += 1
        distance = np.array([infos[g * n_agents].get("success_distance", np.nan) for g in range(n_games)])
        running_nearest = np.fmin(running_nearest, distance)
        for g in np.flatnonzero(dones.reshape(n_games, n_agents)[:, 0]):
            if counts[g] < targets[g]:
                success = bool(infos[g * n_agents].get("is_success", False))
                episodes.append((running_return[g], running_length[g], success, running_nearest[g]))
                counts[g] += 1
            running_return[g] = 0.0
            running_length[g] = 0
            running_nearest[g] = np.inf
    returns, lengths, successes, nearest = (np.array(column) for column in zip(*episodes))
    won = lengths[successes]
    within = {} if np.isinf(nearest).all() else {f"{r:g}": float((nearest < r).mean()) for r in radii}
    return Evaluation(
        n_episodes=len(returns),
        success_rate=float(successes.mean()),
        success_std=float(successes.std()),
        mel=float(won.mean()) if won.size else float("nan"),
        mel_std=float(won.std()) if won.size else float("nan"),
        mean_return=float(returns.mean()),
        return_std=float(returns.std()),
        mean_length=float(lengths.mean()),
        within=within,
    )


class TeamEvalCallback(EveryNTimesteps):
    """Evaluate every ``eval_freq`` agent-steps; log ``eval/success_rate``, ``eval/mel``,
    ``eval/mean_return`` to SB3's logger (TensorBoard shows them) and optionally stop training
    once the success rate reaches ``success_threshold``. With ``eval_seed`` every evaluation plays
    the same games, so the points of a curve differ by the policy only. SB3's ``EveryNTimesteps``
    keeps the schedule; the evaluation is this callback's own event. With ``log_path`` each
    evaluation is also appended to a JSON-lines file, and the ones already there (a resumed run's)
    start the history.
    """

    def __init__(
        self,
        eval_env: VecEnv,
        eval_freq: int = 10_000,
        n_eval_episodes: int = 100,
        success_threshold: float | None = None,
        eval_seed: int | None = None,
        verbose: int = 0,
        log_path: str | Path | None = None,
    ) -> None:
        super().__init__(eval_freq, callback=None)  # type: ignore[arg-type]
        self.verbose = verbose
        self.eval_env = eval_env
        self.eval_seed = eval_seed
        self.n_eval_episodes = n_eval_episodes
        self.success_threshold = success_threshold
        self.log_path = None if log_path is None else Path(log_path)
        self.history: list[tuple[int, Evaluation]] = []
        self.stopped = False  # the success threshold met at the start
        if self.log_path is not None and self.log_path.is_file():
            for line in self.log_path.read_text().splitlines():
                entry = json.loads(line)
                self.history.append((entry.pop("timesteps"), Evaluation(**entry)))

    def _on_training_start(self) -> None:
        # a run killed at an evaluation goes on from that step's checkpoint: evaluate there, as an
        # unbroken run did, not a VecEnv step later
        self.stopped = not super()._on_step()

    def _on_step(self) -> bool:
        return not self.stopped and super()._on_step()

    def _on_event(self) -> bool:
        if self.eval_seed is not None:
            self.eval_env.seed(self.eval_seed)
        result = evaluate(self.model, self.eval_env, self.n_eval_episodes)
        self.history.append((self.num_timesteps, result))
        if self.log_path is not None:
            with self.log_path.open("a") as log:
                log.write(json.dumps({"timesteps": self.num_timesteps, **result.as_dict()}) + "\n")
        self.logger.record("eval/success_rate", result.success_rate)
        self.logger.record("eval/mean_return", result.mean_return)
        self.logger.record("eval/mean_ep_length", result.mean_length)
        if result.success_rate > 0:
            self.logger.record("eval/mel", result.mel)
        self.logger.dump(self.num_timesteps)
        if self.verbose:
            print(f"eval at {self.num_timesteps} agent-steps: {result}")
        return self.success_threshold is None or result.success_rate < self.success_threshold
