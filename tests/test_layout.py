import gymnasium as gym
import numpy as np
import pytest
import torch

from sb3_hgat.layout import EntityGroup, EntityLayout, GraphBox, layout_of

LAYOUT = EntityLayout(4, (EntityGroup("agents", 3, 4), EntityGroup("landmarks", 5, 2)))


def random_parts(rng, lead):
    self_features = rng.normal(size=lead + (4,)).astype(np.float32)
    groups = {}
    for g in LAYOUT.groups:
        mask = (rng.random(lead + (g.max_entities,)) < 0.7).astype(np.float32)
        groups[g.name] = (rng.normal(size=lead + (g.max_entities, g.n_features)).astype(np.float32), mask)
    return self_features, groups


@pytest.mark.parametrize("lead", [(), (7,), (2, 3)])
def test_pack_then_unpack_is_identity_numpy_and_torch(lead):
    rng = np.random.default_rng(0)
    self_features, groups = random_parts(rng, lead)
    flat = LAYOUT.pack(self_features, groups)
    assert flat.shape == lead + (LAYOUT.flat_dim,) and flat.dtype == np.float32
    own, views = LAYOUT.unpack(flat)
    np.testing.assert_array_equal(own, self_features)
    for name, (features, mask) in groups.items():
        np.testing.assert_array_equal(views[name].features, features)
        np.testing.assert_array_equal(views[name].mask, mask)
    # torch gives the very same flat vector and the same pieces back
    flat_t = LAYOUT.pack(
        torch.from_numpy(self_features), {k: tuple(map(torch.from_numpy, v)) for k, v in groups.items()}
    )
    np.testing.assert_array_equal(flat_t.numpy(), flat)
    own_t, views_t = LAYOUT.unpack(torch.from_numpy(flat))
    np.testing.assert_array_equal(own_t.numpy(), own)
    for name in groups:
        np.testing.assert_array_equal(views_t[name].features.numpy(), views[name].features)
        np.testing.assert_array_equal(views_t[name].mask.numpy(), views[name].mask)


def test_flat_order_is_self_then_features_then_mask_per_group():
    assert LAYOUT.flat_dim == 4 + 3 * 5 + 5 * 3
    flat = np.arange(LAYOUT.flat_dim, dtype=np.float32)
    own, views = LAYOUT.unpack(flat)
    assert own.tolist() == [0, 1, 2, 3]
    assert views["agents"].features[0].tolist() == [4, 5, 6, 7]
    assert views["agents"].mask.tolist() == [16, 17, 18]
    assert views["landmarks"].features[0].tolist() == [19, 20]


def test_wrong_sizes_raise_clear_errors():
    with pytest.raises(ValueError, match="layout expects 34"):
        LAYOUT.unpack(np.zeros(33, dtype=np.float32))
    self_features, groups = random_parts(np.random.default_rng(0), (2,))
    with pytest.raises(ValueError, match="missing groups"):
        LAYOUT.pack(self_features, {"agents": groups["agents"]})
    groups["agents"] = (groups["agents"][0][:, :2], groups["agents"][1][:, :2])
    with pytest.raises(ValueError, match="group 'agents' expects"):
        LAYOUT.pack(self_features, groups)
    with pytest.raises(ValueError, match="unique"):
        EntityLayout(2, (EntityGroup("a", 1, 1), EntityGroup("a", 2, 1)))


def test_compatibility_ignores_entity_counts_only():
    bigger = LAYOUT.with_max_entities(agents=9)
    assert bigger.flat_dim > LAYOUT.flat_dim and LAYOUT.is_compatible(bigger)
    other = EntityLayout(4, (EntityGroup("agents", 3, 4), EntityGroup("landmarks", 5, 3)))
    assert not LAYOUT.is_compatible(other)


def test_space_carries_layout_and_survives_pickle():
    import cloudpickle

    space = GraphBox(LAYOUT)
    assert isinstance(space, gym.spaces.Box) and space.shape == (LAYOUT.flat_dim,) and space.dtype == np.float32
    restored = cloudpickle.loads(cloudpickle.dumps(space))
    assert layout_of(restored) == LAYOUT and restored == space
    assert space != GraphBox(LAYOUT.with_max_entities(agents=4))
    assert layout_of(gym.spaces.Box(0, 1, (3,))) is None
