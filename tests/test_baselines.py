"""The paper's baselines: each trains on the team VecEnv, saves and loads, and has the structure
it is named for."""

import numpy as np
import pytest
import torch
from conftest import TINY

from sb3_hgat import DGN, MAAC, MADDPG, DGNExtractor, FlatExtractor, G2ANet
from sb3_hgat.envs import make_vec_env
from sb3_hgat.maddpg import own_first
from sb3_hgat.team_attention import TwoStageAttention

SMALL = {"learning_starts": 100, "batch_size": 64, "seed": 0}
FLAT = {"net_arch": [32], "features_extractor_kwargs": {"embed_dim": 16}}
TINY_POLICY = {MAAC: FLAT, G2ANet: FLAT, DGN: TINY, MADDPG: {"net_arch": [32]}}


@pytest.mark.parametrize("algo", [MAAC, DGN, G2ANet, MADDPG])
def test_each_baseline_learns_saves_and_loads_on_a_team(algo, tmp_path):
    env = make_vec_env("line", 3, n_envs=2, seed=0)
    model = algo("MlpPolicy", env, policy_kwargs=TINY_POLICY[algo], **SMALL).learn(2000)
    assert model.num_timesteps == 2004 and np.isfinite(model.logger.name_to_value["train/critic_loss"])
    obs = env.reset()
    actions = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "model")
    loaded = algo.load(tmp_path / "model", env=make_vec_env("line", 3, n_envs=2, seed=0))
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], actions)


def test_each_baseline_has_its_architecture():
    env = make_vec_env("navigation", 3, n_envs=1)
    maac = MAAC("MlpPolicy", env, policy_kwargs=FLAT)
    assert isinstance(maac.actor.features_extractor, FlatExtractor)
    assert maac.actor.features_extractor is not maac.critic.features_extractor and maac.critic.central
    dgn = DGN("MlpPolicy", env, policy_kwargs={"features_extractor_kwargs": {"embed_dim": 16, "hops": 2}})
    assert isinstance(dgn.critic.features_extractor, DGNExtractor) and not dgn.critic.central
    assert dgn.critic.features_extractor.features_dim == 48  # the encoding and both layers, concatenated
    g2a = G2ANet("MlpPolicy", env, policy_kwargs=FLAT)
    assert isinstance(g2a.critic.attention, TwoStageAttention)
    # the user's policy_kwargs win over a baseline's
    assert MAAC("MlpPolicy", env, policy_kwargs={**FLAT, "critic": "local"}).critic.central is False


def test_the_hard_gate_silences_the_teammates_it_drops():
    torch.manual_seed(0)
    attention = TwoStageAttention(8, 2)
    codes = torch.randn(1, 4, 3, 8)
    with torch.no_grad():
        attention.gate[-1].bias[..., 0] = 1e4  # every pair's gate says "drop"
    assert (attention(codes) == 0).all()
    with torch.no_grad():
        attention.gate[-1].bias[..., 0] = -1e4  # every pair kept: the soft attention alone
    torch.testing.assert_close(attention(codes), super(TwoStageAttention, attention).forward(codes))


def test_the_gate_reads_every_pair_as_its_mlp_on_the_concatenated_codes():
    torch.manual_seed(0)
    attention = TwoStageAttention(8, 2, n_critics=2)
    codes = torch.randn(2, 5, 4, 8)  # (critics, teams, agents, code)
    n = codes.shape[2]
    pairs = torch.cat([codes.unsqueeze(3).expand(-1, -1, -1, n, -1), codes.unsqueeze(2).expand(-1, -1, n, -1, -1)], -1)
    reference = attention.gate(pairs.flatten(1, 3)).view(2, 5, n, n, 2)  # [i, j]: the MLP on (code_i, code_j)
    torch.testing.assert_close(attention.gate_logits(codes), reference, rtol=1e-5, atol=1e-5)


def test_the_hard_gate_is_zero_or_one_and_its_gradients_flow(monkeypatch):
    torch.manual_seed(0)
    attention = TwoStageAttention(8, 2)
    gates, hard_gate = [], attention.hard_gate

    def recorded(logits):
        gates.append(hard_gate(logits))
        return gates[-1]

    monkeypatch.setattr(attention, "hard_gate", recorded)
    attention(torch.randn(1, 16, 4, 8)).sum().backward()
    assert set(gates[0].unique().tolist()) == {0.0, 1.0}  # hard in the forward pass ...
    first_layer = attention.gate[0].weight.grad
    assert first_layer is not None and first_layer.abs().sum() > 0  # ... and trained through it


