"""The paper's tables from the run JSONs under ``paper_runs/<budget>/``: per cell the S% and MEL
beside the paper's figure, the return and near misses, the minutes a run, and the marks and
notes that say what a cell's runs are (their code, settings, CPUs and packages); the learning
curves, the README's glance and its cost sentence. ``python -m benchmarks.paper --table T
--aggregate-only`` writes them (:func:`write_tables`); nothing here trains.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.paper import (
    BENCHMARL_METHODS,
    CURRICULUM_FIRST,
    METHODS,
    NAMES,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
    RESULTS,
    RUN_KEEPING,
    TABLE_CELLS,
    TUNED_METHODS,
    cell_config,
    curriculum_stage_config,
    final_evaluation,
    finished_runs,
    job_name,
    reference,
    run_name,
    selected_cells,
    tuned_name,
)
from benchmarks.stats import MIN_SUCCESSES_FOR_MEL, mean_std, mel_over_runs
from sb3_hgat.provenance import has_provenance


def table3_runs(runs: dict[str, dict], seeds: list[int]) -> tuple[list[dict], list[dict]]:
    """Table 3's finished cells among ``runs``: the curricula, and the runs from scratch at N = 10."""
    curricula = [c for s in seeds if (c := runs.get(job_name(("hgatsac", "line", 10, s, "", "curriculum"))))]
    scratch = [c for s in seeds if (c := runs.get(run_name("hgatsac", "line", 10, s)))]
    return recorded_or_all(curricula), recorded_or_all(scratch)


def table_runs(
    table: int, runs: dict[str, dict], methods: list[str], seeds: list[int], cells: list[tuple[str, int]] | None = None
) -> list[dict]:
    """The finished runs a table holds (``cells``: Table 1 or 2's columns shown): what its wall-clock
    line and the README's cost sentence count."""
    if table == 3:
        return sum(table3_runs(runs, seeds), [])
    shown = TABLE_CELLS[table] if cells is None else cells
    return [run for algo in methods for task, n in shown for run in cell_runs(runs, algo, task, n, seeds)]


def machine(run: dict) -> str:
    """The CPU(s) a run ran on, as the tables name them."""
    return " + ".join(run.get("cpus") or ["CPU not recorded"])


def machines(runs: list[dict]) -> str:
    """Which CPUs the runs ran on, with how many runs each: minutes from different CPUs do not compare."""
    counts = Counter(map(machine, runs))
    return "on " + "; ".join(f"{cpu} ({n} run{'s' * (n != 1)})" for cpu, n in counts.most_common())


def commits(runs: list[dict]) -> str:
    """Which commits the runs ran on, with how many runs each (a run from a checkout with uncommitted
    changes apart): ``git diff`` between two of them says what changed between their cells."""

    def code(run: dict) -> str:
        if not has_provenance(run):
            return "not recorded (†)"
        return run["provenance"]["commit"][:7] + (" with uncommitted changes" if run["provenance"].get("dirty") else "")

    counts = sorted(Counter(map(code, runs)).items(), key=lambda kept: (-kept[1], kept[0]))  # most runs first
    return "; ".join(f"{commit} ({n} run{'s' * (n != 1)})" for commit, n in counts)


def version_counts(runs: list[dict]) -> dict[str, Counter]:
    """The packages whose recorded versions differ between runs (the OS's kernel string aside),
    each with how many runs recorded each version; runs without a provenance record are skipped."""
    seen: dict[str, Counter] = {}
    for run in filter(has_provenance, runs):
        for package, version in run["provenance"]["versions"].items():
            seen.setdefault(package, Counter())[version] += 1
    return {package: kept for package, kept in seen.items() if len(kept) > 1 and package != "OS"}


def package_versions(runs: list[dict]) -> str:
    """The packages whose versions differ between the runs that record them, with how many runs
    each: a cell is like for like in its packages only where they agree."""
    differ = version_counts(runs)
    if not differ:
        return "Packages: the same versions in every run that records them."
    listed = "; ".join(
        f"{package} " + " / ".join(f"{version} ({n} run{'s' * (n != 1)})" for version, n in kept.most_common())
        for package, kept in differ.items()
    )
    return (
        f"Packages whose versions differ between the runs: {listed}"
        " (the cells whose own runs differ: `benchmarks/results/same_training.md`)."
    )


