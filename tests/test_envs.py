"""The task envs and the graph observation builder."""

import gymnasium as gym
import numpy as np
import pytest

from sb3_hgat.envs import make_env
from sb3_hgat.envs.formation import SLOT_RADIUS
from sb3_hgat.envs.pursuit import chase
from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.graph_obs import GraphObservation
from sb3_hgat.layout import layout_of
from sb3_hgat.mpe import MPEGraphEnv

simple_spread = scenario("simple_spread")


def place(env, positions):
    """Put the world's entities at ``positions (E, 2)`` and refresh the env's state arrays."""
    for entity, p in zip(env.world.entities, positions):
        entity.state.p_pos = np.array(p, dtype=float)
    env._read_state()


def test_graph_observation_matches_mpe2_simple_spread_entity_by_entity():
    n = 4
    env = make_env("navigation", n)
    reference = simple_spread.parallel_env(N=n, continuous_actions=True)
    ours, _ = env.reset(seed=3)
    theirs, _ = reference.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        actions = {a: rng.random(5, dtype=np.float32) for a in env.possible_agents}
        ours, *_ = env.step(actions)
        theirs, *_ = reference.step(actions)
    layout = layout_of(env.observation_space("agent_0"))
    for i, name in enumerate(env.possible_agents):
        own, groups = layout.unpack(ours[name])
        mpe = theirs[name]  # [vel, pos, landmark rel pos (n), other agents rel pos (n - 1), comm]
        np.testing.assert_allclose(own[:2], mpe[2:4], atol=1e-6)
        np.testing.assert_allclose(own[2:], mpe[0:2], atol=1e-6)
        np.testing.assert_allclose(groups["landmarks"].features[:, :2], mpe[4 : 4 + 2 * n].reshape(n, 2), atol=1e-6)
        others = mpe[4 + 2 * n : 4 + 2 * n + 2 * (n - 1)].reshape(n - 1, 2)
        np.testing.assert_allclose(groups["agents"].features[:, :2], others, atol=1e-6)
        expected_vel = np.stack([env.world.agents[j].state.p_vel for j in range(n) if j != i])
        np.testing.assert_allclose(groups["agents"].features[:, 2:], expected_vel, atol=1e-6)
        assert groups["agents"].mask.tolist() == [1.0] * (n - 1)


def test_radius_nearest_k_and_padding():
    pos = np.array([[0.0, 0.0], [0.3, 0.0], [2.0, 0.0], [0.0, 0.2], [1.0, 1.0], [0.1, 0.0]])
    vel = np.arange(12, dtype=float).reshape(6, 2)
    groups = {"agents": [0, 1, 2], "landmarks": [3, 4, 5]}
    full = GraphObservation(groups, [0, 1, 2])
    assert full.layout.group("agents").max_entities == 2 and full.layout.group("landmarks").max_entities == 3
    radius = GraphObservation(groups, [0, 1, 2], radius=0.5)
    _, views = radius.layout.unpack(radius.observe(pos, vel))
    assert views["agents"].mask[0].tolist() == [1, 0]  # agent 2 is 2.0 away from agent 0
    assert views["landmarks"].mask[0].tolist() == [1, 0, 1]
    np.testing.assert_array_equal(views["agents"].features[0, 1], 0)  # hidden entities carry zeros
    nearest = GraphObservation(
        groups, [0, 1, 2], nearest_k={"landmarks": 2}, max_entities={"agents": 6, "landmarks": 4}
    )
    _, views = nearest.layout.unpack(nearest.observe(pos, vel))
    np.testing.assert_allclose(views["landmarks"].features[0, :2, :2], [[0.1, 0.0], [0.0, 0.2]])
    assert views["landmarks"].mask[0].tolist() == [1, 1, 0, 0]
    assert views["agents"].mask[0].tolist() == [1, 1, 0, 0, 0, 0]
    with pytest.raises(ValueError, match="smaller than the 2 entities"):
        GraphObservation(groups, [0, 1, 2], max_entities={"agents": 1})


def test_padded_layouts_for_5_and_10_agents_are_identical():
    kw = {"max_entities": {"agents": 9, "landmarks": 2}}
    small, large = make_env("line", 5, **kw), make_env("line", 10, **kw)
    assert small.observation_space("agent_0") == large.observation_space("agent_0")


def test_navigation_success_on_constructed_states():
    env = make_env("navigation", 3)
    env.reset(seed=0)
    landmarks = env.pos[3:]
    place(env, np.concatenate([landmarks + 0.05, landmarks]))
    assert env.is_success()
    place(env, np.concatenate([landmarks[[0, 0, 1]], landmarks]))  # landmark 2 uncovered
    assert not env.is_success()


