"""One Table 1 cell at both budgets, ``laptop`` and ``paper``: the S% each method reaches, the
agent-steps at which it first passes 80 %, and its learning curves side by side.

    python -m benchmarks.paper --table 1 --budget paper --tasks navigation3 --seeds 0   # the runs: hours each on a CPU
    python -m benchmarks.budgets [--cell navigation3]                                  # table and PNG from them

Which learns fastest (``laptop``: each task's recipe budget) is not the paper's question, which
learns best (``paper``: MAAC's 50 000 episodes of 25 steps, batches of 1024 agent rows). The
runs are ``benchmarks.paper``'s cells (the same settings, evaluation and JSONs), so every method of
the table, BenchMARL's and the tuned rows included, appears where it has runs at either budget.
Output: ``budgets_<cell>.md`` and ``budgets_<cell>.png`` in ``benchmarks/results/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, NamedTuple

from benchmarks.paper import (
    NAMES,
    PAPER_TABLE1,
    RESULTS,
    TABLE_CELLS,
    cell_config,
    finished_runs,
    reference,
)
from benchmarks.paper_tables import cell_runs, legacy, steps, table_methods
from benchmarks.stats import mean_std

BUDGETS = ("laptop", "paper")
THRESHOLD = 0.8  # "solved": the first evaluation at or above 80 % S%


def first_past(history: list[dict], threshold: float = THRESHOLD) -> int | None:
    """The agent-steps of the first evaluation whose success rate reaches ``threshold`` (None: never)."""
    return next((point["timesteps"] for point in history if point["success_rate"] >= threshold), None)


def parse_cell(name: str) -> tuple[str, int]:
    cells = {f"{task}{n}": (task, n) for task, n in TABLE_CELLS[1]}
    if name not in cells:
        raise ValueError(f"no Table 1 cell {name!r}: one of {', '.join(cells)}")
    return cells[name]


class BudgetRuns(NamedTuple):
    """Both budgets' finished runs, read once for the page and its figure."""

    runs: dict[str, dict[str, dict]]
    seeds: list[int]
    methods: list[str]


def budget_runs(results: Path = RESULTS) -> BudgetRuns:
    runs = {budget: finished_runs(budget, results) for budget in BUDGETS}
    seeds = sorted({run["seed"] for found in runs.values() for run in found.values()} | {0})
    methods = list(dict.fromkeys(m for budget in BUDGETS for m in table_methods(runs[budget])))
    return BudgetRuns(runs, seeds, methods)


def budgets_markdown(task: str, n: int, found_runs: BudgetRuns) -> str:
    runs, seeds, methods = found_runs
    column = TABLE_CELLS[1].index((task, n))
    agent_steps = {budget: steps(cell_config("hgatsac", task, n, 0, budget)["timesteps"]) for budget in BUDGETS}
    header = " | ".join(f"{b} ({agent_steps[b]}): S% / first ≥ {THRESHOLD:.0%} per seed" for b in BUDGETS)
    lines = [
        f"# {task.capitalize()} N = {n} at both budgets",
        "",
        f"| method | {header} | paper's S% |",
        "|---|" + "---|" * (len(BUDGETS) + 1),
    ]
    for algo in methods:
        row = [NAMES[algo]]
        for budget in BUDGETS:
            found = cell_runs(runs[budget], algo, task, n, seeds)
            if not found:
                row.append("not run")
                continue
            passed = [first_past(r["history"]) for r in found]
            firsts = " / ".join("never" if p is None else f"{p / 1e6:.3g}M" for p in passed)
            s_percent = mean_std([100 * r["success_rate"] for r in found])
            row.append(f"{s_percent} / {firsts} (n = {len(found)})" + legacy(found))
        paper = PAPER_TABLE1.get(algo)
        row.append(f"{paper[column][0]:.1f}" if paper else "–")
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        f"S%: the final evaluation on 100 held-out games, mean ± sample std over the n seeds; first ≥ {THRESHOLD:.0%}:",
        "the agent-steps of each seed's first evaluation at or above it during training (the evaluations of",
        "the budget's schedule), \"never\" where none was. † the cell's runs predate the record of commit",
        f"and settings. Runs: `python -m benchmarks.paper --table 1 --budget <budget> --tasks {task}{n}`;",
        f"this page: `python -m benchmarks.budgets --cell {task}{n}`.",
        "",
    ]
    return "\n".join(lines)


def budgets_plot(task: str, n: int, found_runs: BudgetRuns, results: Path = RESULTS) -> Any:
    """S% and return against agent-steps, a column per budget, a colour per method in both."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks.plots import curve_colours, draw_curve_column, finish_curve_figure, task_title

    runs, seeds, methods = found_runs
    labels = [NAMES[algo] for algo in methods]
    colours = curve_colours(labels)
    fig, axes = plt.subplots(2, len(BUDGETS), figsize=(10, 6.4), squeeze=False)
    scripted = 100 * reference(task, n)["success_rate"]
    paper = PAPER_TABLE1["hgatsac"][TABLE_CELLS[1].index((task, n))][0]
    for column, budget in enumerate(BUDGETS):
        curves = {NAMES[a]: [r["history"] for r in cell_runs(runs[budget], a, task, n, seeds)] for a in methods}
        title = f"{task_title(task, n)}: {budget} budget"
        draw_curve_column(axes, column, curves, colours, paper, scripted, title)
        axes[0, column].axhline(100 * THRESHOLD, color="grey", lw=0.6, alpha=0.5)
    finish_curve_figure(fig, axes, labels)
    fig.savefig(results / f"budgets_{task}{n}.png", dpi=100)
    return fig


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cell", default="navigation3", help="a Table 1 cell, as the runs name it")
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    try:
        task, n = parse_cell(args.cell)
    except ValueError as error:
        parser.error(str(error))
    found_runs = budget_runs(args.results)
    text = budgets_markdown(task, n, found_runs)
    (args.results / f"budgets_{task}{n}.md").write_text(text)
    import matplotlib.pyplot as plt

    plt.close(budgets_plot(task, n, found_runs, args.results))
    print(text)


if __name__ == "__main__":
    main()
