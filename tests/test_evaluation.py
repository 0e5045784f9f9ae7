"""The metric code, checked against policies whose answer is known and against a scripted env."""

import os
import subprocess
import sys

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from sb3_hgat.envs import make_vec_env
from sb3_hgat.envs.navigation import scripted_navigation
from sb3_hgat.evaluation import evaluate


def test_a_controller_that_knows_every_position_succeeds_and_a_motionless_one_fails():
    env = make_vec_env("navigation", 3, n_envs=20, seed=10_000)
    scripted = evaluate(lambda obs: scripted_navigation(obs, 3), env, 100)
    assert scripted.n_episodes == 100 and scripted.success_rate >= 0.95
    assert 5 < scripted.mel < 20 and scripted.mel < scripted.mean_length + 1e-9
    still = evaluate(lambda obs: np.zeros((len(obs), 5), dtype=np.float32), env, 100)
    assert still.success_rate <= 0.02 and still.mean_length == 25
    assert scripted.mean_return > still.mean_return
    # near misses at looser radii: never fewer than the rule's successes, more the looser the radius
    assert scripted.within["0.1"] >= scripted.success_rate and scripted.within["0.2"] >= scripted.within["0.1"]
    assert still.within["0.2"] <= 0.1


def test_a_task_without_a_distance_rule_reports_no_near_misses():
    env = make_vec_env("pursuit", 3, n_envs=4, seed=0)
    result = evaluate(lambda obs: np.zeros((len(obs), 5), dtype=np.float32), env, 4)
    assert result.within == {}


class ScriptedEpisodes(VecEnv):
    """One game of two agents whose episodes have known lengths, successes and rewards."""

    def __init__(self, episodes):
        self.n_agents = 2
        super().__init__(2, spaces.Box(-1, 1, (1,)), spaces.Box(-1, 1, (1,)))
        self.episodes, self.episode, self.t = episodes, 0, 0

    def reset(self):
        return np.zeros((2, 1), dtype=np.float32)

    def step_async(self, actions):
        pass

    def step_wait(self):
        length, success = self.episodes[self.episode % len(self.episodes)]
        self.t += 1
        done = self.t == length
        infos = [{"is_success": success} if done else {} for _ in range(2)]
        if done:
            self.episode, self.t = self.episode + 1, 0
        return self.reset(), np.array([1.0, 3.0], dtype=np.float32), np.array([done, done]), infos

    def close(self):
        pass

    def get_attr(self, name, indices=None):
        return [None, None]

    def set_attr(self, *args, **kwargs):
        pass

    def env_method(self, *args, **kwargs):
        return []

    def env_is_wrapped(self, *args, **kwargs):
        return [False, False]


def test_mel_counts_successful_episodes_only():
    env = ScriptedEpisodes([(3, True), (25, False), (5, True), (10, False)])
    result = evaluate(lambda obs: np.zeros((2, 1)), env, 4)
    assert result.n_episodes == 4 and result.success_rate == 0.5
    assert result.mel == 4.0 and result.mel_std == 1.0  # episodes of 3 and 5 steps
    assert result.mean_length == (3 + 25 + 5 + 10) / 4
    assert result.mean_return == pytest.approx(2.0 * (3 + 25 + 5 + 10) / 4)  # team mean reward 2 per step
    failed = evaluate(lambda obs: np.zeros((2, 1)), ScriptedEpisodes([(4, False)]), 3)
    assert failed.success_rate == 0 and np.isnan(failed.mel)


def test_evaluate_refuses_a_non_team_env():
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    with pytest.raises(ValueError, match="team VecEnv"):
        evaluate(lambda obs: obs, sb3_make_vec_env("Pendulum-v1"), 1)


def test_evaluate_refuses_a_model_whose_action_the_env_does_not_take():
    from sb3_hgat import HGATSAC

    kwargs = {"net_arch": [8], "features_extractor_kwargs": {"embed_dim": 8, "n_heads": 2, "hops": 1}}
    model = HGATSAC("MlpPolicy", make_vec_env("navigation", 3, n_envs=1, action="force"), policy_kwargs=kwargs)
    with pytest.raises(ValueError, match="make_vec_env\\(..., \\*\\*model.task_config\\['env_kwargs'\\]\\)"):
        evaluate(model, make_vec_env("navigation", 3, n_envs=1), 1)  # MPE2's 5-dim action


def test_the_evaluation_callback_logs_the_metrics_and_stops_at_the_threshold(tmp_path):
    import csv

    from conftest import TINY
    from stable_baselines3.common.logger import configure

    from sb3_hgat import HGATSAC
    from sb3_hgat.evaluation import TeamEvalCallback

    model = HGATSAC(
        "MlpPolicy",
        make_vec_env("navigation", 2, n_envs=2, seed=0),
        seed=0,
        learning_starts=100,
        batch_size=32,
        policy_kwargs=TINY,
    )
    callback = TeamEvalCallback(
        make_vec_env("navigation", 2, n_envs=2), eval_freq=300, n_eval_episodes=2, success_threshold=0.0, eval_seed=5
    )
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(3_000, callback=callback)
    assert len(callback.history) == 1 and model.num_timesteps < 400  # stopped at the first evaluation
    rows = list(csv.DictReader(open(tmp_path / "progress.csv")))
    logged = [row for row in rows if row.get("eval/success_rate")]
    assert logged and float(logged[0]["eval/mean_return"]) == callback.history[0][1].mean_return


REPLAY = """
import torch
from sb3_hgat import DGN, HGATSAC, MAAC, G2ANet, MADDPG, make_vec_env
from sb3_hgat.evaluation import evaluate
torch.set_num_threads(1)
tiny = {"net_arch": [16]}
for task, n in [("navigation", 3), ("line", 5), ("polygon", 4), ("pursuit", 4)]:
    for algo in (HGATSAC, MAAC, G2ANet, DGN, MADDPG):
        model = algo("MlpPolicy", make_vec_env(task, n, n_envs=2, seed=0), policy_kwargs=tiny, seed=0)
        print(task, algo.__name__, evaluate(model, make_vec_env(task, n, n_envs=2, seed=10_000), 4).mean_return)
"""


@pytest.mark.slow
def test_every_task_and_model_replays_the_same_games_under_any_hash_seed():
    """Seeded runs are repeatable across processes: nothing in the tasks' layouts or the models'
    construction follows the order of a set of strings (4 games on 2 envs: past an auto-reset)."""
    outputs = [
        subprocess.run(
            [sys.executable, "-c", REPLAY],
            env=dict(os.environ, PYTHONHASHSEED=str(hash_seed)),
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for hash_seed in (1, 2)
    ]
    assert outputs[0].count("\n") == 20 and outputs[0] == outputs[1]