def cell_runs(runs: dict[str, dict], algo: str, task: str, n: int, seeds: list[int]) -> list[dict]:
    """The finished runs of one cell (method, task, team size), in the order of ``seeds``: those
    that record their commit and settings where the cell has any, so that no cell mixes them
    with runs of unknown code (``legacy``)."""
    return recorded_or_all([runs[k] for s in seeds if (k := run_name(algo, task, n, s)) in runs])


def recorded_or_all(found: list[dict]) -> list[dict]:
    """A cell's runs that record their commit and settings where it has any, else all of them: a
    cell never mixes runs of known code with runs of unknown code."""
    return [r for r in found if has_provenance(r)] or found


def legacy(found: list[dict]) -> str:
    """The mark of a cell whose runs predate the provenance record (their code is not known)."""
    return " †" if found and not has_provenance(found[0]) else ""


NOT_LEARNED = ("seed", "save_folder", *RUN_KEEPING)  # what names a run or how it is kept, not what it learns


def learned_settings(settings: Any) -> Any:
    """A run's settings less what names the run or saves it rather than what it learns (``NOT_LEARNED``)."""
    if not isinstance(settings, dict):
        return settings
    return {k: learned_settings(v) for k, v in settings.items() if k not in NOT_LEARNED}


def settings_agree(runs: list[dict]) -> bool:
    """Whether runs that record their settings recorded the same ones, their seed, folder and checkpoints aside."""
    kept = {json.dumps(learned_settings(r["settings"]), sort_keys=True) for r in runs if has_provenance(r)}
    return len(kept) <= 1


def marks(found: list[dict]) -> str:
    """A cell's marks: † its runs predate the provenance record, ≠ they recorded different settings."""
    return legacy(found) + ("" if settings_agree(found) else " ≠")


LEGACY_NOTE = "† the cell's runs predate the record of commit and settings in each run JSON: their code is not known."
UNEQUAL_NOTE = (
    "≠ the cell's runs recorded different settings (their seed, folder and checkpoints aside): not like for like."
)


def cell_table(
    runs: dict[str, dict],
    methods: list[str],
    seeds: list[int],
    cells: list[tuple[str, int]],
    heading: list[str],
    value: Callable[[list[dict]], str],
) -> list[str]:
    """A table of one figure per cell, ``value`` of its finished runs, marked as the S% table marks
    a cell that lacks seeds or predates the provenance record."""
    lines = ["", *heading, "", "| method | " + " | ".join(f"{t} N = {n}" for t, n in cells) + " |"]
    lines.append("|---|" + "---|" * len(cells))
    for algo in methods:
        row = [NAMES[algo]]
        for task, n in cells:
            found = cell_runs(runs, algo, task, n, seeds)
            missing = f" [{len(found)} of {len(seeds)} seeds]" if len(found) < len(seeds) else ""
            row.append(value(found) + missing + marks(found) if found else "not run")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def return_and_near_misses(found: list[dict]) -> str:
    near = mean_std([r.get("within", {}).get("0.2", np.nan) for r in found], 100)
    return mean_std([r["mean_return"] for r in found]) + ("" if near == "n/a" else f" / {near}")


def minutes_a_run(found: list[dict]) -> str:
    return mean_std([r["minutes"] for r in found]) + (" *" if len(set(map(machine, found))) > 1 else "")


RETURN_HEADING = [
    "Return (the agents' mean reward summed over an episode) / games that came within 0.2 of success",
    "at some step (%; where success is a distance, over the runs that measured it), mean ± std over the",
    "seeds that finished:",
]
MINUTES_HEADING = [
    "Minutes a run (its wall-clock, training and evaluations, one torch thread), mean ± std over the seeds",
    "that finished: what each row cost, since a method's tuned settings change its cost as well as its",
    "score; * where the cell's runs ran on different CPUs (minutes compare only on one CPU):",
]


