"""A picture of what a trained team attends to: inter-agent weights as edges, inter-group as bars."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch


def attention_weights(model: Any, env: Any) -> tuple[np.ndarray, dict, dict, np.ndarray | None]:
    """For the controlled agents of one game in its current state: their entity indices, their
    inter-agent weights per group (A, K, averaged over heads), the slot -> entity map, and beta."""
    builder = next(b for b in env._builders if b.observers[0] == 0)  # the controlled team's
    pos = env.pos
    obs = torch.as_tensor(builder.observe(pos, env.vel))
    hgat = model.actor.features_extractor.hgat
    with torch.no_grad():
        hgat(obs)
    alpha = {name: a.mean(1).numpy() for name, a in hgat.alpha.items()}  # (A, K)
    beta = None if hgat.beta is None else hgat.beta.numpy()
    return builder.observers, alpha, builder.entity_indices(pos), beta


def draw_attention(model: Any, env: Any, out: Path) -> None:
    """Write a PNG: each agent's edges to the entities it attends to (width and opacity = alpha),
    and a bar chart of each agent's inter-group weights beta."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    observers, alpha, slots, beta = attention_weights(model, env)
    pos = env.pos
    groups = list(alpha)
    colours = plt.get_cmap("tab10")
    fig, (ax, bars) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [1.3, 1]})
    for g, name in enumerate(groups):
        for a, agent in enumerate(observers):
            for k, entity in enumerate(slots[name][a]):
                if entity < 0:
                    continue
                weight = float(alpha[name][a, k])
                ax.plot(
                    *zip(pos[agent], pos[entity]), color=colours(g), lw=0.5 + 4 * weight, alpha=0.15 + 0.85 * weight
                )
    for g, (name, members) in enumerate(env.groups.items()):
        members = list(members)
        ax.scatter(pos[members, 0], pos[members, 1], s=120, color=colours(g), edgecolor="k", label=name, zorder=3)
    for a, agent in enumerate(observers):
        ax.annotate(str(a), pos[agent], ha="center", va="center", fontsize=8, color="w", zorder=4)
    ax.set_aspect("equal")
    ax.set_title(f"inter-agent attention (alpha), step {env.steps}")
    ax.legend(loc="upper right", fontsize=8)
    if beta is not None:
        width = 0.8 / len(groups)
        for g, name in enumerate(groups):
            bars.bar(np.arange(len(observers)) + g * width, beta[:, g], width, color=colours(g), label=name)
        bars.set_xticks(np.arange(len(observers)) + 0.4 - width / 2, [str(a) for a in range(len(observers))])
        bars.set_ylim(0, 1)
        bars.legend(fontsize=8)
    bars.set_xlabel("agent")
    bars.set_title("inter-group attention (beta)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