@pytest.mark.parametrize("task,n", [("line", 5), ("polygon", 4)])
def test_formation_success_on_constructed_states(task, n):
    env = make_env(task, n)
    env.reset(seed=1)
    if task == "line":
        slots = np.asarray(env.raw.scenario._expected_positions)
    else:  # a regular polygon of radius 0.5 around the landmark
        angles = 0.3 + 2 * np.pi * np.arange(n) / n
        slots = env.pos[n] + 0.5 * np.stack([np.cos(angles), np.sin(angles)], 1)
    landmarks = env.pos[n:]
    shuffled = slots[np.random.default_rng(0).permutation(n)]  # the assignment is Hungarian
    centre = landmarks[0] if task == "polygon" else landmarks[0] - 1.0
    outward = (shuffled - centre) / np.linalg.norm(shuffled - centre, axis=1, keepdims=True)
    place(env, np.concatenate([shuffled + 0.6 * SLOT_RADIUS * outward, landmarks]))
    assert env.is_success()
    moved = shuffled.copy()
    moved[0] += 3 * SLOT_RADIUS
    place(env, np.concatenate([moved, landmarks]))
    assert not env.is_success()


def test_pursuit_success_needs_every_prey_caught_once():
    env = make_env("pursuit", 3)
    env.reset(seed=0)
    prey = env.pos[3:5]
    far = np.array([[0.9, 0.9], [-0.9, 0.9], [0.9, -0.9]])
    place(env, np.concatenate([[prey[0], far[1], far[2]], env.pos[3:]]))
    rewards = env.rewards()
    assert rewards[0] == 10 and rewards[1] == 0 and not env.is_success()  # one prey caught so far
    place(env, np.concatenate([[far[0], prey[1], far[2]], env.pos[3:]]))
    env.rewards()
    assert env.is_success()  # the other prey now, the first one earlier
    env.reset(seed=0)
    assert not env.caught.any()


def test_pursuit_obstacle_penalty():
    env = make_env("pursuit", 2)
    env.reset(seed=0)
    obstacle = env.pos[4]
    place(env, np.concatenate([[obstacle, [0.9, 0.9]], env.pos[2:]]))
    assert env.rewards()[0] == -10


def test_flags_on_a_timeout_and_on_a_forced_success():
    env = make_env("navigation", 3)
    env.reset(seed=0)
    still = {a: np.zeros(5, dtype=np.float32) for a in env.possible_agents}
    for t in range(1, 26):
        _, _, terminated, truncated, infos = env.step(still)
        assert truncated["agent_0"] == (t == 25) and not terminated["agent_0"]
        assert infos["agent_0"]["is_success"] is False
    assert env.agents == []
    env.reset(seed=0)
    for _ in range(24):
        env.step(still)
    landmarks = env.pos[3:].copy()
    place(env, np.concatenate([landmarks, landmarks]))
    for agent in env.world.agents:
        agent.state.p_vel = np.zeros(2)
    _, _, terminated, truncated, infos = env.step(still)  # success on the very last step
    assert terminated["agent_0"] and not truncated["agent_0"] and infos["agent_0"]["is_success"]


def test_scripted_chase_beats_random_pursuers():
    env = make_env("pursuit", 3)
    rng = np.random.default_rng(0)
    wins = {"chase": 0, "random": 0}
    for policy in wins:
        for episode in range(30):
            obs, _ = env.reset(seed=episode)
            while env.agents:
                pursuers = env.from_force(chase(env)) if policy == "chase" else rng.random((3, 5), dtype=np.float32)
                actions = dict(zip(env.pursuer_names, pursuers)) | env.default_opponent(env, obs)
                obs, _, terminated, _, _ = env.step(actions)
                wins[policy] += terminated["adversary_0"]
    assert wins["chase"] >= 12 and wins["random"] <= 3


def test_generic_mpe2_env_gets_default_groups():
    env = MPEGraphEnv(simple_spread.parallel_env(N=3, continuous_actions=True))
    layout = layout_of(env.observation_space("agent_0"))
    assert layout.group_names == ("agents", "landmarks")
    obs, _ = env.reset(seed=0)
    assert obs["agent_0"].shape == (layout.flat_dim,)


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: make_env("navigaton"), "task 'navigaton' is unknown; known tasks: navigation, line, polygon, pursuit"),
        (lambda: make_env("navigation", 1), "n_agents=1 is out of range for task 'navigation': it takes 2 to 20"),
        (lambda: make_env("polygon", 2), "it takes 3 to 20"),
        (lambda: make_env("line", 50), "n_agents=50 is out of range"),
        (lambda: MPEGraphEnv(simple_spread.parallel_env(N=3)), "discrete actions.*continuous_actions=True"),
        (lambda: MPEGraphEnv(object()), "is not an MPE2 env"),
        (lambda: make_env("line", 5, action="acceleration"), "action must be one of .*'force'.*got 'acceleration'"),
    ],
)
def test_bad_input_raises_with_a_clear_message(call, message):
    with pytest.raises((ValueError, TypeError), match=message):
        call()


