"""The parameter-sharing VecEnv: slots, seeding, flags, SB3 compatibility, errors."""

import numpy as np
import pytest
import supersuit as ss
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from sb3_hgat.envs import TASKS, make_vec_env
from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.mpe import MPEGraphEnv
from sb3_hgat.vec_env import MultiAgentVecEnv

simple_spread, simple_tag = scenario("simple_spread"), scenario("simple_tag")


def rollout(env, actions):
    obs = [env.reset()]
    rewards = []
    for a in actions:
        o, r, _, _ = env.step(a)
        obs.append(o)
        rewards.append(r)
    return np.array(obs), np.array(rewards)


def random_actions(env, steps, seed=0):
    rng = np.random.default_rng(seed)
    return rng.random((steps, env.num_envs) + env.action_space.shape, dtype=np.float32)


def test_slots_are_contiguous_per_game():
    env = make_vec_env("navigation", 3, n_envs=4, seed=0)
    assert env.num_envs == 12 and env.n_agents == 3
    obs = env.reset()
    for g, game in enumerate(env.games):
        for i in range(3):
            np.testing.assert_allclose(obs[3 * g + i, :2], game.world.agents[i].state.p_pos, atol=1e-6)


@pytest.mark.parametrize("task", list(TASKS))
def test_same_seed_same_trajectory_other_seed_other_trajectory(task):
    env = make_vec_env(task, n_envs=2)
    actions = random_actions(env, 30)
    env.seed(5)
    first = rollout(env, actions)
    env.seed(5)
    second = rollout(env, actions)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    env.seed(6)
    other = rollout(env, actions)
    assert not np.allclose(first[0][0], other[0][0])
    # games of one env get different seeds
    assert not np.allclose(first[0][0, 0], first[0][0, env.n_agents])


def test_sac_seed_gives_identical_runs():
    def run():
        env = make_vec_env("navigation", 2, n_envs=2)
        model = SAC("MlpPolicy", env, seed=0, learning_starts=50, batch_size=32, policy_kwargs={"net_arch": [16]})
        model.learn(300)
        return model.replay_buffer.observations[: model.replay_buffer.pos].copy()

    np.testing.assert_array_equal(run(), run())


def test_truncation_termination_and_terminal_observation():
    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    env.reset()
    still = np.zeros((6, 5), dtype=np.float32)
    for t in range(1, 26):
        obs, _, dones, infos = env.step(still)
        if t < 25:
            assert not dones.any() and "TimeLimit.truncated" not in infos[0]
    assert dones.all()
    for slot, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True and info["is_success"] is False
        game, agent = divmod(slot, 3)
        # terminal_observation is the last state, the returned obs is the new episode's first
        assert not np.allclose(info["terminal_observation"], obs[slot])
    # a forced success: agents put on the landmarks
    game = env.games[0]
    landmarks = game.pos[3:].copy()
    for agent, p in zip(game.world.agents, landmarks):
        agent.state.p_pos = p.copy()
        agent.state.p_vel = np.zeros(2)
    obs, _, dones, infos = env.step(still)
    assert dones[:3].all() and not dones[3:].any()
    assert all(info["is_success"] and info["TimeLimit.truncated"] is False for info in infos[:3])
    np.testing.assert_allclose(infos[0]["terminal_observation"][:2], landmarks[0], atol=1e-6)


def test_matches_supersuit_recipe_step_for_step():
    n, n_envs, steps = 3, 3, 30
    make = lambda: simple_spread.parallel_env(N=n, continuous_actions=True)  # noqa: E731
    supersuit = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(make()), n_envs, num_cpus=0, base_class="stable_baselines3"
    )
    ours = MultiAgentVecEnv(lambda: MPEGraphEnv(make()), n_envs=n_envs)
    actions = random_actions(ours, steps)
    supersuit.venv.reset(seed=11)  # SuperSuit's own seed() does not reach the games
    ours.seed(11)
    our_obs = [ours.reset()]
    their_obs, their_rewards, our_rewards = [supersuit.venv.reset(seed=11)[0]], [], []
    for a in actions:
        o, r, *_ = supersuit.step(a)
        their_obs.append(o)
        their_rewards.append(r)
        o, r, *_ = ours.step(a)
        our_obs.append(o)
        our_rewards.append(r)
    # the same slot holds the same agent of the same game: self position and velocity agree
    np.testing.assert_allclose(np.array(our_obs)[..., :2], np.array(their_obs)[..., 2:4], atol=1e-5)
    np.testing.assert_allclose(np.array(our_obs)[..., 2:4], np.array(their_obs)[..., 0:2], atol=1e-5)
    np.testing.assert_allclose(our_rewards, their_rewards, atol=1e-5)


