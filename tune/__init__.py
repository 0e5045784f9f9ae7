"""Optuna tuning of sb3-hgat runs: search space, objective, workers on shared storages, report."""
