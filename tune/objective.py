"""The objective: train what ``sb3-hgat train`` trains with sampled settings, evaluate at
``n_evaluations`` points (reported to the pruner), and score by success rate, return breaking ties."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import optuna

from sb3_hgat.evaluation import Evaluation, TeamEvalCallback
from sb3_hgat.experiment import VALIDATION_SEED, deep_update, make_envs, make_eval_envs, new_model
from sb3_hgat.tune.search_space import SPACES


def score(result: Evaluation) -> float:
    """Success rate, plus less than one episode's worth (of up to 1000) of return to break ties."""
    return result.success_rate + 1e-4 * math.tanh(result.mean_return / 100)


class TrialEvalCallback(TeamEvalCallback):
    """Report each evaluation to the trial; stop training when the pruner says so."""

    def __init__(self, trial: optuna.Trial, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.trial = trial
        self.pruned = False

    def report_last(self) -> float:
        """Report the latest evaluation's score to the trial, at this step; keep its success rate and
        return on the trial (the score alone hides the return where no game succeeds)."""
        last = self.history[-1][1]
        value = score(last)
        self.trial.report(value, self.num_timesteps)
        self.trial.set_user_attr("success_rate", float(last.success_rate))
        self.trial.set_user_attr("mean_return", float(last.mean_return))
        return value

    def _on_event(self) -> bool:
        keep_going = super()._on_event()
        self.report_last()
        if self.trial.should_prune():
            self.pruned = True
            return False
        return keep_going

    def final_score(self) -> float:
        """The score at the end of the budget. SB3's ``EveryNTimesteps`` schedule drifts by the
        rollout's step (evaluations at 37 512, 75 024, 112 536 of 150 000), so its last point can
        fall short of the end; then evaluate once more there."""
        if not self.history or self.history[-1][0] < self.num_timesteps:
            super()._on_event()
            return self.report_last()
        return score(self.history[-1][1])


class Objective:
    """Train one trial's settings on ``base_config``'s task for ``timesteps`` agent-steps.

    :param algo: any of ``sb3-hgat train --algo``'s (HGATSAC, the baselines, SB3's SAC and PPO);
        each gets the same budget and its own search space (sb3_hgat.tune.search_space.SPACES).
    """

    def __init__(self, base_config: dict[str, Any], algo: str = "hgatsac", n_evaluations: int = 4) -> None:
        if algo not in SPACES:
            raise ValueError(f"algo {algo!r} is unknown; known: {', '.join(SPACES)}")
        if n_evaluations < 1:
            raise ValueError(f"n_evaluations must be >= 1, got {n_evaluations}")
        self.base_config = base_config
        self.algo = algo
        self.n_evaluations = n_evaluations

    def config(self, trial: optuna.Trial) -> dict[str, Any]:
        return deep_update({**self.base_config, "algo": self.algo}, SPACES[self.algo](trial))

    def __call__(self, trial: optuna.Trial) -> float:
        config = self.config(trial)
        env = make_envs(config, seed=config["seed"] + trial.number)
        eval_env = make_eval_envs(config, config["eval_episodes"])
        model = new_model(config, env, verbose=0)
        eval_freq = max(1, config["timesteps"] // self.n_evaluations)
        # validation games: settings chosen on the held-out games (EVAL_SEED) would be scored on them too
        callback = TrialEvalCallback(trial, eval_env, eval_freq, config["eval_episodes"], eval_seed=VALIDATION_SEED)
        model.learn(config["timesteps"], callback=callback)
        if callback.pruned:
            raise optuna.TrialPruned(f"pruned at {model.num_timesteps} agent-steps")
        final = callback.final_score()
        if not np.isfinite(final):
            raise FloatingPointError(f"no finite evaluation (last score {final})")
        return final