@pytest.mark.parametrize("task", list(TASKS))
def test_sb3_sac_learns_on_every_task(task):
    env = make_vec_env(task, n_envs=2, seed=0)
    model = SAC("MlpPolicy", env, seed=0, learning_starts=200, batch_size=64, policy_kwargs={"net_arch": [32, 32]})
    model.learn(2_000)
    assert model.num_timesteps >= 2_000
    values = model.logger.name_to_value
    assert np.isfinite(values["train/critic_loss"]) and np.isfinite(values["train/actor_loss"])
    assert model.replay_buffer.size() * env.num_envs >= 2_000 - env.num_envs  # every slot's transitions kept
    actions, _ = model.predict(env.reset(), deterministic=True)
    assert actions.shape == (env.num_envs, 5) and ((actions >= 0) & (actions <= 1)).all()


def test_works_under_vec_monitor_and_vec_normalize():
    env = VecNormalize(VecMonitor(make_vec_env("pursuit", 3, n_envs=2, seed=0)))
    env.reset()
    actions = random_actions(env, 25)
    for a in actions:
        obs, rewards, dones, infos = env.step(a)
    assert dones.all() and all("episode" in info and info["episode"]["l"] == 25 for info in infos)
    assert np.isfinite(obs).all()


def test_attributes_methods_and_render():
    env = make_vec_env("navigation", 3, n_envs=2, seed=0, render_mode="rgb_array")
    assert env.get_attr("n_agents") == [3] * 6
    assert env.get_attr("max_cycles", indices=[0, 4]) == [25, 25]
    env.set_attr("max_cycles", 10, indices=[3])
    assert [g.max_cycles for g in env.games] == [25, 10]
    env.reset()
    assert env.env_method("is_success", indices=[0, 1]) == [False, False]
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    env.close()


def test_uncontrolled_agents_use_the_given_opponent():
    calls = []

    def stand_still(game, observations):
        calls.append(sorted(observations))
        return {name: np.zeros(5, dtype=np.float32) for name in observations}

    env = make_vec_env("pursuit", 2, n_envs=1, seed=0, opponent=stand_still)
    assert env.controlled == ["adversary_0", "adversary_1"] and env.uncontrolled == ["agent_0", "agent_1"]
    env.reset()
    prey_before = env.games[0].pos[2:4].copy()
    env.step(np.zeros((2, 5), dtype=np.float32))
    assert calls == [["agent_0", "agent_1"]]
    np.testing.assert_allclose(env.games[0].pos[2:4], prey_before)


def test_nan_actions_are_refused_before_they_reach_the_games():
    env = make_vec_env("navigation", 2, n_envs=2, seed=0)
    env.reset()
    actions = np.zeros((4, 5), dtype=np.float32)
    actions[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"slots \[3\] are NaN or infinite"):
        env.step(actions)
    with pytest.raises(ValueError, match="expected actions for 4 slots"):
        env.step(np.zeros((3, 5), dtype=np.float32))


def test_bad_input_raises_with_a_clear_message():
    with pytest.raises(TypeError, match="AEC env.*parallel_env"):
        MultiAgentVecEnv(lambda: simple_spread.env(N=3, continuous_actions=True))
    tag = lambda: MPEGraphEnv(simple_tag.parallel_env(num_good=1, num_adversaries=2, continuous_actions=True))  # noqa: E731
    with pytest.raises(ValueError, match="must share one observation and one action space"):
        MultiAgentVecEnv(tag)
    with pytest.raises(ValueError, match="not controlled and the env has no default_opponent"):
        MultiAgentVecEnv(tag, controlled=lambda name: name.startswith("adversary"))
    with pytest.raises(ValueError, match="not in the env"):
        MultiAgentVecEnv(tag, controlled=["pursuer_0"])
    with pytest.raises(TypeError, match="pettingzoo.ParallelEnv"):
        MultiAgentVecEnv(lambda: object())
