"""Scripted teams that know every position: the ceiling each task's learner is measured against.

Navigation, line and polygon: agents take their Hungarian-assigned landmarks or formation slots
and steer to them by PD control (``gain`` on the position error, ``damping`` on the velocity).
Pursuit: :func:`sb3_hgat.envs.pursuit.chase`. Every game is stepped through :func:`sb3_hgat.envs.make_env`, so the
S% and MEL they reach validate the tasks' success rules as well as giving the ceiling.

    python -m sb3_hgat.envs.scripted                       # the ceiling of every task at the paper's sizes
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from sb3_hgat.envs.control import steer_to_slots
from sb3_hgat.envs.pursuit import chase
from sb3_hgat.envs.tasks import get_task, make_env
from sb3_hgat.mpe import MPEGraphEnv


def scripted_actions(game: MPEGraphEnv) -> np.ndarray:
    """The scripted team's actions (in the game's action space) for its controlled agents in its
    current state."""
    task = game.metadata["name"]
    n = game.n_agents
    if task == "navigation":
        force = steer_to_slots(game.pos[:n], game.vel[:n], game.pos[n : 2 * n])
    elif task in ("line", "polygon"):
        force = steer_to_slots(game.pos[:n], game.vel[:n], game.slots())
    elif task == "pursuit":
        force = chase(game)
    else:
        raise ValueError(f"no scripted team for task {task!r}")
    return game.from_force(force)


def ceiling(task: str, n_agents: int | None = None, episodes: int = 100, seed: int = 10_000, **kwargs: Any) -> dict:
    """S% and MEL (mean ± std over the successful episodes) of the scripted team, one game per
    episode seeded ``seed + episode``; ``kwargs`` go to :func:`sb3_hgat.envs.make_env`."""
    game = make_env(task, n_agents, **kwargs)
    controlled = get_task(task).is_controlled()
    names = [name for name in game.possible_agents if controlled(name)]
    lengths, successes = [], []
    for episode in range(episodes):
        observations, _ = game.reset(seed=seed + episode)
        steps, won = 0, False
        while game.agents:
            actions = dict(zip(names, scripted_actions(game)))
            others = {name: observations[name] for name in game.possible_agents if name not in actions}
            if others:
                actions.update(game.default_opponent(game, others))
            observations, _, terminations, _, _ = game.step(actions)
            steps += 1
            won = any(terminations.values())
        lengths.append(steps)
        successes.append(won)
    won_lengths = np.array(lengths)[np.array(successes)]
    return {
        "task": task,
        "n_agents": game.n_agents,
        "episodes": episodes,
        "success_rate": float(np.mean(successes)),
        "mel": float(won_lengths.mean()) if won_lengths.size else float("nan"),
        "mel_std": float(won_lengths.std()) if won_lengths.size else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100, help="episodes per task")
    parser.add_argument("--seed", type=int, default=10_000, help="seed of the first episode")
    args = parser.parse_args()
    print("| task | N | S% | MEL |\n|---|---|---|---|")
    for task, n_agents in (
        ("navigation", 3),
        ("navigation", 7),
        ("line", 5),
        ("line", 10),
        ("polygon", 4),
        ("pursuit", 3),
        ("pursuit", 4),
    ):
        result = ceiling(task, n_agents, args.episodes, args.seed)
        mel = f"{result['mel']:.2f} ± {result['mel_std']:.2f}"
        print(f"| {task} | {n_agents} | {100 * result['success_rate']:.1f} | {mel} |", flush=True)


if __name__ == "__main__":
    main()
