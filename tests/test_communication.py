"""The communicating actor (``communication_hops > 0``): messages among teammates before acting."""

import numpy as np
import pytest
import torch
from conftest import TINY

from sb3_hgat import HGATSAC
from sb3_hgat.envs import make_vec_env
from sb3_hgat.team_attention import TeamCommunication

TALKING = {**TINY, "communication_hops": 2, "communication_heads": 2}


def talking_model(env, policy_kwargs=TALKING, **kwargs):
    return HGATSAC("MlpPolicy", env, policy_kwargs=policy_kwargs, learning_starts=100, batch_size=64, seed=0, **kwargs)


def mean_actions(model, obs):
    with torch.no_grad():
        return model.actor(torch.as_tensor(obs), deterministic=True).numpy()


def test_permuting_the_team_permutes_the_actions_the_same_way():
    model = talking_model(make_vec_env("line", 4, n_envs=2, seed=0))
    obs = model.env.reset()  # (games * 4, D), each game's slots together
    order = np.concatenate([[2, 0, 3, 1], 4 + np.array([1, 3, 0, 2])])
    np.testing.assert_allclose(mean_actions(model, obs[order]), mean_actions(model, obs)[order], atol=1e-6)


@pytest.mark.parametrize("hops", [0, 2])
def test_a_teammates_observation_changes_an_agents_action_only_with_messages(hops):
    model = talking_model(make_vec_env("navigation", 3, n_envs=1, seed=0), {**TINY, "communication_hops": hops})
    obs = model.env.reset()
    changed = obs.copy()
    changed[2, :2] += 0.5  # agent 2 sees itself elsewhere; agents 0 and 1 observe nothing new
    before, after = mean_actions(model, obs), mean_actions(model, changed)
    assert not np.allclose(before[2], after[2])
    assert (not np.allclose(before[:2], after[:2])) == bool(hops)


def test_a_lone_agent_acts_without_messages_and_a_partial_team_is_refused():
    model = talking_model(make_vec_env("navigation", 3, n_envs=2, seed=0))
    obs = model.env.reset()
    actions, _ = model.predict(obs[:1], deterministic=True)
    assert actions.shape == (1, 5) and np.isfinite(actions).all()
    with pytest.raises(ValueError, match="whole teams of 3 agents.*got 4 observations"):
        model.predict(obs[:4])


def test_a_radius_silences_teammates_out_of_range():
    torch.manual_seed(0)
    talk = TeamCommunication(8, 2, hops=1, radius=0.5)
    h = torch.randn(1, 3, 8)
    near = torch.tensor([[[0.0, 0.0], [0.1, 0.0], [3.0, 0.0]]])
    far = near.clone()
    far[0, 2, 0] = 9.0  # agent 2 moves; it was out of everyone's range and stays so
    h_moved = h.clone()
    h_moved[0, 2] += 1.0
    out, out_moved = talk(h, near), talk(h_moved, far)
    torch.testing.assert_close(out[0, :2], out_moved[0, :2])  # agents 0 and 1 never heard agent 2
    alone = talk(h[:, 2:], near[:, 2:])  # and agent 2, who hears nobody, updates on an empty message
    torch.testing.assert_close(out[0, 2], alone[0, 0])


def test_save_load_and_transfer_keep_every_weight_with_messages(tmp_path):
    model = talking_model(make_vec_env("line", 5, n_envs=2, seed=0)).learn(300)
    obs = model.env.reset()
    expected = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "line5")
    loaded = HGATSAC.load(tmp_path / "line5", env=make_vec_env("line", 5, n_envs=2, seed=0))
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    bigger = make_vec_env("line", 10, n_envs=2, seed=0)
    moved = HGATSAC.load(tmp_path / "line5", env=bigger)
    assert moved.actor.n_agents == 10 and moved.actor.communication.hops == 2
    for (name, a), (_, b) in zip(model.policy.state_dict().items(), moved.policy.state_dict().items()):
        torch.testing.assert_close(a, b, msg=name)
    assert moved.predict(bigger.reset(), deterministic=True)[0].shape == (20, 5)
    moved.learn(200)  # and fine-tuning on the bigger team works


@pytest.mark.parametrize(
    "kwargs, message",
    [({"communication_hops": -1}, "communication_hops must be >= 0"), ({"communication_radius": 0.0}, "positive")],
)
def test_bad_communication_settings_raise_clearly(kwargs, message):
    with pytest.raises(ValueError, match=message):
        talking_model(make_vec_env("navigation", 3, n_envs=1), {**TALKING, **kwargs})
