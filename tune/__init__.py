"""Optuna tuning of sb3-hgat runs (search space, objective, CLI): not built yet, see issue 4."""
