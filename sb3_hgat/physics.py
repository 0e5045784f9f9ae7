"""MPE2's world step (``World.step``) as array arithmetic over all entities of one game.

MPE2 steps a world entity by entity and pair by pair in Python (``apply_environment_force``
visits every pair), which made the env, not the update, most of a baseline run on a slow CPU.
:class:`WorldArrays` holds the world's positions and velocities as two arrays, makes each entity's
``state.p_pos`` / ``state.p_vel`` a row of them (so MPE2's scenario code, rewards and rendering
read and write the same state), and steps them with MPE2's formulas in MPE2's order of
operations: action forces, soft contact forces summed over partners in entity order, damping,
the force's push and the speed limit. ``tests/test_envs.py`` checks it against MPE2's own step
on every task.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from mpe2._mpe_utils.core import AgentState, World

DEFAULT_SENSITIVITY = 5.0  # MPE2's force per unit of action for an agent without ``accel``


def unsupported(raw: Any) -> str | None:
    """Why :class:`WorldArrays` cannot step ``raw``'s world as MPE2 would, or None if it can: it
    covers MPE2's own ``World`` physics for silent, noiseless agents that policies control."""
    world = raw.world
    for name in ("step", "apply_action_force", "apply_environment_force", "integrate_state", "get_collision_force"):
        if getattr(type(world), name) is not getattr(World, name):
            return f"its world overrides World.{name}"
    for agent in world.agents:
        if not agent.silent:
            return f"{agent.name} communicates"
        if agent.u_noise or agent.c_noise:
            return f"{agent.name} has action noise"
        if agent.action_callback is not None:
            return f"{agent.name} is scripted by the world"
    if getattr(raw, "benchmark_data", False):
        return "it reports benchmark data"
    return None


class RowState(AgentState):
    """An entity's state whose position and velocity are rows of :class:`WorldArrays`' arrays:
    reading gives the row (a view), assigning writes into it, so MPE2's scenarios (reset, rewards,
    rendering) and code that places entities by hand keep working on the arrays that are stepped."""

    def __init__(self, arrays: WorldArrays, row: int) -> None:
        super().__init__()
        self._arrays, self._row = arrays, row

    @property
    def p_pos(self) -> np.ndarray:
        return self._arrays.pos[self._row]

    @p_pos.setter
    def p_pos(self, value: np.ndarray | None) -> None:
        if value is not None:
            self._arrays.pos[self._row] = value

    @property
    def p_vel(self) -> np.ndarray:
        return self._arrays.vel[self._row]

    @p_vel.setter
    def p_vel(self, value: np.ndarray | None) -> None:
        if value is not None:
            self._arrays.vel[self._row] = value


class WorldArrays:
    """One MPE2 world's state as arrays ``pos``, ``vel`` (entities, 2), stepped by :meth:`step`.

    Building it gives every entity a :class:`RowState` (keeping the state it had); call
    :meth:`refresh` after each reset, where a scenario may change entity properties."""

    def __init__(self, world: Any) -> None:
        self.world = world
        entities = world.entities
        self.pos = np.zeros((len(entities), 2))
        self.vel = np.zeros((len(entities), 2))
        for i, entity in enumerate(entities):
            old, entity.state = entity.state, RowState(self, i)
            entity.state.p_pos, entity.state.p_vel = old._p_pos, old._p_vel
            entity.state.c = getattr(old, "_c", None)
        self.refresh()

    def refresh(self) -> None:
        """Read the entities' properties (sizes, masses, speeds, accelerations, who collides)."""
        world = self.world
        entities = world.entities
        if len(entities) != len(self.pos):
            raise RuntimeError(f"the world has {len(entities)} entities, not the {len(self.pos)} it was built with")
        n_agents = len(world.agents)
        self.movable = np.array([e.movable for e in entities])
        collide = np.array([e.collide for e in entities])
        sizes = np.array([e.size for e in entities], dtype=np.float64)
        self.mass = np.array([e.mass for e in entities], dtype=np.float64)[:, None]
        self.max_speed = np.array([np.inf if e.max_speed is None else e.max_speed for e in entities])
        self.sensitivity = np.array(
            [DEFAULT_SENSITIVITY if a.accel is None else a.accel for a in world.agents], dtype=np.float64
        )[:, None]
        self.pushed = np.flatnonzero(self.movable[:n_agents])  # agents whose action is a force
        # pairs (a, b) in contact by MPE2's rule: both collide, a != b, and only a movable a is pushed
        self.contact = collide[:, None] & collide[None, :] & ~np.eye(len(entities), dtype=bool)
        self.contact &= self.movable[:, None]
        self.dist_min = sizes[:, None] + sizes[None, :]
        silence = np.zeros(world.dim_c)
        for agent in world.agents:
            agent.state.c = silence

    def step(self, actions: np.ndarray) -> None:
        """One ``World.step`` with MPE2's continuous movement actions ``(agents, 5)`` [no-op, -x,
        +x, -y, +y] of every agent, in ``world.agents`` order."""
        world = self.world
        n_entities = len(self.pos)
        # MPE2's _set_action: u = (+x - -x, +y - -y) * sensitivity (the subtraction in the action's dtype)
        push = (actions[self.pushed][:, [2, 4]] - actions[self.pushed][:, [1, 3]]).astype(np.float64)
        force = np.zeros((n_entities + 1, n_entities, 2))  # row 0: the action force; row 1 + b: b's push on a
        force[0, self.pushed] = push * self.sensitivity[self.pushed]
        delta = self.pos[:, None, :] - self.pos[None, :, :]  # (a, b, 2): a - b
        dist = np.sqrt(np.square(delta).sum(-1))
        dist[~self.contact] = 1.0  # no force there; keeps the division finite
        k = world.contact_margin
        penetration = np.logaddexp(0, -(dist - self.dist_min) / k) * k
        contact = world.contact_force * delta / dist[..., None] * penetration[..., None]
        force[1:] = np.where(self.contact[..., None], contact, 0.0).transpose(1, 0, 2)
        # summed over b in entity order, onto the action force: MPE2's accumulation order
        total = np.add.reduce(force, axis=0)
        moving = self.movable
        self.pos[moving] += self.vel[moving] * world.dt
        vel = self.vel[moving] * (1 - world.damping)
        vel += (total[moving] / self.mass[moving]) * world.dt
        speed = np.sqrt(np.square(vel[:, 0]) + np.square(vel[:, 1]))
        fast = speed > self.max_speed[moving]
        vel[fast] = vel[fast] / speed[fast, None] * self.max_speed[moving][fast, None]
        self.vel[moving] = vel
