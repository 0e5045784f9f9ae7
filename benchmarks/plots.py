"""The pieces every results figure draws the same way: learning curves over seeds with their
spread shaded, and the paper's figure and the scripted reference as horizontal markers."""

from __future__ import annotations

from typing import Any

import numpy as np

TASK_TITLES = {
    "navigation": "Cooperative navigation",
    "line": "Line formation",
    "polygon": "Regular polygon formation",
    "pursuit": "Confronting pursuit",
}
PAPER_STYLE = {"ls": "--", "c": "black", "lw": 1}
REFERENCE_STYLE = {"ls": ":", "c": "grey", "lw": 1.2}


def task_title(task: str, n_agents: int) -> str:
    return f"{TASK_TITLES.get(task, task)}, {n_agents} agents"


def draw_seeds(
    ax: Any, histories: list[list[dict]], key: str, scale: float, colour: str, label: str
) -> np.ndarray | None:
    """The mean over seeds of ``key`` against agent-steps (M), with the seeds' range shaded; the
    curves are cut to the shortest seed's evaluations. Returns the mean (None where no seed has any)."""
    histories = [h for h in histories if h]
    if not histories:
        return None
    length = min(len(h) for h in histories)
    steps = np.array([point["timesteps"] / 1e6 for point in histories[0][:length]])
    values = np.array([[scale * point[key] for point in h[:length]] for h in histories])
    ax.plot(steps, values.mean(0), color=colour, label=label, lw=1.4)
    if len(histories) > 1:
        ax.fill_between(steps, values.min(0), values.max(0), color=colour, alpha=0.18, lw=0)
    return values.mean(0)


def robust_ylim(ax: Any, curves: list[np.ndarray | None]) -> None:
    """Y limits that keep the curves' last 95 % in view: one method's first evaluations far below
    the rest (MADDPG's returns at 15 agents) would flatten every other curve."""
    drawn = [c for c in curves if c is not None and c.size]
    if drawn:  # a panel with no finished run yet keeps matplotlib's limits
        values = np.concatenate(drawn)
        low, high = np.percentile(values, 5), values.max()
        margin = 0.1 * (high - low) or 1.0
        ax.set_ylim(low - margin, high + margin)


def draw_references(ax: Any, paper: float | None, reference: float | None) -> None:
    """The paper's figure (dashed) and the scripted reference (dotted) as horizontal lines."""
    if paper is not None:
        ax.axhline(paper, **PAPER_STYLE, label="paper's MAHGAC")
    if reference is not None:
        ax.axhline(reference, **REFERENCE_STYLE, label="scripted reference")


def curve_colours(labels: list[str]) -> dict[str, Any]:
    """A colour per curve label: matplotlib's ten for up to ten, else tab20's dark shades first."""
    if len(labels) <= 10:
        return {label: f"C{i}" for i, label in enumerate(labels)}
    import matplotlib.pyplot as plt

    return {label: plt.cm.tab20((2 * i) % 20 + (2 * i) // 20 % 2) for i, label in enumerate(labels)}


def draw_curve_column(
    axes: Any,
    column: int,
    curves_by_label: dict[str, list[list[dict]]],
    colours: dict[str, Any],
    paper: float | None,
    reference: float | None,
    title: str,
) -> None:
    """One column of a learning-curve figure: S% (top row) and return (bottom row) against
    agent-steps, a curve per label over its seeds, with the paper's figure and the reference."""
    returns = []
    for label, curves in curves_by_label.items():
        draw_seeds(axes[0, column], curves, "success_rate", 100, colours[label], label)
        returns.append(draw_seeds(axes[1, column], curves, "mean_return", 1, colours[label], label))
    robust_ylim(axes[1, column], returns)
    draw_references(axes[0, column], paper, reference)
    axes[0, column].set_ylim(-2, 102)
    axes[0, column].set_title(title, fontsize=9)
    axes[1, column].set_xlabel("agent-steps (M)")


def finish_curve_figure(fig: Any, axes: Any, labels: list[str]) -> None:
    """The rows' axis labels and one legend for every panel below them: the curves in ``labels``'
    order, then the markers."""
    axes[0, 0].set_ylabel("S% (mean over seeds, range shaded)")
    axes[1, 0].set_ylabel("mean return")
    drawn = {
        line.get_label(): line for ax in axes[0] for line in ax.get_lines() if not line.get_label().startswith("_")
    }
    fig.tight_layout()
    if drawn:
        order = [label for label in labels if label in drawn] + [k for k in drawn if k not in labels]
        fig.legend([drawn[label] for label in order], order, loc="lower center", ncol=min(len(order), 5), fontsize=7)
        fig.subplots_adjust(bottom=0.13 + 0.035 * ((len(order) - 1) // 5))
