"""sb3-hgat: multi-agent hierarchical graph attention actor-critic (MAHGAC) for Stable-Baselines3."""

from sb3_hgat.layout import EntityGroup, EntityLayout, GraphBox
from sb3_hgat.vec_env import ModelOpponent, MultiAgentVecEnv

__version__ = "0.1.0"

__all__ = ["EntityGroup", "EntityLayout", "GraphBox", "ModelOpponent", "MultiAgentVecEnv"]