def test_the_force_action_moves_agents_as_the_same_force_through_mpe2s_action():
    rng = np.random.default_rng(0)
    mpe, force = make_env("line", 5), make_env("line", 5, action="force")
    assert force.action_space("agent_0") == gym.spaces.Box(-1, 1, (2,), np.float32)
    mpe.reset(seed=3), force.reset(seed=3)
    for _ in range(10):
        push = rng.uniform(-1.2, 1.2, (5, 2))  # beyond the box: both clip to [-1, 1]
        mpe.step(dict(zip(mpe.possible_agents, mpe.from_force(push))))
        force.step(dict(zip(force.possible_agents, push)))
    np.testing.assert_array_equal(mpe.pos, force.pos)


@pytest.mark.parametrize("action", ["mpe", "force"])
@pytest.mark.parametrize("task, n_agents", [("line", 5), ("polygon", 4), ("navigation", 3)])
def test_the_scripted_team_that_knows_every_position_solves_the_formations(task, n_agents, action):
    from sb3_hgat.envs.scripted import ceiling

    result = ceiling(task, n_agents, episodes=100, action=action)
    # this validates the success rules and the ceiling code: the tasks are solvable within 25 steps
    assert result["success_rate"] >= 0.95, result
    assert 5 < result["mel"] < 25


def chase_actions(env) -> dict:
    """Every agent's action in a pursuit game: the chase heuristic's pursuers, the scripted prey."""
    actions = {a: env.from_force(f) for a, f in zip(env.possible_agents, chase(env))}
    actions.update(env.default_opponent(env, {a: None for a in env.prey_names}))
    return actions


def reward_changes(task: str, n_agents: int, seed: int, act, **kwargs) -> tuple:
    """One game of ``task`` played twice with the same actions, plain and with ``kwargs``: the
    changed game at its end, and per step every agent's reward minus its plain reward."""
    plain, changed = make_env(task, n_agents), make_env(task, n_agents, **kwargs)
    plain.reset(seed=seed)
    changed.reset(seed=seed)
    steps = []
    while changed.agents:
        actions = act(changed)
        _, r_plain, *_ = plain.step(actions)
        _, r_changed, *_ = changed.step(actions)
        steps.append({a: r_changed[a] - r_plain[a] for a in changed.possible_agents})
    return changed, steps


def test_pursuit_shaping_is_the_potential_difference_and_sums_to_its_ends():
    start = make_env("pursuit", 3)
    start.reset(seed=4)
    shaped, steps = reward_changes("pursuit", 3, 4, chase_actions, shaping=2.0, shaping_gamma=1.0)
    extra = []
    for step in steps:
        pursuers = [step[a] for a in shaped.pursuer_names]
        assert max(pursuers) == pytest.approx(min(pursuers))  # the same term for every pursuer
        assert all(step[a] == 0 for a in shaped.prey_names)  # the prey's rewards untouched
        extra.append(pursuers[0])
    # with gamma = 1 the terms telescope: c (Phi(s_T) - Phi(s_0)); Phi is 0 once every prey is caught
    assert sum(extra) == pytest.approx(2.0 * (shaped.potential() - start.potential()))
    assert start.potential() < 0 and (shaped.potential() == 0) == shaped.is_success()
    with pytest.raises(ValueError, match="shaping_gamma in \\(0, 1\\] \\(the learner's gamma\\)"):
        make_env("pursuit", 3, shaping=1.0, shaping_gamma=0.0)


def test_pursuit_success_bonus_goes_to_every_pursuer_at_the_last_catch_only():
    bonus, steps = reward_changes("pursuit", 4, 1, chase_actions, success_bonus=50.0)
    assert bonus.is_success()  # the chase heuristic catches both prey in this game
    assert all(step[a] == 0 for step in steps for a in bonus.prey_names)
    extra = [[step[a] for a in bonus.pursuer_names] for step in steps]
    assert extra[-1] == [50.0] * 4 and not np.any(extra[:-1])
    with pytest.raises(ValueError, match="success_bonus must be >= 0"):
        make_env("pursuit", 3, success_bonus=-1.0)


def test_navigation_success_bonus_goes_to_every_agent_at_success_only():
    from sb3_hgat.envs.scripted import scripted_actions

    def scripted(game):
        return dict(zip(game.possible_agents, scripted_actions(game)))

    bonus, steps = reward_changes("navigation", 3, 2, scripted, success_bonus=5.0)
    assert bonus.is_success()  # the scripted team covers every landmark in this game
    extra = [list(step.values()) for step in steps]
    assert extra[-1] == pytest.approx([5.0] * 3) and not np.any(extra[:-1])
    with pytest.raises(ValueError, match="success_bonus must be >= 0"):
        make_env("navigation", 3, success_bonus=-1.0)


