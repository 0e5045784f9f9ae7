"""DGN as Jiang et al. built it: a convolution over the k nearest teammates' latent features."""

import numpy as np
import pytest
import torch
from conftest import TINY

from sb3_hgat import DGN, DGNExtractor
from sb3_hgat.envs import make_vec_env
from sb3_hgat.relation import nearest_neighbours

SMALL = {"learning_starts": 100, "batch_size": 64, "seed": 0}


def team_observations(n_agents: int, xs: list[float]) -> tuple[DGNExtractor, torch.Tensor]:
    """A tiny DGN extractor for teams of ``n_agents`` and one team's observations with the agents
    placed at ``xs`` on a line (positions are the first two self features)."""
    env = make_vec_env("navigation", n_agents, n_envs=1, seed=0)
    torch.manual_seed(0)
    extractor = DGNExtractor(env.observation_space, embed_dim=16, n_heads=2, hops=2, neighbours=1)
    extractor.n_agents = n_agents
    obs = torch.as_tensor(env.reset())
    obs[:, 0], obs[:, 1] = torch.tensor(xs), 0.0
    return extractor, obs


def test_the_neighbourhood_is_each_agent_and_its_k_nearest_teammates():
    positions = torch.rand(6, 7, 2, generator=torch.Generator().manual_seed(0))
    adjacency = nearest_neighbours(positions, k=3)
    distances = torch.cdist(positions, positions)
    for b in range(6):
        for i in range(7):
            others = [j for j in distances[b, i].argsort().tolist() if j != i][:3]
            assert set(adjacency[b, i].nonzero().flatten().tolist()) == {i, *others}
    assert nearest_neighbours(positions[:, :3], k=3).all()  # fewer teammates than k: all of them


def test_an_agent_hears_its_neighbours_and_not_the_others():
    # k = 1 on a line: 0 <-> 1, 2 -> 1, 3 <-> 4; two layers reach agent 0 from {0, 1} only
    extractor, obs = team_observations(5, [0.0, 1.0, 2.5, 10.0, 11.0])
    features = extractor(obs)
    neighbour, stranger = obs.clone(), obs.clone()
    neighbour[1, 2:] += 1.0  # agent 1's observation changes, its position does not
    stranger[3, 2:] += 1.0
    assert not torch.allclose(extractor(neighbour)[0], features[0])
    torch.testing.assert_close(extractor(stranger)[0], features[0])
    torch.testing.assert_close(extractor(stranger)[:3], features[:3])  # agents 0-2 never hear 3 or 4
    # the encoding is the agent's own: the first embed_dim features do not hear anybody
    torch.testing.assert_close(extractor(neighbour)[0, :16], features[0, :16])


def test_the_second_layer_widens_the_receptive_field_by_one_hop():
    # k = 1: agent 2 hears 1 in layer 1, and through 1 hears 0 in layer 2
    extractor, obs = team_observations(5, [0.0, 1.0, 2.5, 10.0, 11.0])
    changed = obs.clone()
    changed[0, 2:] += 1.0
    first, second = slice(16, 32), slice(32, 48)
    torch.testing.assert_close(extractor(changed)[2, first], extractor(obs)[2, first])
    assert not torch.allclose(extractor(changed)[2, second], extractor(obs)[2, second])


def test_dgn_is_equivariant_to_permuting_the_team():
    extractor, obs = team_observations(5, [0.3, -0.75, 0.95, 0.12, -0.21])  # no ties in distance
    extractor.convolution.neighbours = 2
    permutation = torch.tensor([3, 0, 4, 1, 2])
    torch.testing.assert_close(extractor(obs[permutation]), extractor(obs)[permutation], atol=1e-6, rtol=1e-5)


def test_dgn_refuses_rows_that_are_not_whole_teams():
    extractor, obs = team_observations(5, [0.0, 1.0, 2.0, 3.0, 4.0])
    assert extractor(obs[:1]).shape == (1, 48)  # one agent alone hears only itself
    with pytest.raises(ValueError, match="whole teams of 5 agents.*got 3 observations"):
        extractor(obs[:3])


def test_dgn_trains_saves_loads_and_transfers_across_team_sizes(tmp_path):
    env = make_vec_env("navigation", 3, n_envs=2, seed=0)
    model = DGN("MlpPolicy", env, policy_kwargs=TINY, **SMALL).learn(600)
    assert isinstance(model.critic.features_extractor, DGNExtractor)
    assert model.critic.features_extractor.n_agents == 3 and model.policy.actor_average.features_extractor.n_agents == 3
    obs = env.reset()
    actions = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "dgn3")
    same = DGN.load(tmp_path / "dgn3", env=make_vec_env("navigation", 3, n_envs=2, seed=0))
    np.testing.assert_array_equal(same.predict(obs, deterministic=True)[0], actions)
    bigger_env = make_vec_env("navigation", 6, n_envs=2, seed=0)
    bigger = DGN.load(tmp_path / "dgn3", env=bigger_env)
    assert bigger.critic.features_extractor.n_agents == 6
    for name, weight in model.policy.state_dict().items():  # no weight depends on N
        torch.testing.assert_close(bigger.policy.state_dict()[name], weight)
    assert bigger.predict(bigger_env.reset(), deterministic=True)[0].shape == (12, 5)  # MPE2's 5-dim action
    bigger.learn(300)  # and it trains on the larger team
