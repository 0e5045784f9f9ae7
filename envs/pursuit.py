"""Confronting pursuit (MPE2 ``simple_tag_v3``): N slower pursuers must catch 2 prey among 2 obstacles.

Observation: self [position, velocity]; groups ``pursuers`` (teammates), ``prey`` and
``obstacles``, each entity as [relative position, velocity], a prey with its "caught" flag as well
(success depends on which prey are caught, so the observation must say).
Reward (paper, section 5.1): +10 to a pursuer for each prey it touches at a step, -10 for each
obstacle it touches.
Success: each prey caught (touched by a pursuer) at least once; the episode ends when the last one
is. (MPE2's own ``terminate_on_success`` asks for all prey touched at the same step.)
Optional shaping (``shaping=c``, off by default): the catch reward is sparse, so each pursuer may
also get c (gamma Phi(s') - Phi(s)), Phi = minus the distance from each uncaught prey to its
nearest pursuer, summed. Potential-based (Ng et al., 1999), it leaves the optimal policies as they
are; ``shaping_gamma`` must be the learner's discount (0.95 by default, HGATSAC's).
Optional success bonus (``success_bonus=b``, off by default): b to every pursuer at the step the
last prey is caught. Without it, success costs the team: the episode ends there, and every later
step a pursuer could have touched an already caught prey pays +10, and learned pursuers kept
touching a caught prey instead of catching the other (benchmarks/results/ablations.md).
The prey are not controlled: they act through an opponent policy, :class:`ScriptedEscape` by
default (flee the nearest pursuers, stay inside the arena). The prey keep MPE2's top speed (1.3,
pursuers 1.0) but, by default, a lower acceleration than MPE2's (``prey_accel`` 1.5 instead of 4.0;
pursuers 3.0): faster but less agile, so cooperation can corner them. Both are adjustable.

Calibration (``python -m sb3_hgat.envs.pursuit``, 25 steps, 200 episodes): the scripted
:func:`chase` heuristic (pursuers split over the prey and chase, then all chase the last one)
against random pursuers, at several prey accelerations: it prints their success rates (the
chase heuristic's on the evaluation games is the reference row of benchmarks/results/tasks.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from sb3_hgat.envs.scenarios import scenario
from sb3_hgat.mpe import MPEGraphEnv

N_PREY = 2
N_OBSTACLES = 2
CATCH_REWARD = 10.0
OBSTACLE_PENALTY = -10.0
DEFAULT_PREY_SPEED = 1.3
DEFAULT_PREY_ACCEL = 1.5
ARENA = 0.8  # prey steer back beyond this |coordinate|
SHAPING_GAMMA = 0.95  # the discount the shaping assumes: the learners' (sb3_hgat.experiment's)


def is_pursuer(name: str) -> bool:
    """The agents the policy controls: the pursuers (MPE2's adversaries); the prey are the opponent's."""
    return name.startswith("adversary")


def check_settings(settings: dict[str, Any]) -> None:
    """Potential-based shaping keeps the optimal policies only with the learner's own discount."""
    env_kwargs, gamma = settings.get("env_kwargs", {}), settings.get("algorithm", {}).get("gamma")
    shaping_gamma = env_kwargs.get("shaping_gamma", SHAPING_GAMMA)
    if env_kwargs.get("shaping") and gamma is not None and gamma != shaping_gamma:
        raise ValueError(
            f"reward shaping assumes gamma {shaping_gamma} but the algorithm's gamma is {gamma}: "
            f"set env_kwargs: {{shaping_gamma: {gamma}}} too"
        )


def unit(direction: np.ndarray) -> np.ndarray:
    """``direction (..., 2)`` scaled to length 1: the strongest push that way."""
    norm = np.linalg.norm(direction, axis=-1, keepdims=True)
    return direction / np.maximum(norm, 1e-8)


class PursuitEnv(MPEGraphEnv):
    extra_features = {"prey": 1}  # caught yet?

    def __init__(
        self,
        n_agents: int = 3,
        max_cycles: int = 25,
        prey_speed: float = DEFAULT_PREY_SPEED,
        prey_accel: float = DEFAULT_PREY_ACCEL,
        shaping: float = 0.0,
        shaping_gamma: float = SHAPING_GAMMA,
        success_bonus: float = 0.0,
        **kwargs: Any,
    ):
        if prey_speed <= 0 or prey_accel <= 0:
            raise ValueError(f"prey_speed and prey_accel must be positive, got {prey_speed} and {prey_accel}")
        if shaping < 0 or not 0 < shaping_gamma <= 1:
            raise ValueError(
                f"shaping must be >= 0 and shaping_gamma in (0, 1] (the learner's gamma), "
                f"got {shaping} and {shaping_gamma}"
            )
        if success_bonus < 0:
            raise ValueError(f"success_bonus must be >= 0, got {success_bonus}")
        self.shaping, self.shaping_gamma, self.success_bonus = shaping, shaping_gamma, success_bonus
        raw = scenario("simple_tag").raw_env(
            num_good=N_PREY,
            num_adversaries=n_agents,
            num_obstacles=N_OBSTACLES,
            max_cycles=max_cycles,
            continuous_actions=True,
        )
        n = n_agents
        groups = {
            "pursuers": range(n),
            "prey": range(n, n + N_PREY),
            "obstacles": range(n + N_PREY, n + N_PREY + N_OBSTACLES),
        }
        super().__init__(raw, groups=groups, max_cycles=max_cycles, **kwargs)
        self.metadata = {**self.metadata, "name": "pursuit"}
        self.n_agents = n_agents
        for prey in self.world.agents[n:]:
            prey.max_speed = prey_speed
            prey.accel = prey_accel
        self.pursuer_names = self.possible_agents[:n]
        self.prey_names = self.possible_agents[n:]
        sizes = np.array([e.size for e in self.world.entities])
        self._catch_dist = sizes[:n, None] + sizes[None, n : n + N_PREY]  # (P, prey)
        self._hit_dist = sizes[:n, None] + sizes[None, n + N_PREY :]  # (P, obstacles)
        self.caught = np.zeros(N_PREY, dtype=bool)
        self.default_opponent = ScriptedEscape()

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        _, infos = super().reset(seed=seed, options=options)
        self.caught[:] = False  # a prey touched at the start has not been caught
        self._potential = self.potential()
        return self._observations(), infos  # with the flags just cleared

    def update_task_state(self) -> None:
        """Contacts of this step, (pursuers, prey) and (pursuers, obstacles), and the prey caught so far."""
        n = self.n_agents
        pursuers = self.pos[:n, None, :]
        self.touching_prey = np.linalg.norm(pursuers - self.pos[None, n : n + N_PREY], axis=-1) < self._catch_dist
        self.touching_obstacle = np.linalg.norm(pursuers - self.pos[None, n + N_PREY :], axis=-1) < self._hit_dist
        self.caught |= self.touching_prey.any(axis=0)

    def entity_features(self) -> dict[str, np.ndarray]:
        flags = np.zeros((len(self.world.entities), 1), dtype=np.float32)
        flags[self.n_agents : self.n_agents + N_PREY, 0] = self.caught
        return {"prey": flags}

    def rewards(self) -> np.ndarray:
        hits = self.touching_prey
        pursuer_reward = CATCH_REWARD * hits.sum(1) + OBSTACLE_PENALTY * self.touching_obstacle.sum(1)
        if self.shaping:
            potential = self.potential()
            pursuer_reward = pursuer_reward + self.shaping * (self.shaping_gamma * potential - self._potential)
            self._potential = potential
        if self.success_bonus and self.is_success():  # the last prey caught: the episode ends here
            pursuer_reward = pursuer_reward + self.success_bonus
        return np.concatenate([pursuer_reward, -CATCH_REWARD * hits.sum(0)])

    def potential(self) -> float:
        """Phi(s): minus the distance from each uncaught prey to its nearest pursuer, summed (0 once
        all are caught, as a terminal state's potential must be)."""
        n = self.n_agents
        gaps = np.linalg.norm(self.pos[:n, None, :] - self.pos[None, n : n + N_PREY], axis=-1).min(axis=0)
        return -float(gaps[~self.caught].sum())

    def is_success(self) -> bool:
        return bool(self.caught.all())


class ScriptedEscape:
    """The default prey: run from the nearest pursuers (inverse-square repulsion) and turn back
    towards the centre near the arena's edge. Deterministic, so seeded episodes replay exactly."""

    def __init__(self, n_nearest: int = 2, wall_gain: float = 4.0) -> None:
        self.n_nearest = n_nearest
        self.wall_gain = wall_gain

    def __call__(self, env: Any, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        game = env.unwrapped
        n = game.n_agents
        prey = game.pos[n : n + N_PREY]  # (prey, 2)
        away = prey[:, None, :] - game.pos[None, :n, :]  # (prey, P, 2)
        dist = np.linalg.norm(away, axis=-1)
        k = min(self.n_nearest, n)
        nearest = np.argsort(dist, axis=1)[:, :k]
        away = np.take_along_axis(away, nearest[..., None], axis=1)
        dist = np.take_along_axis(dist, nearest, axis=1)
        flee = (away / np.maximum(dist, 1e-3)[..., None] ** 3).sum(axis=1)
        flee /= np.maximum(np.linalg.norm(flee, axis=-1, keepdims=True), 1e-8)
        wall = -self.wall_gain * (prey - np.clip(prey, -ARENA, ARENA))
        actions = game.from_force(unit(flee + wall))
        return {name: actions[i] for i, name in enumerate(game.prey_names) if name in observations}


def chase(env: Any) -> np.ndarray:
    """Scripted pursuers' forces ``(P, 2)``: split evenly over the prey not yet caught (nearest pursuers by
    Hungarian assignment) and run at where each prey is heading."""
    game = env.unwrapped
    n = game.n_agents
    targets = np.flatnonzero(~game.caught)
    if targets.size == 0:
        targets = np.arange(N_PREY)
    prey_pos, prey_vel = game.pos[n + targets], game.vel[n + targets]
    slots = np.resize(np.arange(len(targets)), n)  # each prey gets n / len(targets) pursuers
    dist = np.linalg.norm(game.pos[:n, None] - prey_pos[slots][None], axis=-1)
    rows, cols = linear_sum_assignment(dist)
    target = np.empty(n, dtype=np.int64)
    target[rows] = slots[cols]
    lead = prey_pos[target] + 0.3 * prey_vel[target]
    return unit(lead - game.pos[:n])


def _success_rate(policy: str, episodes: int, n_agents: int = 3, seed: int = 0, **kwargs: Any) -> float:
    env = PursuitEnv(n_agents, **kwargs)
    rng = np.random.default_rng(seed)
    wins = 0
    for episode in range(episodes):
        observations, _ = env.reset(seed=seed + episode)
        while env.agents:
            if policy == "chase":
                pursuer_actions = env.from_force(chase(env))
            else:
                space = env.action_space(env.pursuer_names[0])
                pursuer_actions = rng.uniform(space.low, space.high, (n_agents,) + space.shape).astype(np.float32)
            actions = dict(zip(env.pursuer_names, pursuer_actions))
            actions.update(env.default_opponent(env, observations))
            observations, _, terminations, _, _ = env.step(actions)
            wins += any(terminations.values())
    return wins / episodes


if __name__ == "__main__":
    for n_agents in (3, 4):
        for accel in (1.5, 2.5, 4.0):
            chase_rate = _success_rate("chase", 200, n_agents, prey_accel=accel)
            random_rate = _success_rate("random", 200, n_agents, prey_accel=accel)
            print(f"{n_agents} pursuers, prey_accel={accel}: chase {chase_rate:.1%}, random {random_rate:.1%}")
