"""The flat observation contract: self features followed by padded, masked entity groups.

Every controlled agent sees one flat float32 vector so that SB3's tools (replay buffers, plain
``SAC("MlpPolicy")``) take it unchanged; :class:`EntityLayout` says how to read it back as a
graph. The masks are 0/1 and must stay so: SB3's ``VecNormalize`` would rescale them with the
features and blind the attention, so normalise graph observations with
:class:`sb3_hgat.GraphVecNormalize`, which leaves the masks alone::

    [ self (S) | group 1 features (K_1 * F_1) | group 1 mask (K_1) | group 2 ... ]

Packing and unpacking are slices and reshapes over arbitrary leading batch dimensions, in numpy
or torch alike; there is no Python loop over entities (only over the few groups).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class EntityGroup:
    """A named group of up to ``max_entities`` entities with ``n_features`` features each."""

    name: str
    max_entities: int
    n_features: int

    def __post_init__(self) -> None:
        if self.max_entities < 1 or self.n_features < 1:
            raise ValueError(
                f"group {self.name!r} needs max_entities >= 1 and n_features >= 1, "
                f"got {self.max_entities} and {self.n_features}"
            )

    @property
    def size(self) -> int:
        """Flat length of this group: features plus one mask entry per entity."""
        return self.max_entities * (self.n_features + 1)


class GroupView(NamedTuple):
    """One group of an unpacked observation: ``features (..., K, F)`` and ``mask (..., K)``."""

    features: Any
    mask: Any


@dataclass(frozen=True)
class EntityLayout:
    """How a flat observation splits into self features and groups of padded entities.

    Two layouts are *compatible* (a network built for one runs on the other) when they have the
    same self size and the same group names and feature sizes; entity counts may differ.
    """

    self_dim: int
    groups: tuple[EntityGroup, ...]

    def __post_init__(self) -> None:
        if self.self_dim < 0:
            raise ValueError(f"self_dim must be >= 0, got {self.self_dim}")
        if not self.groups:
            raise ValueError("an EntityLayout needs at least one entity group")
        names = [g.name for g in self.groups]
        if len(set(names)) != len(names):
            raise ValueError(f"group names must be unique, got {names}")

    @property
    def flat_dim(self) -> int:
        return self.self_dim + sum(g.size for g in self.groups)

    @property
    def group_names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.groups)

    def group(self, name: str) -> EntityGroup:
        for g in self.groups:
            if g.name == name:
                return g
        raise KeyError(f"layout has no group {name!r}; groups: {', '.join(self.group_names)}")

    def signature(self) -> tuple:
        """What a network's weights depend on: self size, group names and feature sizes."""
        return (self.self_dim, tuple((g.name, g.n_features) for g in self.groups))

    def is_compatible(self, other: EntityLayout) -> bool:
        return self.signature() == other.signature()

    def offsets(self) -> list[tuple[EntityGroup, int, int, int]]:
        """(group, features start, mask start, end) for each group."""
        out, start = [], self.self_dim
        for g in self.groups:
            mask_start = start + g.max_entities * g.n_features
            out.append((g, start, mask_start, mask_start + g.max_entities))
            start = mask_start + g.max_entities
        return out

    def mask_columns(self) -> np.ndarray:
        """The flat indices of every group's mask entries: what must stay 0/1 (see :class:`GraphVecNormalize`)."""
        return np.concatenate([np.arange(m0, end) for _, _, m0, end in self.offsets()])

    def unpack(self, flat: Any) -> tuple[Any, dict[str, GroupView]]:
        """Split ``flat (..., flat_dim)`` into ``self (..., S)`` and per-group views.

        Works on numpy arrays and torch tensors; the results are views where the backend allows.
        """
        if flat.shape[-1] != self.flat_dim:
            raise ValueError(
                f"observation has {flat.shape[-1]} features but the layout expects {self.flat_dim}; "
                "was the model built for another task or team size?"
            )
        lead = tuple(flat.shape[:-1])
        groups = {}
        for g, f0, m0, end in self.offsets():
            features = flat[..., f0:m0].reshape(lead + (g.max_entities, g.n_features))
            groups[g.name] = GroupView(features, flat[..., m0:end])
        return flat[..., : self.self_dim], groups

    def pack(self, self_features: Any, groups: dict[str, GroupView | tuple]) -> Any:
        """Inverse of :meth:`unpack`: concatenate self features and every group in layout order."""
        missing = set(self.group_names) - set(groups)
        if missing:
            raise ValueError(f"pack() is missing groups {sorted(missing)}")
        lead = tuple(self_features.shape[:-1])
        parts = [self_features]
        for g in self.groups:
            features, mask = groups[g.name]
            expected = lead + (g.max_entities, g.n_features)
            if tuple(features.shape) != expected or tuple(mask.shape) != expected[:-1]:
                raise ValueError(
                    f"group {g.name!r} expects features {expected} and mask {expected[:-1]}, "
                    f"got {tuple(features.shape)} and {tuple(mask.shape)}"
                )
            parts += [features.reshape(lead + (-1,)), mask]
        if isinstance(self_features, np.ndarray):
            return np.concatenate(parts, axis=-1)
        import torch

        return torch.cat([p.to(self_features.dtype) for p in parts], dim=-1)

    def with_max_entities(self, **max_entities: int) -> EntityLayout:
        """The same layout with some groups padded to other sizes."""
        unknown = set(max_entities) - set(self.group_names)
        if unknown:
            raise ValueError(f"unknown groups {sorted(unknown)}; groups: {', '.join(self.group_names)}")
        groups = tuple(EntityGroup(g.name, max_entities.get(g.name, g.max_entities), g.n_features) for g in self.groups)
        return EntityLayout(self.self_dim, groups)


class GraphBox(gym.spaces.Box):
    """A flat float32 ``Box`` that carries its :class:`EntityLayout`, so saved models describe themselves."""

    def __init__(self, layout: EntityLayout, seed: int | None = None) -> None:
        self.layout = layout
        super().__init__(-np.inf, np.inf, shape=(layout.flat_dim,), dtype=np.float32, seed=seed)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GraphBox) and other.layout == self.layout and super().__eq__(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        groups = ", ".join(f"{g.name}: {g.max_entities}x{g.n_features}" for g in self.layout.groups)
        return f"GraphBox(self={self.layout.self_dim}, {groups})"


def layout_of(space: gym.Space) -> EntityLayout | None:
    """The layout an observation space carries, or None for a plain space."""
    return getattr(space, "layout", None)
