"""What Optuna searches over, written in the shape of ``sb3-hgat train --hyperparams`` files."""

from __future__ import annotations

from typing import Any

import optuna

NET_ARCHS = {"64-64": [64, 64], "128-128": [128, 128], "256-256": [256, 256]}


def sample_off_policy(trial: optuna.Trial) -> dict[str, Any]:
    """The knobs every off-policy method shares (SAC's and MADDPG's): same tuning effort."""
    train_freq = trial.suggest_categorical("train_freq", [1, 2, 4])
    return {
        "algorithm": {
            "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
            "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512, 1024]),
            "tau": trial.suggest_categorical("tau", [0.001, 0.005, 0.01, 0.02]),
            "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.99]),
            "train_freq": train_freq,
            "gradient_steps": train_freq * trial.suggest_categorical("updates_per_step", [1, 2]),
            "policy_kwargs": {"net_arch": NET_ARCHS[trial.suggest_categorical("net_arch", list(NET_ARCHS))]},
        }
    }


def sample_sac(trial: optuna.Trial) -> dict[str, Any]:
    """The shared knobs and SAC's entropy coefficient: SAC, MAAC, G2ANet, and HGATSAC's base."""
    config = sample_off_policy(trial)
    config["algorithm"]["ent_coef"] = trial.suggest_categorical("ent_coef", ["auto", "auto_0.1", 0.01, 0.05])
    return config


def sample_maddpg(trial: optuna.Trial) -> dict[str, Any]:
    config = sample_off_policy(trial)
    config["algorithm"]["exploration_noise"] = trial.suggest_categorical("exploration_noise", [0.05, 0.1, 0.2, 0.3])
    return config


def sample_ppo(trial: optuna.Trial) -> dict[str, Any]:
    return {
        "algorithm": {
            "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
            "n_steps": trial.suggest_categorical("n_steps", [64, 128, 256]),
            "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512, 1024]),
            "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.99]),
            "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
            "ent_coef": trial.suggest_categorical("ent_coef", [0.0, 0.001, 0.01]),
            "policy_kwargs": {"net_arch": NET_ARCHS[trial.suggest_categorical("net_arch", list(NET_ARCHS))]},
        }
    }


def sample_hgatsac(trial: optuna.Trial) -> dict[str, Any]:
    """SAC's knobs plus the graph attention: embedding size, heads, hops (DGN: its layers)."""
    config = sample_sac(trial)
    embed_dim = trial.suggest_categorical("embed_dim", [32, 64, 128])
    config["algorithm"]["policy_kwargs"]["features_extractor_kwargs"] = {
        "embed_dim": embed_dim,
        "n_heads": trial.suggest_categorical("n_heads", [1, 2, 4]),
        "hops": trial.suggest_int("hops", 1, 3),
    }
    return config


def sample_flat_attention(trial: optuna.Trial) -> dict[str, Any]:
    """SAC's knobs plus the size of the MLP encoders (MAAC, G2ANet)."""
    config = sample_sac(trial)
    embed_dim = trial.suggest_categorical("embed_dim", [32, 64, 128])
    config["algorithm"]["policy_kwargs"]["features_extractor_kwargs"] = {"embed_dim": embed_dim}
    return config


SPACES = {
    "hgatsac": sample_hgatsac,
    "dgn": sample_hgatsac,
    "maac": sample_flat_attention,
    "g2anet": sample_flat_attention,
    "maddpg": sample_maddpg,
    "sac": sample_sac,
    "ppo": sample_ppo,
}
