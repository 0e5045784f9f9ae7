"""sb3-hgat: multi-agent hierarchical graph attention actor-critic (MAHGAC) for Stable-Baselines3."""

from sb3_hgat.baselines import DGN, MAAC, G2ANet
from sb3_hgat.buffers import MultiAgentReplayBuffer
from sb3_hgat.extractors import DGNExtractor, FlatExtractor, GraphAttentionExtractor, HGATExtractor
from sb3_hgat.hgat import HGAT
from sb3_hgat.hgat_sac import HGATSAC
from sb3_hgat.layout import EntityGroup, EntityLayout, GraphBox
from sb3_hgat.maddpg import MADDPG
from sb3_hgat.mpe import MPEGraphEnv
from sb3_hgat.normalize import GraphVecNormalize
from sb3_hgat.policies import HGATPolicy
from sb3_hgat.registry import make_env, make_vec_env, register
from sb3_hgat.vec_env import ModelOpponent, MultiAgentVecEnv

MlpPolicy = HGATPolicy

__version__ = "0.1.0"

__all__ = [
    "DGN",
    "HGAT",
    "HGATSAC",
    "MAAC",
    "MADDPG",
    "DGNExtractor",
    "G2ANet",
    "EntityGroup",
    "EntityLayout",
    "FlatExtractor",
    "GraphAttentionExtractor",
    "GraphBox",
    "GraphVecNormalize",
    "HGATExtractor",
    "HGATPolicy",
    "MPEGraphEnv",
    "MlpPolicy",
    "ModelOpponent",
    "MultiAgentReplayBuffer",
    "MultiAgentVecEnv",
    "make_env",
    "make_vec_env",
    "register",
]
