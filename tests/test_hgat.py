"""The HGAT module and its extractors: invariances, masks, attention weights, sizes."""

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC

from sb3_hgat import GraphAttentionExtractor, HGATExtractor
from sb3_hgat.envs import make_env, make_vec_env
from sb3_hgat.hgat import HGAT
from sb3_hgat.layout import EntityGroup, EntityLayout, layout_of

LAYOUT = EntityLayout(4, (EntityGroup("agents", 4, 4), EntityGroup("landmarks", 5, 4), EntityGroup("prey", 2, 4)))


def observations(batch=6, seed=0, layout=LAYOUT):
    rng = np.random.default_rng(seed)
    own = rng.normal(size=(batch, layout.self_dim))
    groups = {}
    for g in layout.groups:
        mask = (rng.random((batch, g.max_entities)) < 0.7).astype(float)
        mask[:, 0] = 1
        groups[g.name] = (rng.normal(size=(batch, g.max_entities, g.n_features)), mask)
    return torch.tensor(layout.pack(own, groups), dtype=torch.float32)


@pytest.fixture
def net():
    torch.manual_seed(0)
    return HGAT(LAYOUT, embed_dim=32, n_heads=4, hops=3).eval()


def test_permuting_entities_inside_a_group_changes_nothing(net):
    obs = observations()
    own, groups = LAYOUT.unpack(obs)
    perm = torch.tensor([3, 1, 4, 0, 2])
    landmarks = groups["landmarks"]
    permuted = dict(groups, landmarks=(landmarks.features[:, perm], landmarks.mask[:, perm]))
    torch.testing.assert_close(net(LAYOUT.pack(own, permuted)), net(obs))


def test_masked_entities_have_no_influence(net):
    obs = observations()
    own, groups = LAYOUT.unpack(obs)
    agents = groups["agents"]
    hidden = agents.mask == 0
    assert hidden.any()
    changed = agents.features.clone()
    changed[hidden] = 100.0
    out = net(LAYOUT.pack(own, dict(groups, agents=(changed, agents.mask))))
    torch.testing.assert_close(out, net(obs))
    # and a visible one does change the output
    changed = agents.features.clone()
    changed[:, 0] += 1.0
    assert not torch.allclose(net(LAYOUT.pack(own, dict(groups, agents=(changed, agents.mask)))), out)


def test_beta_sums_to_one_over_visible_groups_and_alpha_over_entities(net):
    obs = observations()
    own, groups = LAYOUT.unpack(obs)
    prey = groups["prey"]
    no_prey = prey.mask.clone()
    no_prey[:3] = 0  # the first three observers see no prey at all
    net(LAYOUT.pack(own, dict(groups, prey=(prey.features, no_prey))))
    beta = net.beta
    assert beta.shape == (6, 3)
    torch.testing.assert_close(beta.sum(1), torch.ones(6))
    assert (beta[:3, 2] == 0).all() and (beta[3:, 2] > 0).all()
    alpha = net.alpha["landmarks"]  # (B, heads, K)
    assert alpha.shape == (6, 4, 5)
    torch.testing.assert_close(alpha.sum(-1), torch.ones(6, 4))
    assert (alpha[groups["landmarks"].mask[:, None, :].expand_as(alpha) == 0] == 0).all()
    assert (net.alpha["prey"][:3] == 0).all()  # an empty group gets no weight and no NaN
    assert torch.isfinite(net(obs)).all()


