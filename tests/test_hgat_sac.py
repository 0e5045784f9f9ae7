"""HGATSAC: the team critic, the team buffer, runs on every task, seeding, save/load, transfer, errors."""

import traceback

import numpy as np
import pytest
import torch
from conftest import TINY
from gymnasium import spaces
from pettingzoo import ParallelEnv

from sb3_hgat import HGATSAC, MultiAgentReplayBuffer
from sb3_hgat.envs import TASKS, make_vec_env
from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.layout import EntityGroup, EntityLayout, GraphBox
from sb3_hgat.team_attention import TeamAttention

simple_spread = scenario("simple_spread")


def tiny_model(env, **kwargs):
    policy_kwargs = {**TINY, **kwargs.pop("policy_kwargs", {})}
    defaults = {"learning_starts": 200, "batch_size": 64, "seed": 0}
    return HGATSAC("MlpPolicy", env, policy_kwargs=policy_kwargs, **{**defaults, **kwargs})


@pytest.mark.parametrize("critic", ["central", "local"])
def test_a_teammates_action_changes_q_only_under_the_central_critic(critic):
    model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0), policy_kwargs={"critic": critic})
    obs = torch.as_tensor(model.env.reset()).view(2, 3, -1)
    actions = torch.zeros(2, 3, 5)
    q_before = model.critic(obs, actions)[0]
    actions[:, 2] = 0.9  # agent 2's action only
    q_after = model.critic(obs, actions)[0]
    assert q_before.shape == (2, 3, 1)
    changed = not torch.allclose(q_before[:, 0], q_after[:, 0])
    assert changed == (critic == "central")
    assert not torch.allclose(q_before[:, 2], q_after[:, 2])  # its own action always matters


@pytest.mark.parametrize("n_agents", [1, 3, 7])
def test_team_attention_gives_the_same_values_fused_and_elementwise(monkeypatch, n_agents):
    torch.manual_seed(0)
    attention = TeamAttention(16, 4, n_critics=2)
    codes = torch.randn(2, 5, n_agents, 16)
    monkeypatch.setattr(TeamAttention, "fused_min_agents", 1000)
    elementwise = attention(codes)
    monkeypatch.setattr(TeamAttention, "fused_min_agents", 2)
    torch.testing.assert_close(attention(codes), elementwise, atol=1e-5, rtol=1e-5)
    if n_agents == 1:  # a lone agent has no teammate to hear from
        assert (elementwise == 0).all()


def test_sampled_team_batch_equals_what_was_stored():
    layout = EntityLayout(2, (EntityGroup("agents", 1, 3),))
    n_games, n_agents = 4, 2
    buffer = MultiAgentReplayBuffer(
        100, GraphBox(layout), spaces.Box(-1, 1, (2,)), device="cpu", n_envs=n_games * n_agents, n_agents=n_agents
    )
    rng = np.random.default_rng(0)
    stored = []
    for t in range(10):
        obs = rng.normal(size=(8, layout.flat_dim)).astype(np.float32)
        next_obs = rng.normal(size=(8, layout.flat_dim)).astype(np.float32)
        actions = rng.uniform(-1, 1, size=(8, 2)).astype(np.float32)
        rewards = rng.normal(size=8).astype(np.float32)
        dones = np.zeros(8, dtype=bool)
        infos = [{} for _ in range(8)]
        if t == 5:  # game 1 ends by time-out, game 2 by termination
            dones[2:6] = True
            for slot in (2, 3):
                infos[slot]["TimeLimit.truncated"] = True
        buffer.add(obs, next_obs, actions, rewards, dones, infos)
        stored.append((obs, next_obs, actions, rewards))
    batch = buffer.team_samples(np.array([3, 5, 5]), np.array([2, 1, 2]))
    assert batch.observations.shape == (3, 2, layout.flat_dim) and batch.rewards.shape == (3, 2, 1)
    np.testing.assert_array_equal(batch.observations[0].numpy(), stored[3][0][4:6])
    np.testing.assert_array_equal(batch.next_observations[1].numpy(), stored[5][1][2:4])
    np.testing.assert_array_equal(batch.actions[2].numpy(), stored[5][2][4:6])
    np.testing.assert_array_equal(batch.rewards[2, :, 0].numpy(), stored[5][3][4:6])
    assert batch.dones[:, :, 0].tolist() == [[0, 0], [0, 0], [1, 1]]  # a time-out is not a terminal
    assert buffer.sample(64).observations.shape == (32, 2, layout.flat_dim)  # 64 agent rows = 32 teams
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        MultiAgentReplayBuffer(100, GraphBox(layout), spaces.Box(-1, 1, (2,)), n_envs=8, optimize_memory_usage=True)
    with pytest.raises(ValueError, match="multiple of n_agents"):
        MultiAgentReplayBuffer(100, GraphBox(layout), spaces.Box(-1, 1, (2,)), n_envs=7, n_agents=2)