def test_the_hard_gate_keeps_a_pair_as_often_as_torchs_gumbel_softmax_and_has_its_gradient():
    torch.manual_seed(0)
    attention = TwoStageAttention(8, 2, temperature=0.7)
    logits = torch.tensor([[0.0, 1.0], [0.5, -1.0], [0.0, 0.0]]).repeat(40_000, 1, 1)  # (draws, pairs, 2)
    ours = attention.hard_gate(logits).mean(0)
    torchs = torch.nn.functional.gumbel_softmax(logits, tau=0.7, hard=True)[..., 1].mean(0)
    keep = torch.sigmoid(logits[0, :, 1] - logits[0, :, 0])  # P(l_1 + g_1 > l_0 + g_0)
    torch.testing.assert_close(ours, keep, atol=0.01, rtol=0)
    torch.testing.assert_close(torchs, keep, atol=0.01, rtol=0)
    # the straight-through gradient is the soft sample's: d soft / d l_1 = soft (1 - soft) / tau
    margin = torch.zeros(1, 2, requires_grad=True)
    torch.manual_seed(1)
    attention.hard_gate(margin).sum().backward()
    torch.manual_seed(1)
    uniform = torch.rand(1)
    soft = torch.sigmoid((torch.log(uniform) - torch.log1p(-uniform)) / 0.7)
    torch.testing.assert_close(margin.grad[0, 1], (soft * (1 - soft) / 0.7)[0])
    torch.testing.assert_close(margin.grad[0, 0], -(soft * (1 - soft) / 0.7)[0])


def test_dgns_features_do_not_depend_on_entity_order():
    from sb3_hgat.layout import layout_of

    env = make_vec_env("navigation", 4, n_envs=1, seed=0)
    extractor = DGNExtractor(env.observation_space, embed_dim=16, n_heads=2, hops=2)
    obs = torch.as_tensor(env.reset())
    layout = layout_of(env.observation_space)
    permuted = obs.clone()
    for g, f0, m0, _ in layout.offsets():  # reverse the landmarks' order, features and mask alike
        if g.name == "landmarks":
            features = obs[:, f0:m0].view(len(obs), g.max_entities, -1)
            permuted[:, f0:m0] = features.flip(1).reshape(len(obs), -1)
            permuted[:, m0 : m0 + g.max_entities] = obs[:, m0 : m0 + g.max_entities].flip(1)
    assert not torch.equal(permuted, obs)
    torch.testing.assert_close(extractor(permuted), extractor(obs), atol=1e-5, rtol=1e-5)


def test_maddpgs_critic_reads_the_team_from_each_agents_side():
    team = torch.arange(3.0).view(1, 3, 1)
    assert own_first(team)[0, :, :, 0].tolist() == [[0, 1, 2], [1, 2, 0], [2, 0, 1]]
    model = MADDPG("MlpPolicy", make_vec_env("navigation", 3, n_envs=1, seed=0), policy_kwargs={"net_arch": [16]})
    obs = torch.as_tensor(model.env.reset()).view(1, 3, -1)
    actions = torch.zeros(1, 3, 5)
    q = model.critic.q1_forward(obs, actions)
    torch.testing.assert_close(model.critic.q1_forward(obs, actions, own_actions=actions), q)
    teammate_moved = actions.clone()
    teammate_moved[:, 1] = 0.7
    assert not torch.allclose(model.critic.q1_forward(obs, teammate_moved)[:, 0], q[:, 0])  # centralised
    own_moved = model.critic.q1_forward(obs, actions, own_actions=teammate_moved)
    torch.testing.assert_close(own_moved[:, [0, 2]], q[:, [0, 2]])  # only agent 1's own action changed


def test_maddpg_refuses_another_team_size_and_says_why(tmp_path):
    model = MADDPG("MlpPolicy", make_vec_env("navigation", 3, n_envs=1), policy_kwargs={"net_arch": [16]})
    model.save(tmp_path / "maddpg3")
    with pytest.raises(ValueError, match="trained on teams of 3 and cannot run 5 agents.*input grows"):
        MADDPG.load(tmp_path / "maddpg3", env=make_vec_env("navigation", 5, n_envs=1))
    assert MADDPG.load(tmp_path / "maddpg3").policy.n_agents == 3


@pytest.mark.parametrize("algo", [MAAC, G2ANet])
def test_flat_actor_baselines_refuse_another_team_size_and_say_why(algo, tmp_path):
    model = algo("MlpPolicy", make_vec_env("navigation", 3, n_envs=1), policy_kwargs=FLAT)
    model.save(tmp_path / "model3")
    with pytest.raises(ValueError, match=f"this {algo.__name__} model was trained on teams of 3 and cannot run 5"):
        algo.load(tmp_path / "model3", env=make_vec_env("navigation", 5, n_envs=1))
    assert algo.load(tmp_path / "model3", env=make_vec_env("navigation", 3, n_envs=1)).n_agents == 3
