"""What each change buys, on the same seeds and budget: ``benchmarks/results/ablations.md``.

    python -m benchmarks.main_job --name comm_navigation3 --hyperparams benchmarks/ablations/communication.yaml
    python -m benchmarks.ablations                   # re-evaluates every seed's model of each row

Each row is a set of runs of ``benchmarks.main_job`` (``runs/<name>/seed<S>/``); every seed's saved
model plays the same 100 held-out games (seeds 10000+), so that the rows differ by the change only.
Beside the rule's S% it gives the S% had the radius been 0.1 or 0.2 (a near miss shows). The run
folders stay on the machine that trained them: a row whose runs are not here keeps its line from
the committed table, and a row with some of its seeds here takes the others from its summary
(``benchmarks/results/<name>.json``), so a rebuild on another machine loses nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from benchmarks.attempts import written_wall_clock
from benchmarks.main_job import runs_elsewhere
from benchmarks.stats import mean_std

RESULTS = Path(__file__).parent / "results"
# (task, change, runs folder, settings file[, actor]): rows of one task compare against its first.
# actor "trained": the runs' deterministic actions from the trained actor, not its average
# (HGATPolicy's actor_averaging), so a pair of rows compares the two on the same training runs
ROWS = [
    (
        "navigation N = 3",
        "the default (force action, success bonus 10, averaged actor)",
        "main_job_navigation3",
        "defaults",
    ),
    (
        "navigation N = 3",
        "the recipe before: force action alone (no success bonus, the trained actor)",
        "before_navigation3",
        "benchmarks/ablations/navigation_before.yaml",
    ),
    (
        "navigation N = 3",
        "the recipe before + success bonus 10",
        "bonus_navigation3",
        "benchmarks/ablations/navigation_success_bonus.yaml",
    ),
    (
        "navigation N = 3",
        "the recipe before + averaged actor (actor_averaging 0.001)",
        "averaged_navigation3",
        "benchmarks/ablations/actor_averaging.yaml",
    ),
    (
        "navigation N = 3",
        "the same runs, deterministic actions from the trained actor",
        "averaged_navigation3",
        "benchmarks/ablations/actor_averaging.yaml",
        "trained",
    ),
    (
        "navigation N = 3",
        "MPE2's 5-dim action (the default before the force action)",
        "mpe_action_navigation3",
        "benchmarks/ablations/navigation_mpe_action.yaml",
    ),
    (
        "navigation N = 3",
        "communicating actor, 3 rounds of messages (MPE2's action)",
        "comm_navigation3",
        "benchmarks/ablations/communication.yaml",
    ),
    (
        "navigation N = 3",
        "learning rate falling linearly from 1e-3 to 0 (lin_1e-3; MPE2's action)",
        "lr_decay_navigation3",
        "benchmarks/ablations/lr_decay.yaml",
    ),
    (
        "navigation N = 3",
        "MAAC (MLP encoder, attention critic) with HGATSAC's encoder sharing: one encoder for actor and"
        " critics, trained by the critic's loss (MAAC's own Table 1 cells, separate encoders: S% 1.3 ± 0.5)",
        "maac_shared_navigation3",
        "benchmarks/ablations/maac_shared_encoder.yaml",
    ),
    (
        "navigation N = 3",
        "HGATSAC without the hierarchy: one level of graph attention over every entity of every group"
        " (`GraphAttentionExtractor`), the same sizes and training",
        "single_level_navigation3",
        "benchmarks/ablations/single_level_attention.yaml",
    ),
    (
        "navigation N = 7",
        "1.5M agent-steps, the navigation recipe",
        "main_job_navigation7_long",
        "benchmarks/recipes/navigation7_long.yaml",
    ),
    (
        "navigation N = 7",
        "1.5M agent-steps, the recipe before (no success bonus, the trained actor)",
        "before_navigation7_long",
        "benchmarks/ablations/navigation7_long_before.yaml",
    ),
    (
        "navigation N = 7",
        "3M agent-steps, the navigation recipe (seeds 0-1 went on from their 1.5M runs)",
        "main_job_navigation7_3m",
        "benchmarks/recipes/navigation7_3m.yaml",
    ),
    ("line N = 5", "the default (force action; trained before the averaged actor)", "main_job_line5", "defaults"),
    (
        "line N = 5",
        "communicating actor, 3 rounds of messages (no averaged actor, as in the row above; its minutes are"
        " from a CPU about 2.2x slower than the row above's)",
        "comm_line5",
        "benchmarks/ablations/line_communication.yaml",
    ),
    ("polygon N = 4", "the default (force action; trained before the averaged actor)", "main_job_polygon4", "defaults"),
    (
        "pursuit N = 4",
        "the recipe at 1.2M agent-steps (shaping c = 10, success bonus 100, caught flags observed, averaged actor;"
        " return with the bonus)",
        "main_job_pursuit4",
        "timesteps: 1200000",
    ),
    (
        "pursuit N = 4",
        "2M agent-steps, the default now (the runs went on from the 1.2M runs above)",
        "main_job_pursuit4_2m",
        "benchmarks/recipes/pursuit4_2m.yaml",
    ),
    (
        "pursuit N = 4",
        "the 1.2M runs, deterministic actions from the trained actor (the recipe before)",
        "unaveraged_pursuit4",
        "benchmarks/ablations/pursuit_unaveraged.yaml",
    ),
    (
        "pursuit N = 4",
        "no success bonus (the recipe before that)",
        "shaping_pursuit4",
        "benchmarks/ablations/pursuit_no_bonus.yaml",
    ),
]


def evaluate_runs(name: str, episodes: int, actor: str = "averaged") -> list[dict]:
    """Every finished seed of ``runs/<name>/`` on the held-out games; ``actor="trained"`` plays the
    trained actor where the model has an averaged one."""
    from sb3_hgat.evaluation import evaluate
    from sb3_hgat.experiment import EVAL_SEED, has_finished, load_for_task, make_eval_envs

    rows = []
    for folder in sorted((Path("runs") / name).glob("seed*")):
        if not has_finished(folder):  # an interrupted run leaves a model.zip too
            continue
        model, config = load_for_task(str(folder / "model.zip"), None, None, lambda c: make_eval_envs(c, episodes))
        if actor == "trained" and getattr(model.policy, "actor_average", None) is not None:
            model.policy.actor_average = None  # predict falls back on the trained actor
        env = model.get_env()
        env.seed(EVAL_SEED)  # loading re-seeded it with the training seed
        result = evaluate(model, env, episodes)
        saved = json.loads((folder / "evaluation.json").read_text())
        minutes, _ = written_wall_clock(folder)
        seed = int(folder.name.removeprefix("seed"))
        rows.append({"seed": seed, "timesteps": saved["timesteps"], "minutes": minutes, **result.as_dict()})
    return rows


def held_runs(name: str, here: set[int], episodes: int) -> list[dict] | None:
    """The seeds of the committed summary ``<name>.json`` whose run folders are not here (they stay
    on the machine that trained them), in ``evaluate_runs``' form: its evaluation of each seed is the
    same replay of the same final model on the same games. None where one was not on these games."""
    held = runs_elsewhere(RESULTS / f"{name}.json", Path("runs") / name)
    elsewhere = [r for r in held if r["seed"] not in here]
    if any(r.get("n_episodes") != episodes for r in elsewhere):
        return None
    keys = ("seed", "timesteps", "success_rate", "mean_return")
    return [
        {**{k: r[k] for k in keys}, "within": r.get("within", {}), "minutes": r["command_minutes"]} for r in elsewhere
    ]


def committed_rows(path: Path) -> dict[tuple[str, str], str]:
    """The rows of a table written before, by (task, change)."""
    rows = {}
    for line in path.read_text().splitlines() if path.is_file() else []:
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 11:
            rows[(cells[0], cells[1])] = line
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    args = parser.parse_args(argv)
    lines = [
        "# Ablations: one change per row, the same seeds and budget as the row it is compared with",
        "",
        "Every seed's final model replayed on the same 100 held-out games (seeds 10000+, deterministic",
        "actions, the paper's 25-step episodes); S% under the task's rule, then the S% had the rule's",
        "radius been 0.1 or 0.2 (the share of episodes whose team came that close at some step).",
        "`python -m benchmarks.ablations` rebuilds it from the runs of `python -m benchmarks.main_job`.",
        "Each return is under the reward its runs trained on (a success bonus counts where there is one).",
        "",
        "| task | change | settings | seeds | S% per seed | S% | S% within 0.1 | S% within 0.2 | return "
        "| agent-steps | minutes per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    committed = committed_rows(RESULTS / "ablations.md")
    for task, change, name, settings, *actor in ROWS:
        runs = evaluate_runs(name, args.episodes, *actor)
        if runs:  # seeds that ran elsewhere come from the row's summary, where it can stand for them
            elsewhere = held_runs(name, {run["seed"] for run in runs}, args.episodes)
            # (its evaluations are the averaged actor's: a row of the trained actor keeps its line)
            usable = elsewhere is not None and not (elsewhere and actor)
            runs = sorted(runs + elsewhere, key=lambda run: run["seed"]) if usable else []
        settings = f"`{settings}`" if settings != "defaults" else "defaults"
        if not runs:
            lines.append(committed.get((task, change), f"| {task} | {change} | {settings} | – | not run | | | | | | |"))
            continue
        within = {r: [run["within"].get(r, np.nan) for run in runs] for r in ("0.1", "0.2")}
        cells = [
            task,
            change,
            settings,
            ", ".join(str(run["seed"]) for run in runs),
            " / ".join(f"{100 * run['success_rate']:.0f}" for run in runs),
            f"**{mean_std([run['success_rate'] for run in runs], 100)}**",
            mean_std(within["0.1"], 100),
            mean_std(within["0.2"], 100),
            mean_std([run["mean_return"] for run in runs]),
            f"{runs[0]['timesteps']:,}",
            mean_std([run["minutes"] for run in runs]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    lines.append("")
    (RESULTS / "ablations.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