@pytest.mark.parametrize("task", list(TASKS))
def test_learn_gives_finite_losses_on_every_task(task):
    model = tiny_model(make_vec_env(task, n_envs=2, seed=0))
    model.learn(3_000)
    model.train(2, 64)
    values = model.logger.name_to_value
    for key in ("train/critic_loss", "train/actor_loss", "train/ent_coef"):
        assert np.isfinite(values[key]), key


def test_the_shared_encoder_is_trained_by_the_critic_loss_only(monkeypatch):
    model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0)).learn(300)
    policy = model.policy
    encoder = policy.critic.features_extractor
    assert policy.actor.features_extractor is encoder  # one HGAT for actor and critic
    vector = torch.nn.utils.parameters_to_vector
    before_encoder, before_heads = vector(encoder.parameters()).clone(), vector(policy.actor.mu.parameters()).clone()
    monkeypatch.setattr(policy.critic.optimizer, "step", lambda: None)  # the actor's loss alone
    model.train(3, 64)
    torch.testing.assert_close(vector(encoder.parameters()), before_encoder, rtol=0, atol=0)
    assert not torch.equal(vector(policy.actor.mu.parameters()), before_heads)
    monkeypatch.undo()
    model.train(3, 64)
    assert not torch.equal(vector(encoder.parameters()), before_encoder)


def test_frozen_heads_give_the_actor_the_same_action_gradients_and_leave_the_weights_alone():
    model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0))
    critic = model.critic
    obs = torch.as_tensor(model.env.reset()).view(2, 3, -1)
    embeddings = critic.embed(obs).detach()
    actions = torch.rand(2, 3, 5, requires_grad=True)
    sum(q.sum() for q in critic.q_values(embeddings, actions)).backward()
    reference = actions.grad.clone()
    critic.zero_grad(set_to_none=True)
    actions.grad = None
    critic.q_networks[0].bias.requires_grad_(False)  # a user's frozen weight stays frozen
    with critic.frozen_heads():
        sum(q.sum() for q in critic.q_values(embeddings, actions)).backward()
    torch.testing.assert_close(actions.grad, reference, rtol=0, atol=0)
    assert all(p.grad is None for p in critic.parameters())
    frozen = [name for name, p in critic.named_parameters() if not p.requires_grad]
    assert frozen == ["q_networks.0.bias"]


@pytest.mark.parametrize("shared", [True, False])
def test_an_update_copies_to_the_host_once_per_call_not_per_gradient_step(monkeypatch, shared):
    model = tiny_model(
        make_vec_env("navigation", 3, n_envs=2, seed=0), policy_kwargs={"share_features_extractor": shared}
    ).learn(300)
    copies = []
    for name in ("item", "cpu", "numpy", "tolist", "__bool__", "__float__", "__int__"):
        original = getattr(torch.Tensor, name)

        def counted(self, *args, _original=original, _name=name, **kwargs):
            caller = traceback.extract_stack(limit=2)[0].filename
            if "torch/optim" not in caller:  # Adam's step counter lives on the host by design
                copies.append(f"{_name} in {caller}")
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(torch.Tensor, name, counted)
    model.train(1, 64)
    one = len(copies)
    model.train(8, 64)
    assert len(copies) - one == one, copies


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_a_model_trained_on_cuda_saves_loads_on_the_cpu_and_predicts(tmp_path):
    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    model = tiny_model(env, device="cuda").learn(400)
    assert next(model.policy.parameters()).is_cuda
    obs = env.reset()
    expected = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "nav3")
    loaded = HGATSAC.load(tmp_path / "nav3", env=env, device="cpu")
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], expected, atol=1e-5)


def test_tensorboard_runs_are_named_after_the_algorithm_as_in_sb3(tmp_path):
    from sb3_hgat import MAAC

    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    tiny_model(env, tensorboard_log=str(tmp_path)).learn(60)
    MAAC("MlpPolicy", env, learning_starts=200, tensorboard_log=str(tmp_path)).learn(60)
    HGATSAC("MlpPolicy", env, learning_starts=200, tensorboard_log=str(tmp_path)).learn(60, tb_log_name="mine")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["HGATSAC_1", "MAAC_1", "mine_1"]


