"""A study's summary: the best trials as a table, optimisation history and parameter importance as
PNGs, and ``best.yaml``, which ``sb3-hgat train --hyperparams`` takes as it is."""

from __future__ import annotations

from pathlib import Path

import optuna
import yaml
from optuna.trial import TrialState

from sb3_hgat.tune.objective import Objective


def best_config(study: optuna.Study) -> dict:
    """The best trial's settings, in the train YAML format, rebuilt from the study's base config."""
    objective = Objective(study.user_attrs["base_config"], study.user_attrs.get("algo", "hgatsac"))
    return objective.config(optuna.trial.FixedTrial(study.best_trial.params))


def write_report(study: optuna.Study, out: Path, top: int = 10) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as optuna_plots

    out.mkdir(parents=True, exist_ok=True)
    complete = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)), key=lambda t: -t.value)
    if not complete:
        raise ValueError(f"study {study.study_name!r} has no completed trial yet")
    counts = {state.name: len(study.get_trials(deepcopy=False, states=(state,))) for state in TrialState}
    params = sorted({p for t in complete for p in t.params})
    base = study.user_attrs.get("base_config", {})
    lines = [
        f"# Study {study.study_name}",
        "",
        f"Task {base.get('task')} with {base.get('n_agents')} agents, "
        f"tuning {study.user_attrs.get('algo', 'hgatsac')}; "
        f"{base.get('timesteps')} agent-steps per trial, evaluations of {base.get('eval_episodes')} episodes; "
        "score = success rate + 1e-4 tanh(return / 100); minutes: each trial's wall-clock, "
        "beside whatever ran with it.",
        "",
        "Trials: " + ", ".join(f"{n} {name.lower()}" for name, n in counts.items() if n),
        "",
        "| trial | score | S% | return | minutes | " + " | ".join(params) + " |",
        "|---" * (len(params) + 5) + "|",
    ]
    for t in complete[:top]:
        minutes = t.duration.total_seconds() / 60
        s_percent, mean_return = t.user_attrs.get("success_rate"), t.user_attrs.get("mean_return")
        measured = [
            "–" if s_percent is None else f"{100 * s_percent:.0f}",
            "–" if mean_return is None else f"{mean_return:.2f}",
        ]
        cells = [f"{t.value:.4g}", *measured, f"{minutes:.1f}", *(str(t.params.get(p, "")) for p in params)]
        lines.append(f"| {t.number} | " + " | ".join(cells) + " |")
    failed = study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
    if failed:
        lines += ["", "Failed trials:", *[f"- {t.number}: {t.user_attrs.get('fail_reason', '?')}" for t in failed]]
    optuna_plots.plot_optimization_history(study).figure.savefig(out / "history.png", dpi=100, bbox_inches="tight")
    plt.close("all")
    try:
        optuna_plots.plot_param_importances(study).figure.savefig(out / "importance.png", dpi=100, bbox_inches="tight")
        lines += ["", "![history](history.png) ![importance](importance.png)"]
    except (RuntimeError, ValueError, ZeroDivisionError) as error:  # too few or too uniform trials
        lines += ["", "![history](history.png)", "", f"(no parameter importance: {error})"]
    plt.close("all")
    (out / "best.yaml").write_text(yaml.safe_dump(best_config(study), sort_keys=False))
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return lines
