"""Graph observations read off an MPE2 world: each observer's self state and, per entity group,
every member's [relative position, velocity] (and any task features of its group, such as a prey's
"caught" flag), padded to a fixed size with a visibility mask.

One :class:`GraphObservation` serves a set of observers that share a layout (in pursuit the
pursuers share one and the prey another). Its work per step is a handful of numpy gathers over
``(observers, entities)``; the entity indices each observer sees are computed once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sb3_hgat.layout import EntityGroup, EntityLayout

SELF_FEATURES = 4  # [position (2), velocity (2)]
ENTITY_FEATURES = 4  # [relative position (2), velocity (2)]


class GraphObservation:
    """Builds flat graph observations for ``observers`` from entity positions and velocities.

    :param groups: group name -> indices into ``world.entities`` of its members. An observer that
        is a member of a group does not see itself in it.
    :param observers: indices into ``world.entities`` of the observing agents (all members of the
        same groups, so they share one layout).
    :param radius: entities farther than this are masked out (partial observability).
    :param nearest_k: keep only the k nearest entities of each group (an int for every group, or
        a mapping group name -> k); kept entities are sorted nearest first.
    :param max_entities: pad groups to these sizes (group name -> size) so that layouts for
        different team sizes can be made identical.
    :param extra_features: group name -> number of task features appended to each of its
        entities (given to :meth:`observe` per entity).
    """

    def __init__(
        self,
        groups: Mapping[str, Sequence[int]],
        observers: Sequence[int],
        *,
        radius: float | None = None,
        nearest_k: int | Mapping[str, int] | None = None,
        max_entities: Mapping[str, int] | None = None,
        extra_features: Mapping[str, int] | None = None,
    ) -> None:
        observer_ids = np.asarray(observers, dtype=np.int64)
        if radius is not None and radius <= 0:
            raise ValueError(f"observation radius must be positive, got {radius}")
        max_entities = dict(max_entities or {})
        extra_features = dict(extra_features or {})
        unknown = (set(max_entities) | set(extra_features)) - set(groups)
        if isinstance(nearest_k, Mapping):
            unknown |= set(nearest_k) - set(groups)
        if unknown:
            raise ValueError(f"unknown groups {sorted(unknown)}; groups: {', '.join(groups)}")
        self.observers = observer_ids
        self.radius = radius
        self._index: dict[str, np.ndarray] = {}  # name -> (A, K) entity indices each observer sees
        self._k: dict[str, int | None] = {}
        specs = []
        for name, members in groups.items():
            member_ids = np.asarray(members, dtype=np.int64)
            is_member = np.isin(observer_ids, member_ids)
            if is_member.any() and not is_member.all():
                raise ValueError(
                    f"observers must all belong to group {name!r} or all not; split them into "
                    "separate GraphObservation builders"
                )
            if is_member.all():  # drop each observer's own column
                others = member_ids[None, :] != observer_ids[:, None]
                index = np.broadcast_to(member_ids, others.shape)[others].reshape(len(observer_ids), -1)
            else:
                index = np.broadcast_to(member_ids, (len(observer_ids), len(member_ids))).copy()
            if index.shape[1] == 0:
                continue  # e.g. the team group of a one-agent team: nothing to see
            k = nearest_k.get(name) if isinstance(nearest_k, Mapping) else nearest_k
            if k is not None and k < 1:
                raise ValueError(f"nearest_k must be >= 1, got {k} for group {name!r}")
            visible = index.shape[1] if k is None else min(k, index.shape[1])
            size = max_entities.get(name, visible)
            if size < visible:
                raise ValueError(
                    f"max_entities[{name!r}] = {size} is smaller than the {visible} entities an "
                    f"observer sees in it; raise it to at least {visible}"
                )
            self._index[name] = index
            self._k[name] = None if k is None or k >= index.shape[1] else k
            specs.append(EntityGroup(name, size, ENTITY_FEATURES + extra_features.get(name, 0)))
        self.layout = EntityLayout(SELF_FEATURES, tuple(specs))
        self._slices = self.layout.offsets()

    def _visible(self, name: str, pos: np.ndarray, own_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Entity indices (A, k), relative positions (A, k, 2) and visibility (A, k) of one group,
        in the order the observation lists them; ``own_pos`` is ``pos[observers]``."""
        index = self._index[name]  # (A, K)
        rel = pos[index] - own_pos[:, None, :]
        visible = np.ones(index.shape, dtype=bool)
        k = self._k[name]
        if self.radius is not None or k is not None:
            dist = np.sqrt((rel**2).sum(-1))  # (A, K)
            if self.radius is not None:
                visible = dist <= self.radius
            if k is not None:
                order = np.argsort(np.where(visible, dist, np.inf), axis=1, kind="stable")[:, :k]
                index = np.take_along_axis(index, order, axis=1)
                rel = np.take_along_axis(rel, order[..., None], axis=1)
                visible = np.take_along_axis(visible, order, axis=1)
        return index, rel, visible

    def entity_indices(self, pos: np.ndarray) -> dict[str, np.ndarray]:
        """Per group, ``(A, max_entities)`` indices into ``world.entities`` of what each observer's
        observation slot holds, -1 where the slot is padding or hidden (for drawing attention)."""
        out, own_pos = {}, pos[self.observers]
        for group, *_ in self._slices:
            index, _, visible = self._visible(group.name, pos, own_pos)
            padded = np.full((len(self.observers), group.max_entities), -1, dtype=np.int64)
            padded[:, : index.shape[1]] = np.where(visible, index, -1)
            out[group.name] = padded
        return out

    def observe(self, pos: np.ndarray, vel: np.ndarray, extra: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Flat observations ``(n_observers, flat_dim)`` from entity states ``pos, vel (E, 2)`` and,
        for groups with task features, ``extra[group] (E, F)`` (rows of other entities unused)."""
        n = len(self.observers)
        out = np.zeros((n, self.layout.flat_dim), dtype=np.float32)
        own_pos = pos[self.observers]
        out[:, 0:2] = own_pos
        out[:, 2:4] = vel[self.observers]
        for group, f0, m0, _ in self._slices:
            index, rel, visible = self._visible(group.name, pos, own_pos)
            hideable = self.radius is not None or self._k[group.name] is not None  # else the mask is all ones
            features = out[:, f0:m0].reshape(n, group.max_entities, group.n_features)
            shown = index.shape[1]
            features[:, :shown, :2] = rel * visible[..., None] if hideable else rel
            features[:, :shown, 2:4] = vel[index] * visible[..., None] if hideable else vel[index]
            if group.n_features > ENTITY_FEATURES:
                if extra is None or group.name not in extra:
                    raise ValueError(f"group {group.name!r} has task features: pass them as extra[{group.name!r}]")
                task = extra[group.name][index]
                features[:, :shown, ENTITY_FEATURES:] = task * visible[..., None] if hideable else task
            out[:, m0 : m0 + shown] = visible
        return out