def test_same_seed_gives_identical_parameters():
    def run():
        model = tiny_model(make_vec_env("pursuit", 2, n_envs=2), seed=3).learn(600)
        return torch.nn.utils.parameters_to_vector(model.policy.parameters())

    first, second = run(), run()
    torch.testing.assert_close(first, second, rtol=0, atol=0)


def test_save_load_round_trip_keeps_predictions_and_constructor_arguments(tmp_path):
    env = make_vec_env("line", 3, n_envs=2, seed=0)
    model = tiny_model(env, policy_kwargs={"critic": "local", "share_features_extractor": True}).learn(400)
    obs = env.reset()
    expected = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "line3")
    loaded = HGATSAC.load(tmp_path / "line3", env=env)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    assert loaded.policy.critic_type == "local" and loaded.policy.share_features_extractor
    assert HGATSAC.load(tmp_path / "line3").n_agents == 3  # an env is optional
    loaded.learn(100)  # and training goes on


def test_transfer_from_3_to_5_agents_keeps_every_weight(tmp_path):
    model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0)).learn(300)
    model.save(tmp_path / "nav3")
    bigger = make_vec_env("navigation", 5, n_envs=2, seed=0)
    moved = HGATSAC.load(tmp_path / "nav3", env=bigger)
    assert moved.n_agents == 5
    for (name, a), (_, b) in zip(model.policy.state_dict().items(), moved.policy.state_dict().items()):
        torch.testing.assert_close(a, b, msg=name)
    actions, _ = moved.predict(bigger.reset(), deterministic=True)
    assert actions.shape == (10, 5)
    moved.learn(300)  # fine-tuning on the bigger team works
    with pytest.raises(ValueError, match="transfers across team sizes.*not across tasks"):
        HGATSAC.load(tmp_path / "nav3", env=make_vec_env("pursuit", 3, n_envs=1))


def test_soft_update_moves_targets_as_sb3s_polyak_update_and_refuses_unpaired_lists():
    from stable_baselines3.common.utils import polyak_update

    from sb3_hgat.policies import soft_update

    params = [torch.randn(5, 3, requires_grad=True), torch.randn(7)]
    targets = [torch.randn(5, 3, requires_grad=True), torch.randn(7)]
    reference = [t.detach().clone() for t in targets]
    polyak_update(params, reference, 0.005)
    soft_update(params, targets, 0.005)
    for target, expected in zip(targets, reference):
        torch.testing.assert_close(target.detach(), expected, rtol=1e-6, atol=1e-7)  # float32 rounding
    with pytest.raises(ValueError, match="2 parameters for 1 targets"):
        soft_update(params, targets[:1], 0.005)


@pytest.mark.parametrize("shared", [True, False])
def test_the_averaged_actor_tracks_the_actor_by_polyak_and_gives_the_deterministic_actions(shared):
    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    start = tiny_model(env, policy_kwargs={"actor_averaging": 0.01, "share_features_extractor": shared})
    initial = [p.clone() for p in start.actor.parameters()]
    torch.testing.assert_close(
        torch.nn.utils.parameters_to_vector(start.policy.actor_average.parameters()),
        torch.nn.utils.parameters_to_vector(initial),
    )
    # one update by hand: the average moves 1 % of the way to the trained actor
    with torch.no_grad():
        for p in start.actor.parameters():
            p.add_(1.0)
    start.policy.update_actor_average()
    for before, averaged in zip(initial, start.policy.actor_average.parameters()):
        torch.testing.assert_close(averaged, before + 0.01)
    with torch.no_grad():
        for p, before in zip(start.actor.parameters(), initial):
            p.copy_(before)
    model = start.learn(600)
    trained = torch.nn.utils.parameters_to_vector(model.actor.parameters())
    averaged = torch.nn.utils.parameters_to_vector(model.policy.actor_average.parameters())
    assert not torch.allclose(trained, averaged)
    assert not any(p.requires_grad for p in model.policy.actor_average.parameters())
    obs = torch.as_tensor(env.reset())
    with torch.no_grad():
        expected = model.policy.actor_average(obs, deterministic=True).numpy()
        exploring = model.policy.actor(obs, deterministic=True).numpy()
    np.testing.assert_allclose(
        model.predict(obs.numpy(), deterministic=True)[0], model.policy.unscale_action(expected), atol=1e-6
    )
    assert not np.allclose(expected, exploring)