def table_markdown(
    table: int, methods: list[str], seeds: list[int], budget: str, tasks: list[str] | None, results: Path = RESULTS
) -> str:
    runs = finished_runs(budget, results)
    lines = [f"# Table {table}, reproduced ({budget} budget)", ""]
    if table == 3:
        curricula, scratch = table3_runs(runs, seeds)
        done = [c["curriculum"] for c in curricula]
        lines += [
            "| | S% per seed | S% | S% within 0.1 | MEL | seeds | paper S% | paper MEL |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for label, rows, runs_of_row, paper in (  # runs_of_row: the run JSONs the row comes from
            ("curriculum, stage N = 5", [d["stages"][0] for d in done], curricula, PAPER_TABLE3["stage-5"]),
            ("curriculum, stage N = 10", [final_evaluation(c) for c in curricula], curricula, PAPER_TABLE3["stage-10"]),
            ("from scratch N = 10, same budget", scratch, scratch, PAPER_TABLE3["scratch"]),
        ):
            per_seed = (" / ".join(f"{100 * r['success_rate']:.0f}" for r in rows) or "not run") + marks(runs_of_row)
            s = mean_std([100 * r["success_rate"] for r in rows])
            near = mean_std([r.get("within", {}).get("0.1", np.nan) for r in rows], 100)  # n/a: not measured then
            mel = mel_over_runs(rows)
            lines.append(
                f"| {label} | {per_seed} | {s} | {near} | {mel} | {len(rows)} | {paper[0]:.1f} | {paper[1]:.2f} |"
            )
        for n in (CURRICULUM_FIRST, 10):
            top = reference("line", n)
            s, mel = f"{100 * top['success_rate']:.1f}", f"{top['mel']:.1f}"
            lines.append(f"| reference: scripted team, N = {n} | | {s} | | {mel} | | | |")
        budgets = sorted({sum(r["timesteps"] for r in d["stages"]) for d in done} | {r["timesteps"] for r in scratch})
        lines += ["", f"Agent-steps per run (curriculum: both stages together): {', '.join(map(str, budgets))}."]
        reused = [str(c["seed"]) for c in curricula if c.get("adopted_stages")]
        if reused:
            lines.append(
                f"Stage N = 5 of seeds {', '.join(reused)} is `benchmarks.main_job`'s line 5 run of the seed (the same"
                " settings, copied in by `--adopt-main-jobs`); its minutes are counted in the wall-clock. Those runs"
                " predate the near-miss figures (n/a; `ablations.md` replays them)."
            )
    else:
        cells = selected_cells(table, tasks)
        lines.append("| method | " + " | ".join(f"{t} N = {n}: S% / MEL (paper S%)" for t, n in cells) + " |")
        lines.append("|---|" + "---|" * len(cells))
        for algo in methods:
            row = [NAMES[algo]]
            for task, n in cells:
                column = TABLE_CELLS[table].index((task, n))  # the paper's column, whatever the filter
                found = cell_runs(runs, algo, task, n, seeds)
                paper = PAPER_TABLE1 if table == 1 else PAPER_TABLE2
                paper_s = paper.get(algo, [None] * 4)[column]
                paper_s = paper_s[0] if isinstance(paper_s, tuple) else paper_s
                ours = (
                    f"{mean_std([100 * r['success_rate'] for r in found])} / {mel_over_runs(found)}"
                    + (f" [{len(found)} of {len(seeds)} seeds]" if len(found) < len(seeds) else "")
                    + marks(found)
                    if found
                    else "not run"
                )
                row.append(ours + (f" ({paper_s:.1f})" if paper_s is not None else " (–)"))
            lines.append("| " + " | ".join(row) + " |")
        top = [reference(task, n) for task, n in cells]
        lines.append(
            "| reference: scripted team / chase heuristic | "
            + " | ".join(f"{100 * c['success_rate']:.1f} / {c['mel']:.1f}" for c in top)
            + " |"
        )
        lines += cell_table(runs, methods, seeds, cells, RETURN_HEADING, return_and_near_misses)
        lines += cell_table(runs, methods, seeds, cells, MINUTES_HEADING, minutes_a_run)
    counted = table_runs(table, runs, methods, seeds, None if table == 3 else selected_cells(table, tasks))
    lines += [
        "",
        f"Budget `{budget}`; seeds {', '.join(map(str, seeds))}; each run evaluated on held-out games (seeds 10000+),",
        "the evaluation count of the budget (100 for laptop and paper); mean ± sample std (ddof 1) over the n seeds",
        f"that finished (n = {len(seeds)} unless a cell says otherwise); a MEL only where the cell has at least"
        f" {MIN_SUCCESSES_FOR_MEL} successful episodes (else –). The references are scripted policies, not ceilings:"
        " learners beat them on some cells. The paper's MELs (3.7-8.2 steps) are shorter than every learner's and"
        " reference's here on the same success rules, and the paper does not give the rule or start states that"
        " yield them, so they are shown, not compared.",
        *([LEGACY_NOTE] if any(" †" in line for line in lines) else []),
        *([UNEQUAL_NOTE] if any(" ≠" in line for line in lines) else []),
        *(TUNED_NOTE if any(m in TUNED_METHODS for m in methods) else []),
        f"Wall-clock: {sum(r['minutes'] for r in counted):.1f} min of runs in all ({len(counted)} runs, one torch"
        f" thread each), {machines(counted)}.",
        f"Code: {commits(counted)}."
        + (DIRTY_NOTE if any(r.get("provenance", {}).get("dirty") for r in counted) else ""),
        package_versions(counted),
        f"Command: `python -m benchmarks.paper --table {table} --budget {budget} --seeds {' '.join(map(str, seeds))}`.",
        "",
    ]
    return "\n".join(lines)