def reference_hgat(net: HGAT, obs: torch.Tensor) -> torch.Tensor:
    """The paper's equations written out group by group and head by head, on ``net``'s weights:
    the batched module must compute exactly this."""
    own, groups = net.layout.unpack(obs)
    e, heads = net.embed_dim, net.n_heads
    d = e // heads
    entities = {name: (net.entity_encoders[name](v.features), v.mask) for name, v in groups.items()}
    if not net.hierarchical:
        entities = {"all": tuple(torch.cat(parts, dim=1) for parts in zip(*entities.values()))}
    observer = net.self_encoder(own)
    for hop in range(net.hops):
        queries = net.query(observer).split(e, dim=-1)  # W_q^g s_i, one block per group
        h_groups = []
        for g, (name, (x, mask)) in enumerate(entities.items()):
            keys, values = net.key_value[name](x).split(e, dim=-1)  # W_k^g s_j, W_v^g s_j
            h_heads = []
            for k in range(heads):
                head = slice(k * d, (k + 1) * d)
                scores = (keys[..., head] @ queries[g][:, head, None]).squeeze(-1) / d**0.5  # e_ij (B, K)
                scores = scores.masked_fill(mask == 0, float("-inf"))
                alpha = torch.nan_to_num(torch.softmax(scores, dim=1))  # nobody visible: no weight
                h_heads.append((alpha[..., None] * values[..., head]).sum(1))
            h_groups.append(torch.cat(h_heads, dim=-1))  # h_i^g
        h_groups = torch.stack(h_groups, dim=1)
        if net.hierarchical:
            visible = torch.stack([m.amax(1) for _, m in entities.values()], dim=1)
            logits = net.inter_group_attention(h_groups.flatten(1)).masked_fill(visible == 0, float("-inf"))
            h_i = (torch.softmax(logits, dim=1)[..., None] * h_groups).sum(1)  # sum_g beta_i^g h_i^g
        else:
            h_i = h_groups[:, 0]
        observer = observer + net.update[hop](h_i)
    return observer


@pytest.mark.parametrize("folded", [False, True])
@pytest.mark.parametrize("hierarchical", [True, False])
def test_batched_hgat_equals_the_equations_group_by_group(hierarchical, folded):
    torch.manual_seed(1)
    net = HGAT(LAYOUT, embed_dim=32, n_heads=4, hops=3, hierarchical=hierarchical)
    net.fold_min_entities = 1 if folded else 100  # both orders of the sums
    obs = observations(batch=20, seed=3)
    own, groups = LAYOUT.unpack(obs)
    prey = groups["prey"]
    empty = prey.mask.clone()
    empty[:5] = 0  # some observers see no prey at all
    obs = LAYOUT.pack(own, dict(groups, prey=(prey.features, empty)))
    torch.testing.assert_close(net(obs), reference_hgat(net, obs), atol=1e-5, rtol=1e-5)


def test_parameter_count_does_not_depend_on_entity_counts():
    small = layout_of(make_env("navigation", 3).observation_space("agent_0"))
    large = layout_of(make_env("navigation", 12).observation_space("agent_0"))
    assert small.flat_dim != large.flat_dim
    a, b = HGAT(small), HGAT(large)
    assert [(k, v.shape) for k, v in a.state_dict().items()] == [(k, v.shape) for k, v in b.state_dict().items()]
    b.load_state_dict(a.state_dict())
    assert b(torch.zeros(2, large.flat_dim)).shape == (2, 128)


def test_single_level_ablation_has_no_inter_group_attention():
    net = HGAT(LAYOUT, embed_dim=16, n_heads=2, hops=1, hierarchical=False)
    assert net(observations()).shape == (6, 16) and net.beta is None and set(net.alpha) == {"all"}
    assert net.alpha["all"].shape == (6, 2, 11)


def test_bad_sizes_raise():
    with pytest.raises(ValueError, match="divisible by n_heads"):
        HGAT(LAYOUT, embed_dim=30, n_heads=4)
    with pytest.raises(ValueError, match="hops must be >= 1"):
        HGAT(LAYOUT, hops=0)


@pytest.mark.parametrize("algo", [SAC, PPO])
@pytest.mark.parametrize("extractor", [HGATExtractor, GraphAttentionExtractor])
def test_any_sb3_algorithm_takes_the_extractors(algo, extractor):
    env = make_vec_env("navigation", 2, n_envs=2, seed=0)
    kwargs = {"features_extractor_class": extractor, "features_extractor_kwargs": {"embed_dim": 16, "hops": 1}}
    extra = {"n_steps": 32, "batch_size": 32} if algo is PPO else {"learning_starts": 32, "batch_size": 32}
    model = algo("MlpPolicy", env, policy_kwargs=kwargs, seed=0, **extra).learn(128)
    assert model.predict(env.reset())[0].shape == (4, 5)


def test_extractor_without_layout_gets_a_clear_error():
    with pytest.raises(ValueError, match="carries no EntityLayout"):
        SAC("MlpPolicy", "Pendulum-v1", policy_kwargs={"features_extractor_class": HGATExtractor})