def test_averaging_leaves_the_training_run_as_it_was():
    def trained_actor(**policy_kwargs):
        model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0), policy_kwargs=policy_kwargs).learn(500)
        return torch.nn.utils.parameters_to_vector(model.actor.parameters())

    torch.testing.assert_close(trained_actor(actor_averaging=0.01), trained_actor(actor_averaging=None), rtol=0, atol=0)


def test_with_averaging_1_the_average_is_the_actor():
    model = tiny_model(make_vec_env("line", 3, n_envs=2, seed=0), policy_kwargs={"actor_averaging": 1.0}).learn(500)
    for trained, averaged in zip(model.actor.parameters(), model.policy.actor_average.parameters()):
        torch.testing.assert_close(averaged, trained, rtol=0, atol=0)


def test_the_averaged_actor_is_saved_loaded_and_transferred(tmp_path):
    model = tiny_model(make_vec_env("navigation", 3, n_envs=2, seed=0), policy_kwargs={"actor_averaging": 0.05})
    model.learn(400).save(tmp_path / "nav3")
    moved = HGATSAC.load(tmp_path / "nav3", env=make_vec_env("navigation", 5, n_envs=2, seed=0))
    assert moved.policy.actor_averaging == 0.05
    for (name, a), (_, b) in zip(model.policy.state_dict().items(), moved.policy.state_dict().items()):
        torch.testing.assert_close(a, b, msg=name)


def test_weights_saved_without_an_averaged_actor_load_with_one_that_starts_as_their_actor():
    # what a model saved before the averaged actor existed gives the policy when it loads
    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    old = tiny_model(env, policy_kwargs={"actor_averaging": None}).learn(300).policy.state_dict()
    assert not any(key.startswith("actor_average.") for key in old)
    policy = tiny_model(env, policy_kwargs={"actor_averaging": 0.01}).policy
    policy.load_state_dict(old)
    for trained, averaged in zip(policy.actor.parameters(), policy.actor_average.parameters()):
        torch.testing.assert_close(averaged, trained, rtol=0, atol=0)


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5])
def test_an_averaging_coefficient_outside_0_1_is_refused(bad):
    with pytest.raises(ValueError, match="actor_averaging is a Polyak coefficient in \\(0, 1\\]"):
        tiny_model(make_vec_env("navigation", 3, n_envs=1, seed=0), policy_kwargs={"actor_averaging": bad})


def test_a_raw_mpe2_parallel_env_is_accepted():
    model = tiny_model(simple_spread.parallel_env(N=3, continuous_actions=True), learning_starts=50)
    assert model.n_agents == 3
    model.learn(300)


class NotMPE(ParallelEnv):
    possible_agents = ["a", "b"]

    def observation_space(self, agent):
        return spaces.Box(-1, 1, (3,))

    def action_space(self, agent):
        return spaces.Box(-1, 1, (2,))


def test_envs_it_cannot_handle_get_a_clear_error():
    with pytest.raises(ValueError, match="discrete actions.*continuous_actions=True"):
        HGATSAC("MlpPolicy", simple_spread.parallel_env(N=3))
    with pytest.raises(TypeError, match="is not an MPE2 env"):
        HGATSAC("MlpPolicy", NotMPE())
    with pytest.raises(TypeError, match="AEC env"):
        HGATSAC("MlpPolicy", simple_spread.env(N=3, continuous_actions=True))
    with pytest.raises(TypeError, match="cannot build a team env from the id"):
        HGATSAC("MlpPolicy", "Pendulum-v1")
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    with pytest.raises(ValueError, match="has no n_agents"):
        HGATSAC("MlpPolicy", sb3_make_vec_env("Pendulum-v1"))
    with pytest.raises(ValueError, match="critic must be one of \\('central', 'two_stage', 'local'\\), got 'global'"):
        HGATSAC("MlpPolicy", make_vec_env("navigation", 2, n_envs=1), policy_kwargs={"critic": "global"})
    with pytest.raises(ValueError, match="n-step"):
        HGATSAC("MlpPolicy", make_vec_env("navigation", 2, n_envs=1), n_steps=3)


def test_loading_a_zip_that_holds_no_model_with_an_env_is_one_clear_error(tmp_path):
    import zipfile

    with zipfile.ZipFile(tmp_path / "notes.zip", "w") as archive:
        archive.writestr("notes.txt", "not a model")
    with pytest.raises(ValueError, match="notes.zip holds no saved model data: give a model.zip that HGATSAC.save"):
        HGATSAC.load(tmp_path / "notes.zip", env=make_vec_env("navigation", 3, n_envs=1))
