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


def as_slice(indices: np.ndarray) -> slice | np.ndarray:
    """``indices`` as a slice where they are a contiguous run (views instead of copies), else as they are."""
    if len(indices) and (indices == np.arange(indices[0], indices[0] + len(indices))).all():
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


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
            raise RuntimeError(
                f"the world has {len(entities)} entities after its reset, not the {len(self.pos)} it was built "
                "with: an MPEGraphEnv needs the same entities in every episode (its observation layout is fixed)"
            )
        n_agents = len(world.agents)
        movable = np.array([e.movable for e in entities])
        collide = np.array([e.collide for e in entities])
        sizes = np.array([e.size for e in entities], dtype=np.float64)
        self.moving = as_slice(np.flatnonzero(movable))
        self.mass = np.array([e.mass for e in entities], dtype=np.float64)[self.moving, None]
        self.max_speed = np.array([np.inf if e.max_speed is None else e.max_speed for e in entities])[self.moving]
        self.pushed = as_slice(np.flatnonzero(movable[:n_agents]))  # agents whose action is a force
        self.sensitivity = np.array(
            [DEFAULT_SENSITIVITY if a.accel is None else a.accel for a in world.agents], dtype=np.float64
        )[self.pushed, None]
        # pairs (a, b) in contact by MPE2's rule: both collide, a != b, and a is movable; in the
        # row-major order of (a, b), which is the order MPE2 adds up each entity's forces in
        contact = collide[:, None] & collide[None, :] & ~np.eye(len(entities), dtype=bool) & movable[:, None]
        self.pairs = np.nonzero(contact)
        self.dist_min = (sizes[:, None] + sizes[None, :])[self.pairs]
        silence = np.zeros(world.dim_c)
        for agent in world.agents:
            agent.state.c = silence

    def step(self, actions: np.ndarray) -> None:
        """One ``World.step`` with MPE2's continuous movement actions ``(agents, 5)`` [no-op, -x,
        +x, -y, +y] of every agent, in ``world.agents`` order."""
        world = self.world
        force = np.zeros_like(self.pos)
        # MPE2's _set_action: u = (+x - -x, +y - -y) * sensitivity (the subtraction in the action's dtype)
        acting = actions[self.pushed]
        force[self.pushed] = (acting[:, 2:5:2] - acting[:, 1:4:2]).astype(np.float64) * self.sensitivity
        # soft contact of every colliding pair, pushing a away from b (MPE2's get_collision_force)
        a, b = self.pairs
        delta = self.pos[a] - self.pos[b]
        dist = np.sqrt(np.square(delta).sum(-1))
        k = world.contact_margin
        penetration = np.logaddexp(0, -(dist - self.dist_min) / k) * k
        np.add.at(force, a, world.contact_force * delta / dist[:, None] * penetration[:, None])  # in pair order
        # MPE2's integrate_state
        moving = self.moving
        self.pos[moving] += self.vel[moving] * world.dt
        vel = self.vel[moving] * (1 - world.damping)
        vel += (force[moving] / self.mass) * world.dt
        speed = np.sqrt(np.square(vel[:, 0]) + np.square(vel[:, 1]))
        fast = speed > self.max_speed
        vel[fast] = vel[fast] / speed[fast, None] * self.max_speed[fast, None]
        self.vel[moving] = vel
