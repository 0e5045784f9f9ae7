"""The README's quick start, and HGATSAC on its bare defaults, over seeds: what a user gets.

    python -m benchmarks.quick_start [--snippet defaults recipe] [--seeds 0 1 2]
    # -> benchmarks/results/quick_start.json

``recipe``: the quick start's snippet, ``sb3-hgat train``'s settings written out (the main job's:
force action, success bonus, 64-dim HGAT, batches of 256, an update every second step, 450 000
agent-steps). ``defaults``: ``HGATSAC("MlpPolicy", env).learn(200_000)`` on
``make_vec_env("navigation", 3)``, HGATSAC's own defaults (the paper's sizes: 128-dim HGAT, 4
heads, batches of 1024 agent rows, an update every step) and MPE2's action and reward (the
README's quick start before December 2026). Each seed's snippet is timed whole, on one torch thread,
and its final model evaluated on 100 held-out games (seeds 10000+, as ``sb3-hgat train`` does). A
seed the results already hold is not run again.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.attempts import cpu_model
from benchmarks.stats import mean_std

RESULTS = Path(__file__).parent / "results" / "quick_start.json"
RECIPE_ENV = {"action": "force", "success_bonus": 10.0}
RECIPE_POLICY = {"net_arch": [64, 64], "features_extractor_kwargs": {"embed_dim": 64, "n_heads": 2}}


def defaults_model(seed: int, **env_kwargs: Any) -> Any:
    """HGATSAC on its own defaults, before ``learn``."""
    from sb3_hgat import HGATSAC
    from sb3_hgat.envs import make_vec_env

    env = make_vec_env("navigation", n_agents=3, n_envs=8, seed=seed, **env_kwargs)
    return HGATSAC("MlpPolicy", env, seed=seed)


def recipe_model(seed: int, **env_kwargs: Any) -> Any:
    """The quick start's snippet, before ``learn``: ``sb3-hgat train``'s settings written out."""
    from sb3_hgat import HGATSAC
    from sb3_hgat.envs import make_vec_env

    env = make_vec_env("navigation", n_agents=3, n_envs=8, seed=seed, **env_kwargs)
    return HGATSAC("MlpPolicy", env, batch_size=256, train_freq=2, policy_kwargs=RECIPE_POLICY, seed=seed)


# snippet -> (its model, its env's settings, its budget in agent-steps)
SNIPPETS: dict[str, tuple[Callable[..., Any], dict[str, Any], int]] = {
    "defaults": (defaults_model, {}, 200_000),
    "recipe": (recipe_model, RECIPE_ENV, 450_000),
}


def run_seed(snippet: str, seed: int, timesteps: int | None = None, episodes: int = 100) -> dict[str, Any]:
    """One seed of ``snippet``: built, trained and timed, then evaluated on held-out games."""
    import torch

    from sb3_hgat.evaluation import evaluate
    from sb3_hgat.experiment import make_eval_envs

    torch.set_num_threads(1)
    build, env_kwargs, budget = SNIPPETS[snippet]
    start = time.perf_counter()
    model = build(seed, **env_kwargs).learn(timesteps or budget)
    minutes = (time.perf_counter() - start) / 60
    games = make_eval_envs({"task": "navigation", "n_agents": 3, "env_kwargs": env_kwargs}, episodes)
    result = evaluate(model, games, episodes)
    run = {"seed": seed, "timesteps": timesteps or budget, "minutes": round(minutes, 2), "cpu": cpu_model()}
    return {**run, **result.as_dict()}


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "seeds": [run["seed"] for run in runs],
        "success_rate_percent": mean_std([run["success_rate"] for run in runs], 100),
        "mel": mean_std([run["mel"] for run in runs], digits=2),
        "minutes": mean_std([run["minutes"] for run in runs]),
        "runs": runs,
    }


def read_results(out: Path) -> dict[str, Any]:
    return json.loads(out.read_text()) if out.is_file() else {}


def runs_by_seed(results: dict[str, Any], snippet: str) -> dict[int, dict[str, Any]]:
    return {run["seed"]: run for run in results.get(snippet, {}).get("runs", [])}


def held(out: Path, snippet: str) -> dict[int, dict[str, Any]]:
    """The runs of ``snippet`` that ``out`` holds, by seed."""
    return runs_by_seed(read_results(out), snippet)


def record(out: Path, snippet: str, run: dict[str, Any]) -> None:
    """Add ``run`` to ``out``, re-read first: several commands may run seeds side by side."""
    results = read_results(out)
    runs = runs_by_seed(results, snippet) | {run["seed"]: run}
    results[snippet] = summary([runs[seed] for seed in sorted(runs)])
    out.write_text(json.dumps(results, indent=2) + "\n")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--snippet", nargs="+", choices=list(SNIPPETS), default=list(SNIPPETS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=RESULTS, help="results JSON (the seeds it holds are kept)")
    args = parser.parse_args(argv)
    for snippet in args.snippet:
        for seed in args.seeds:
            if seed not in held(args.out, snippet):
                run = run_seed(snippet, seed)
                record(args.out, snippet, run)
                print(f"{snippet} seed {seed}: S% {100 * run['success_rate']:.0f} in {run['minutes']} min", flush=True)


if __name__ == "__main__":
    main()