def test_pursuers_observe_which_prey_are_caught():
    env = make_env("pursuit", 3)
    observations, _ = env.reset(seed=0)
    layout = layout_of(env.observation_space("adversary_0"))
    flags = lambda obs: layout.unpack(obs["adversary_1"])[1]["prey"].features[:, -1]  # noqa: E731
    assert layout.groups[1].name == "prey" and layout.groups[1].n_features == 5
    assert flags(observations).tolist() == [0, 0]
    prey = env.pos[3:5]
    place(env, np.concatenate([[prey[1], [0.9, 0.9], [-0.9, 0.9]], env.pos[3:]]))  # adversary_0 on prey 1
    assert flags(env._observations()).tolist() == [0, 1]  # another pursuer sees it caught
    observations, _ = env.reset(seed=0)
    assert flags(observations).tolist() == [0, 0]  # a new episode: nothing caught


def test_navigation_coverage_feature_is_each_landmarks_distance_to_its_nearest_agent():
    plain, covered = make_env("navigation", 3), make_env("navigation", 3, coverage=True)
    layout = layout_of(covered.observation_space("agent_0"))
    assert layout.groups[1].name == "landmarks" and layout.groups[1].n_features == 5
    plain.reset(seed=0)
    covered.reset(seed=0)
    landmarks = covered.pos[3:]
    agents = np.array([landmarks[0] + [0.05, 0.0], landmarks[0] - [0.0, 0.3], [0.9, 0.9]])
    place(covered, np.concatenate([agents, landmarks]))
    place(plain, np.concatenate([agents, landmarks]))
    expected = np.linalg.norm(landmarks[:, None] - agents[None], axis=-1).min(axis=1)
    plain_layout = layout_of(plain.observation_space("agent_0"))
    for name in covered.possible_agents:
        features = layout.unpack(covered._observations()[name])[1]["landmarks"].features
        reference = plain_layout.unpack(plain._observations()[name])[1]["landmarks"].features
        np.testing.assert_allclose(features[:, -1], expected, rtol=1e-6)  # the same for every observer
        np.testing.assert_array_equal(features[:, :4], reference)  # the plain features unchanged


@pytest.mark.parametrize(
    "task, n_agents, kwargs",
    [
        ("navigation", 3, {}),
        ("navigation", 15, {"action": "force"}),
        ("line", 5, {}),
        ("polygon", 4, {"action": "force"}),
        ("pursuit", 4, {}),
    ],
)
def test_the_array_physics_steps_as_mpe2s_world_and_rewards_as_its_scenario(monkeypatch, task, n_agents, kwargs):
    fast = make_env(task, n_agents, **kwargs)
    monkeypatch.setattr("sb3_hgat.mpe.unsupported", lambda raw: "the reference: MPE2's own step")
    reference = make_env(task, n_agents, **kwargs)
    assert fast.physics is not None and reference.physics is None
    rng = np.random.default_rng(0)
    space = fast.action_space(fast.possible_agents[0])
    for episode in range(4):
        fast.reset(seed=episode), reference.reset(seed=episode)
        while fast.agents:
            actions = {a: rng.uniform(space.low, space.high).astype(np.float32) for a in fast.possible_agents}
            obs, rewards, terminated, truncated, _ = fast.step(actions)
            expected_obs, expected_rewards, expected_terminated, expected_truncated, _ = reference.step(actions)
            # the same state to the last bit, so a run is the run MPE2's step would give
            np.testing.assert_array_equal(fast.pos, reference.pos)
            np.testing.assert_array_equal(fast.vel, reference.vel)
            for name in fast.possible_agents:
                np.testing.assert_array_equal(obs[name], expected_obs[name])
            assert (terminated, truncated) == (expected_terminated, expected_truncated)
            if task == "pursuit":  # its own reward, on the state
                assert rewards == expected_rewards
            else:  # MPE2's scenario reward, as its own step computed it
                mpe2_rewards = [reference.raw.rewards[name] for name in reference.possible_agents]
                np.testing.assert_allclose(list(rewards.values()), mpe2_rewards, rtol=0, atol=1e-12)


def test_worlds_the_array_physics_does_not_cover_step_through_mpe2():
    from mpe2 import simple_reference_v3

    from sb3_hgat.physics import unsupported

    env = MPEGraphEnv(simple_reference_v3.parallel_env(continuous_actions=True))
    assert env.physics is None and "communicates" in unsupported(env.raw)
    reference = simple_reference_v3.parallel_env(continuous_actions=True)
    env.reset(seed=1), reference.reset(seed=1)
    for _ in range(5):
        actions = {a: env.action_space(a).sample() for a in env.possible_agents}
        _, rewards, *_ = env.step(actions)
        _, expected, *_ = reference.step(actions)
        assert rewards == pytest.approx(expected)
