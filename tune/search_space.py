"""What Optuna searches over, written in the shape of ``sb3-hgat train --hyperparams`` files."""

from __future__ import annotations

from typing import Any

import optuna

NET_ARCHS = {"64-64": [64, 64], "128-128": [128, 128], "256-256": [256, 256]}


def sample_sac(trial: optuna.Trial) -> dict[str, Any]:
    """SAC's own knobs, shared by HGATSAC and the plain-SAC baseline (same tuning effort)."""
    train_freq = trial.suggest_categorical("train_freq", [1, 2, 4])
    return {
        "algorithm": {
            "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
            "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512, 1024]),
            "tau": trial.suggest_categorical("tau", [0.001, 0.005, 0.01, 0.02]),
            "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.99]),
            "ent_coef": trial.suggest_categorical("ent_coef", ["auto", "auto_0.1", 0.01, 0.05]),
            "train_freq": train_freq,
            "gradient_steps": train_freq * trial.suggest_categorical("updates_per_step", [1, 2]),
            "policy_kwargs": {"net_arch": NET_ARCHS[trial.suggest_categorical("net_arch", list(NET_ARCHS))]},
        }
    }


def sample_hgatsac(trial: optuna.Trial) -> dict[str, Any]:
    """SAC's knobs plus the graph attention: embedding size, heads, hops."""
    config = sample_sac(trial)
    embed_dim = trial.suggest_categorical("embed_dim", [32, 64, 128])
    config["algorithm"]["policy_kwargs"]["features_extractor_kwargs"] = {
        "embed_dim": embed_dim,
        "n_heads": trial.suggest_categorical("n_heads", [1, 2, 4]),
        "hops": trial.suggest_int("hops", 1, 3),
    }
    return config


SPACES = {"hgatsac": sample_hgatsac, "sac": sample_sac}
