"""Learning comparison: HGATSAC vs SB3's SAC("MlpPolicy") with parameter sharing, same VecEnv,
same budget, same seeds, evaluated on the same held-out games by S%, MEL and return.

    python -m benchmarks.learning [--timesteps 200000] [--seeds 0 1 2] [--tasks navigation:3 line:5]
    python -m benchmarks.learning --aggregate-only        # rebuild the table from finished runs

Each finished run is kept in ``benchmarks/results/learning_runs/`` (so a long comparison can be
resumed); the table goes to ``benchmarks/results/learning.md`` and the curves to ``learning.png``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from sb3_hgat.experiment import EVAL_SEED

RESULTS = Path(__file__).parent / "results"
RUNS = RESULTS / "learning_runs"


def run(algo: str, task: str, n_agents: int, seed: int, timesteps: int, eval_freq: int, episodes: int) -> dict:
    import torch
    from stable_baselines3 import SAC

    from envs import make_vec_env
    from sb3_hgat.evaluation import TeamEvalCallback, evaluate
    from sb3_hgat.experiment import DEFAULTS, algorithm_kwargs
    from sb3_hgat.hgat_sac import HGATSAC

    torch.set_num_threads(1)
    env = make_vec_env(task, n_agents, n_envs=8, seed=seed)
    kwargs = algorithm_kwargs(DEFAULTS)
    if algo == "HGATSAC":
        model = HGATSAC("MlpPolicy", env, seed=seed, **kwargs)
    else:  # SB3's SAC on the same VecEnv: one MLP policy shared by every agent slot
        kwargs.pop("policy_kwargs")
        model = SAC("MlpPolicy", env, seed=seed, **kwargs)
    curve_env = make_vec_env(task, n_agents, n_envs=20, seed=EVAL_SEED)
    callback = TeamEvalCallback(curve_env, eval_freq, n_eval_episodes=20)
    start = time.perf_counter()
    model.learn(timesteps, callback=callback)
    seconds = time.perf_counter() - start
    final = evaluate(model, make_vec_env(task, n_agents, n_envs=50, seed=EVAL_SEED), episodes)
    return {
        "algo": algo,
        "task": task,
        "n_agents": n_agents,
        "seed": seed,
        "timesteps": timesteps,
        "seconds": seconds,
        "final": final.as_dict(),
        "curve": [(t, r.mean_return, r.success_rate) for t, r in callback.history],
    }


def mean_std(values: list[float]) -> str:
    values = [v for v in values if not np.isnan(v)]
    return f"{np.mean(values):.2f} ± {np.std(values):.2f}" if values else "n/a"


def aggregate() -> None:
    runs = [json.loads(p.read_text()) for p in sorted(RUNS.glob("*.json"))]
    if not runs:
        raise SystemExit("no finished runs in benchmarks/results/learning_runs/")
    keys = sorted({(r["task"], r["n_agents"], r["algo"]) for r in runs})
    lines = [
        "| task | N | algorithm | seeds | agent-steps | S% | MEL | return | wall-clock per run (min) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for task, n, algo in keys:
        group = [r for r in runs if (r["task"], r["n_agents"], r["algo"]) == (task, n, algo)]
        finals = [r["final"] for r in group]
        lines.append(
            f"| {task} | {n} | {algo} | {', '.join(str(r['seed']) for r in group)} | {group[0]['timesteps']:,} "
            f"| {mean_std([100 * f['success_rate'] for f in finals])} | {mean_std([f['mel'] for f in finals])} "
            f"| {mean_std([f['mean_return'] for f in finals])} | {np.mean([r['seconds'] for r in group]) / 60:.1f} |"
        )
    episodes = runs[0]["final"]["n_episodes"]
    text = f"""# Learning: HGATSAC vs SB3 SAC with parameter sharing

Command: `python -m benchmarks.learning` (one torch thread per run, 2-core machine, runs one after
another). Both algorithms train on the same `envs.make_vec_env(task, N, n_envs=8, seed=seed)`, with
the same budget, seeds and SAC hyper-parameters (those of `sb3-hgat train`: lr 1e-3, batch 256 agent
rows, gamma 0.95, one gradient step per VecEnv step); HGATSAC uses its default 64-dim HGAT actor and
central attention critic, SAC its default [256, 256] MLPs on the same flat observations.
Each number is the mean ± std over seeds of a final evaluation on {episodes} held-out episodes
(games seeded from {EVAL_SEED}); S% = successful episodes / all, MEL = mean length of successful
episodes, return = team mean reward summed over the episode. Curves: 20-episode evaluations.

{chr(10).join(lines)}

![learning curves](learning.png)
"""
    (RESULTS / "learning.md").write_text(text)
    plot(runs, keys)
    print(text)


def plot(runs: list[dict], keys: list[tuple]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({(t, n) for t, n, _ in keys})
    fig, axes = plt.subplots(2, len(tasks), figsize=(5.5 * len(tasks), 7), squeeze=False)
    for col, (task, n) in enumerate(tasks):
        for algo in sorted({a for t, m, a in keys if (t, m) == (task, n)}):
            group = [r for r in runs if (r["task"], r["n_agents"], r["algo"]) == (task, n, algo)]
            curves = [np.array(r["curve"]) for r in group if r["curve"]]
            if not curves:
                continue
            length = min(len(c) for c in curves)
            stacked = np.stack([c[:length] for c in curves])
            steps = stacked[0, :, 0]
            for row, index in ((0, 1), (1, 2)):
                mean, std = stacked[:, :, index].mean(0), stacked[:, :, index].std(0)
                scale = 100 if index == 2 else 1
                axes[row, col].plot(steps, scale * mean, label=algo)
                axes[row, col].fill_between(steps, scale * (mean - std), scale * (mean + std), alpha=0.2)
        axes[0, col].set_title(f"{task}, N = {n}")
        axes[0, col].set_ylabel("evaluation return")
        axes[1, col].set_ylabel("S%")
        axes[1, col].set_xlabel("agent-steps")
        axes[0, col].legend()
    fig.tight_layout()
    fig.savefig(RESULTS / "learning.png", dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=int, default=200_000, help="budget per run, agent-steps")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--tasks", nargs="+", default=["navigation:3", "line:5"], help="TASK:N ...")
    parser.add_argument("--algos", nargs="+", default=["HGATSAC", "SAC"])
    parser.add_argument("--eval-freq", type=int, default=25_000, help="agent-steps between curve points")
    parser.add_argument("--episodes", type=int, default=100, help="final evaluation episodes")
    parser.add_argument("--aggregate-only", action="store_true")
    args = parser.parse_args()
    RUNS.mkdir(parents=True, exist_ok=True)
    if not args.aggregate_only:
        for spec in args.tasks:
            task, n = spec.split(":")
            for seed in args.seeds:
                for algo in args.algos:
                    path = RUNS / f"{task}{n}-{algo}-seed{seed}-{args.timesteps}.json"
                    if path.exists():
                        continue
                    result = run(algo, task, int(n), seed, args.timesteps, args.eval_freq, args.episodes)
                    path.write_text(json.dumps(result, indent=1))
                    print(
                        f"{path.name}: S% {100 * result['final']['success_rate']:.1f}, "
                        f"return {result['final']['mean_return']:.2f}, {result['seconds'] / 60:.1f} min",
                        flush=True,
                    )
    aggregate()


if __name__ == "__main__":
    main()