DIRTY_NOTE = (  # provenance's dirty flag ignores the result files from 1af87fd on
    " With uncommitted changes: the checkout differed from its commit; before 1af87fd the flag also"
    " counted the result JSONs that the grid's workers write into it, so there it need not mean other code."
)

TUNED_NOTE = [
    "(tuned): the method's settings from the best trial of its Optuna study on the cell, every method's study the"
    " same size (trials, agent-steps a trial, pruner, sampler; `python -m benchmarks.tuning`, reports in"
    " `benchmarks/results/tuning/`), re-run at this budget; the other rows keep the shared settings. At 10 trials"
    " each study is a random search (TPE's start-up trials), trial k drawn from seed k (the MADDPG, SAC"
    " and PPO studies: from one stream a process)."
]


def stitched_history(stages: list[dict]) -> list[dict]:
    """A curriculum's evaluations over its stages, each stage's agent-steps counted after the ones before."""
    history, offset = [], 0
    for stage in stages:
        history += [dict(h, timesteps=h["timesteps"] + offset) for h in stage.get("history", [])]
        offset += stage["timesteps"]
    return history


def plot(table: int, methods: list[str], seeds: list[int], budget: str, tasks: list[str] | None, results: Path) -> Any:
    """S% and return against agent-steps over the seeds that finished (mean, range shaded): a panel
    per cell and a curve per method, each method in one colour in every panel, named in one legend,
    the paper's MAHGAC and the scripted reference as horizontal lines; Table 3's one panel has the
    curriculum (both stages, the boundary dotted) and from-scratch. Returns the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks.plots import curve_colours, draw_curve_column, finish_curve_figure, task_title

    runs = finished_runs(budget, results)
    panels: dict[tuple[str, int], dict[str, list[list[dict]]]] = {}
    paper_s: dict[tuple[str, int], float | None] = {}
    curricula: list[dict] = []
    if table == 3:
        curricula, scratch = table3_runs(runs, seeds)
        panels["line", 10] = {
            "curriculum 5 -> 10": [stitched_history(c["curriculum"]["stages"]) for c in curricula],
            "from scratch N = 10": [c["history"] for c in scratch],
        }
        paper_s["line", 10] = PAPER_TABLE3["stage-10"][0]
    else:
        paper = PAPER_TABLE1 if table == 1 else PAPER_TABLE2
        for task, n in selected_cells(table, tasks):
            panels[task, n] = {
                NAMES[algo]: [run["history"] for run in cell_runs(runs, algo, task, n, seeds)] for algo in methods
            }
            figure = paper["hgatsac"][TABLE_CELLS[table].index((task, n))]
            paper_s[task, n] = figure[0] if isinstance(figure, tuple) else figure
    labels = list(dict.fromkeys(label for curves_by_label in panels.values() for label in curves_by_label))
    colours = curve_colours(labels)
    fig, axes = plt.subplots(2, len(panels), figsize=(3.4 * max(len(panels), 1.5), 5.8), squeeze=False)
    for column, ((task, n), curves_by_label) in enumerate(panels.items()):
        scripted = 100 * reference(task, n)["success_rate"]
        draw_curve_column(axes, column, curves_by_label, colours, paper_s[task, n], scripted, task_title(task, n))
        if table == 3 and curricula:  # where the team grows
            for row in (0, 1):
                axes[row, column].axvline(curricula[0]["curriculum"]["stages"][0]["timesteps"] / 1e6, ls=":", c="grey")
    finish_curve_figure(fig, axes, labels)
    fig.savefig(results / f"{table_stem(table, budget)}.png", dpi=110)
    return fig


def glance(methods: list[str], budget: str, results: Path) -> Any:
    """Table 1 at a glance, for the README: a panel per cell, a row per method, each seed's S% a
    dot, the paper's figure for the method a cross, the scripted reference a dotted line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks.plots import REFERENCE_STYLE, task_title

    runs = finished_runs(budget, results)
    seeds = sorted({run["seed"] for run in runs.values()})
    cells = TABLE_CELLS[1]
    fig, axes = plt.subplots(1, len(cells), figsize=(10, 0.34 * len(methods) + 1.4), sharey=True, squeeze=False)
    for column, (ax, (task, n)) in enumerate(zip(axes[0], cells)):
        for row, algo in enumerate(methods):
            values = [100 * r["success_rate"] for r in cell_runs(runs, algo, task, n, seeds)]
            ax.scatter(values, [row] * len(values), s=14, color="C0", alpha=0.8, zorder=3)
            if values:
                ax.plot([np.mean(values)] * 2, [row - 0.3, row + 0.3], color="C0", lw=1.5)
            figure = PAPER_TABLE1.get(algo)
            if figure is not None:
                ax.scatter([figure[column][0]], [row], marker="x", color="black", s=22, zorder=4)
        ax.axvline(100 * reference(task, n)["success_rate"], **REFERENCE_STYLE)
        ax.set_xlim(-4, 104)
        ax.set_title(task_title(task, n), fontsize=8)
        ax.set_xlabel("S% (100 held-out games)", fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    axes[0, 0].set_yticks(range(len(methods)), [NAMES[m] for m in methods], fontsize=8)
    axes[0, 0].invert_yaxis()
    fig.suptitle(
        f"Table 1 ({budget} budget): dots, each seed; bar, their mean; x, the paper's figure;"
        " dotted, the scripted reference",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(results / f"paper_glance{'' if budget == 'laptop' else '_' + budget}.png", dpi=100)
    return fig


def short_name(algo: str) -> str:
    """A method's name inside a table cell's parentheses: "SAC", "MAPPO, BenchMARL", "MADDPG, tuned"."""
    name, _, qualifier = NAMES[algo].partition(" (")
    return f"{name}, {qualifier.rstrip(')')}" if algo in BENCHMARL_METHODS + TUNED_METHODS else name


def steps(timesteps: int) -> str:
    return f"{timesteps / 1e6:g}M" if timesteps >= 1_000_000 else f"{timesteps / 1e3:g}k"


def glance_markdown(budget: str = "laptop", results: Path = RESULTS) -> str:
    """The README's results at a glance, from the run JSONs: per Table 1 cell HGATSAC's S%, the
    best other method's (a maintained library's included), the paper's MAHGAC and the scripted
    reference; the curriculum row from Table 3; then what the committed runs cost. The README
    holds these lines as they are here (a test checks it)."""
    runs = finished_runs(budget, results)
    seeds = sorted({run["seed"] for run in runs.values()} | {0, 1, 2})

    def few(found: list[dict]) -> str:
        return f" [{len(found)} of {len(seeds)} seeds]" if len(found) < len(seeds) else ""

    def s_percent(found: list[dict], label: str = "", tied: list[list[dict]] | None = None) -> str:
        """``found``'s S%, marked † where it or a cell ``tied`` with it predates the provenance record."""
        if not found:
            return "not run"
        mark = " †" if any(legacy(cell) for cell in tied or [found]) else ""
        return f"{mean_std([100 * r['success_rate'] for r in found])}{label}{mark}{few(found)}"

    lines = [
        "| task, N | HGATSAC | best baseline | paper's MAHGAC | scripted reference | agent-steps |",
        "|---|---|---|---|---|---|",
    ]
    for column, (task, n) in enumerate(TABLE_CELLS[1]):
        cells = {algo: cell_runs(runs, algo, task, n, seeds) for algo in table_methods(runs, 1)}
        others = {
            a: np.mean([r["success_rate"] for r in found])
            for a, found in cells.items()
            if found and a not in ("hgatsac", tuned_name("hgatsac"))
        }
        baseline = "not run"
        if others:
            leaders = [algo for algo, value in others.items() if value == max(others.values())]
            leaders.sort(key=lambda algo: -len(cells[algo]))  # the tied cell of the most seeds shows the figure
            named = "all" if len(leaders) == len(others) > 1 else ", ".join(map(short_name, leaders))
            baseline = s_percent(cells[leaders[0]], f" ({named})", [cells[algo] for algo in leaders])
        ours = cells["hgatsac"]
        budget_of_cell = steps(cell_config("hgatsac", task, n, 0, budget)["timesteps"])
        scripted = 100 * reference(task, n)["success_rate"]
        lines.append(
            f"| {task}, {n} | {s_percent(ours)} | {baseline} | {PAPER_TABLE1['hgatsac'][column][0]:.1f}"
            f" | {scripted:.1f} | {budget_of_cell} |"
        )
    curricula, _ = table3_runs(runs, seeds)
    if curricula:
        last = [final_evaluation(c) for c in curricula]
        stage = steps(curriculum_stage_config(0, budget)["timesteps"])  # each stage half the N = 10 budget
        lines.append(
            f"| line, 5 → 10 (curriculum) | {mean_std([100 * r['success_rate'] for r in last])}{legacy(curricula)}"
            f"{few(curricula)}"
            f" | – | {PAPER_TABLE3['stage-10'][0]:.1f} | {100 * reference('line', 10)['success_rate']:.1f}"
            f" | {stage} + {stage} |"
        )
    costs = []
    for table in (1, 2, 3):
        counted = table_runs(table, runs, table_methods(runs, table), seeds)
        costs.append((sum(r["minutes"] for r in counted) / 60, len(counted)))
    (h1, n1), (h2, n2), (h3, n3) = costs
    lines += [
        "",
        f"At the `{budget}` budget the committed runs took {h1:.0f} core-hours for Table 1 ({n1} runs), {h2:.0f} for",
        f"Table 2 ({n2}) and {h3:.0f} for Table 3 ({n3}), one torch thread a run on 2-core CPUs.",
    ]
    return "\n".join(lines) + "\n"


def table_methods(runs: dict[str, dict], table: int = 1) -> list[str]:
    """A table's rows: every method of the grid, then BenchMARL's and (Table 1's only: they are tuned
    on its navigation 3 cell, not across team sizes) the tuned ones, where any of their runs finished."""
    extra = BENCHMARL_METHODS + (TUNED_METHODS if table == 1 else ())
    return list(METHODS) + [m for m in extra if any(name.startswith(f"{m}-") for name in runs)]


def table_stem(table: int, budget: str) -> str:
    return f"paper_table{table}" + ("" if budget == "laptop" else f"_{budget}")


def write_tables(table: int, budget: str, seeds: list[int], results: Path = RESULTS) -> str:
    """Rebuild table ``table`` of ``budget`` from every finished run (``seeds`` and the runs' own),
    with its figure, Table 1's glance and, at the laptop budget, the README's glance; returns the
    table's markdown. ``--methods``, ``--tasks`` and ``--seeds`` pick what runs, not what a table holds."""
    import matplotlib.pyplot as plt

    finished = finished_runs(budget, results)
    seeds = sorted(set(seeds) | {run["seed"] for run in finished.values()})
    methods = table_methods(finished, table)
    text = table_markdown(table, methods, seeds, budget, None, results)
    (results / f"{table_stem(table, budget)}.md").write_text(text)
    plt.close(plot(table, methods, seeds, budget, None, results))
    if table == 1:
        plt.close(glance(methods, budget, results))
    if budget == "laptop":
        heading = "# Results at a glance (laptop budget; the README's table)\n\n"
        command = "\nRebuilt by `python -m benchmarks.paper --table 1 --aggregate-only` from `paper_runs/laptop/`.\n"
        (results / "paper_glance.md").write_text(heading + glance_markdown(budget, results) + command)
    return text
