"""Every task's learned result beside its ceiling and the paper's figure: ``tasks.md`` and a PNG.

    python -m benchmarks.main_job --task line --seeds 0 1 2     # the runs (one summary per task)
    python -m benchmarks.tasks                                  # the table from the summaries

Reads the summaries ``benchmarks/results/<name>.json`` that ``TABLE`` names (``--names`` others); the
ceiling is the scripted team of :mod:`sb3_hgat.envs.scripted` on 100 held-out games (the chase heuristic
in pursuit), under the run's own env settings.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.stats import mean_std

RESULTS = Path(__file__).parent / "results"

# MAHGAC's S% and MEL in the paper (Table 1; navigation N = 7 from Table 2, which gives no MEL)
PAPER = {
    ("navigation", 3): (86.38, 3.72),
    ("navigation", 7): (86.27, None),
    ("line", 5): (91.33, 7.11),
    ("polygon", 4): (92.87, 5.29),
    ("pursuit", 4): (86.65, 5.78),
    ("pursuit", 3): (None, None),
}
# the bar each task is held to, in S%: a fixed one, or against the ceiling (pursuit: the chase
# heuristic's S%; navigation at 7 agents: 70 % of the scripted team's)
TARGETS = {("navigation", 3): 90, ("line", 5): 85, ("polygon", 4): 95}
# the summaries of tasks.md: each task's recipe runs, and the settings they were set against
TABLE = [
    "half_updates_4m_line5",
    "main_job_line5",
    "every_step_line5",
    "half_updates_line5",
    "main_job_navigation3",
    "main_job_avx512_navigation3",
    "main_job_navigation7",
    "main_job_navigation7_long",
    "main_job_navigation7_3m",
    "half_updates_polygon4",
    "main_job_polygon4",
    "main_job_pursuit3",
    "main_job_pursuit4",
    "main_job_pursuit4_2m",
]


def target(task: str, n_agents: int, ceiling_s: float) -> float | None:
    if task == "pursuit":
        return ceiling_s
    if (task, n_agents) == ("navigation", 7):
        return 0.7 * ceiling_s
    return TARGETS.get((task, n_agents))


def row(summary: dict, ceiling: dict, name: str) -> tuple[str, tuple[bool, bool] | None]:
    from sb3_hgat.experiment import choose_checkpoint as select

    runs = summary["runs"]
    key = (summary["task"], summary["n_agents"])
    s_values = [100 * r["success_rate"] for r in runs]
    # the summary keeps each seed's choice; runs summarised before it did are chosen in their folder
    chosen = [r.get("chosen_checkpoint") or select(Path("runs") / name / f"seed{r['seed']}") for r in runs]
    chosen_s = [100 * c["success_rate"] for c in chosen]
    ceiling_s = 100 * ceiling["success_rate"]
    bar = target(*key, ceiling_s)
    met = None if bar is None else (bool(np.mean(s_values) >= bar), bool(np.mean(chosen_s) >= bar))
    paper_s, paper_mel = PAPER.get(key, (None, None))
    per_seed = " / ".join(f"{s:.0f}" for s in s_values)
    minutes = mean_std([r["command_minutes"] for r in runs])
    cells = [
        summary["task"],
        str(summary["n_agents"]),
        per_seed,
        f"**{mean_std(s_values)}**",
        " / ".join(f"{v:.0f}" for v in chosen_s) + f": **{mean_std(chosen_s)}**",
        mean_std([r["mel"] for r in runs]),
        mean_std([r["mean_return"] for r in runs]),
        f"{ceiling_s:.0f} (MEL {ceiling['mel']:.1f})",
        "–" if paper_s is None else f"{paper_s:.1f}" + ("" if paper_mel is None else f" (MEL {paper_mel:.2f})"),
        "–" if bar is None else f"≥ {bar:.1f}: " + " / ".join("yes" if m else "no" for m in met),
        f"{summary['timesteps'] / 1e6:.2f}M",
        minutes,
    ]
    return "| " + " | ".join(cells) + " |", met


# today's recipe of each task, the runs tasks.png shows (tasks.md also has the settings they replaced)
RECIPES = {
    ("navigation", 3): "main_job_navigation3",
    ("navigation", 7): "main_job_navigation7_3m",
    ("line", 5): "half_updates_4m_line5",
    ("polygon", 4): "half_updates_polygon4",
    ("pursuit", 4): "main_job_pursuit4_2m",
}


def plot(summaries: dict[str, dict], ceilings: dict[str, dict], path: Path) -> Any:
    """One row per task (today's recipe): S% and return against agent-steps, each seed a thin line,
    their mean bold, the paper's S% and the scripted reference as horizontal lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks.plots import draw_references, draw_seeds, task_title

    rows = [(key, name) for key, name in RECIPES.items() if name in summaries]
    fig, axes = plt.subplots(len(rows), 2, figsize=(9, 2.2 * len(rows)), squeeze=False)
    for row_axes, ((task, n), name) in zip(axes, rows):
        summary, ceiling = summaries[name], ceilings[name]
        histories = [run["history"] for run in summary["runs"]]
        for ax, key, scale in ((row_axes[0], "success_rate", 100), (row_axes[1], "mean_return", 1)):
            for history in histories:
                steps = [h["timesteps"] / 1e6 for h in history]
                ax.plot(steps, [scale * h[key] for h in history], color="C0", lw=0.5, alpha=0.5)
            draw_seeds(ax, histories, key, scale, "C0", "HGATSAC: mean over seeds, range shaded, thin: each seed")
        paper_s = PAPER.get((task, n), (None, None))[0]
        draw_references(row_axes[0], paper_s, 100 * ceiling["success_rate"])
        row_axes[0].set_ylim(-2, 102)
        row_axes[0].set_ylabel("S% (100 games)")
        row_axes[1].set_ylabel("return")
        budget = f"{summary['timesteps'] / 1e6:.2g}M agent-steps"
        row_axes[0].set_title(f"{task_title(task, n)}: success ({len(histories)} seeds, {budget})", fontsize=9)
        row_axes[1].set_title(f"{task_title(task, n)}: return", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("agent-steps (M)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.tight_layout()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.subplots_adjust(bottom=0.9 / (2.2 * len(rows)) + 0.02)
    fig.savefig(path, dpi=100)
    return fig


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--names", nargs="+", default=TABLE, help="summaries to tabulate (default: tasks.md's)")
    args = parser.parse_args(argv)
    import matplotlib.pyplot as plt

    from sb3_hgat.envs.scripted import ceiling

    names = args.names
    summaries = [json.loads((RESULTS / f"{name}.json").read_text()) for name in names]
    by_budget = sorted(zip(names, summaries), key=lambda p: (p[1]["task"], p[1]["n_agents"], p[1]["timesteps"]))
    names, summaries = [name for name, _ in by_budget], [summary for _, summary in by_budget]
    lines = [
        "# Every task, learned by `sb3-hgat train --task T` (its defaults), against its ceiling",
        "",
        "Each seed: the whole command on this 2-core machine (one torch thread; two runs side by side",
        "where the minutes say so), then 100 evaluation episodes on held-out games (seeds 10000+,",
        "deterministic actions), the paper's 25-step episodes and success rules. Ceiling: the scripted",
        "team that knows every position (`python -m sb3_hgat.envs.scripted`; pursuit: the chase heuristic), 100",
        "games seeded 10000+. Paper: MAHGAC in Li et al.'s Tables 1-2.",
        "",
        "Two S% columns: the final model's, and that of the checkpoint `python -m benchmarks.checkpoints`",
        "picks among the last five (one every 50 000 agent-steps) by S% on 50 *validation* games (seeds",
        "20000+, apart from the test games), as SB3's `EvalCallback(best_model_save_path=...)` would: the",
        "policies swing between evaluations, so the final model alone is a draw. MEL and return: final model.",
        "Target met?: final / chosen. Deterministic actions come from the averaged actor (HGATPolicy's",
        "`actor_averaging`, 0.001 by default) in the runs made since it exists: every row but line at",
        "44.5 minutes, polygon at 25 and navigation N = 7 at 0.45M, which ran before it and act through",
        "the trained actor.",
        "Navigation N = 7 at 3M: seeds 0 and 1 went on from the 1.5M runs' last checkpoints, replay",
        "buffers included (`sb3-hgat train --resume` with the budget raised to 3M; no schedule depends",
        "on the budget), seeds 2-4 ran 3M in one go (3-4 on an AMD EPYC with AVX-512); the minutes of",
        "seeds 0-1 are both parts together. Pursuit N = 4 at",
        "2M (the recipe now): every seed went on the same way from its 1.2M run, which ran when 1.2M",
        "was pursuit's default (its command, `--task pursuit`, now runs 2M). Navigation N = 3 (the main",
        "job): one update every second VecEnv step (`train_freq 2`, its default since December 2026),",
        "one run at a time, seeds 0-2 on an Intel Xeon with AMX and seeds 0-4 on an AMD EPYC with AVX-512",
        "(`main_job_avx512_navigation3`); with an update every step, the default before: 99.7 ± 0.5, 15.3 ± 1.9 min",
        "side by side, 11.4 alone (`main_job_every_step_navigation3.json`, `replay_ratio.md`). Polygon",
        "N = 4: its recipe with half the updates (`train_freq 2`, its default since December 2026, with",
        "the averaged actor); the row with `--task polygon` at 25 minutes ran when it updated every step.",
        "Line N = 5: its recipe, half the updates on 4M agent-steps (`half_updates_4m.yaml`, HGATSAC's",
        "default since 20 December 2026; seeds 0-9), beside the shared 2M with an update every step and",
        "the averaged actor (`every_step.yaml`, its default from 19 to 20 December and before early",
        "December; seeds 0-2 and 5-8), with half the updates (its default from early to 19 December) and",
        "the row at 44.5 minutes, every step before the averaged actor.",
        "",
        "| task | N | S% per seed (final model) | S% mean ± std | S% of the chosen checkpoint, per seed: mean ± std "
        "| MEL | return | ceiling S% | paper S% | target met? | budget (agent-steps) | minutes per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    tops = {}
    for name, summary in zip(names, summaries):
        env_kwargs = summary["runs"][0].get("env_kwargs", {})
        top = tops[name] = ceiling(summary["task"], summary["n_agents"], episodes=100, **env_kwargs)
        line, _ = row(summary, top, name)
        lines.append(line)
    lines += ["", "Commands: " + "; ".join(f"`{s['command']}`" for s in summaries), ""]
    shown = [name for name in RECIPES.values() if name in names]  # the figure: today's recipes among them
    lines += ["`tasks.png`: today's recipe of each task (" + ", ".join(shown) + ").", ""]
    (RESULTS / "tasks.md").write_text("\n".join(lines))
    by_name = dict(zip(names, summaries))
    if shown:
        plt.close(plot({name: by_name[name] for name in shown}, tops, RESULTS / "tasks.png"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
