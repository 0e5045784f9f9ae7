"""Choose a run's model among its last checkpoints on validation games, then test it.

The learned policies swing between evaluations (a seed at 100 % may be at 50 % 50 000 agent-steps
later), so the final model alone is a draw. As SB3's ``EvalCallback(best_model_save_path=...)``
does, pick the checkpoint that scores best, but on *validation* games (seeds 20000+), never on
the held-out test games (seeds 10000+) that the reported S% comes from.

    python -m benchmarks.checkpoints runs/main_job_line5/seed0 [--last 5] [--episodes 50]

Writes ``selection.json`` in the run folder (read back, not recomputed, by later calls).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def select(folder: Path, last: int = 5, episodes: int = 50, test_episodes: int = 100) -> dict:
    """The best of the run's ``last`` checkpoints on ``episodes`` validation games, and its
    metrics on ``test_episodes`` held-out games."""
    cached = folder / "selection.json"
    if cached.is_file():
        return json.loads(cached.read_text())
    from sb3_hgat.evaluation import evaluate
    from sb3_hgat.experiment import EVAL_SEED, VALIDATION_SEED, latest_checkpoint, load_for_task, make_eval_envs

    latest_checkpoint(folder)  # a clear error without checkpoints
    found = sorted((int(p.stem.split("_")[1]), p) for p in (folder / "checkpoints").glob("model_*_steps.zip"))
    scores = []
    for steps, path in found[-last:]:
        model, _ = load_for_task(str(path), None, None, lambda config: make_eval_envs(config, episodes))
        env = model.get_env()
        env.seed(VALIDATION_SEED)
        result = evaluate(model, env, episodes)
        scores.append((result.success_rate, result.mean_return, steps, path))
    _, _, steps, path = max(scores)
    model, _ = load_for_task(str(path), None, None, lambda config: make_eval_envs(config, test_episodes))
    env = model.get_env()
    env.seed(EVAL_SEED)
    test = evaluate(model, env, test_episodes)
    selection = {
        "checkpoint": path.name,
        "timesteps": steps,
        "validation": [{"timesteps": t, "success_rate": s, "mean_return": r} for s, r, t, _ in scores],
        "validation_seed": VALIDATION_SEED,
        "test_seed": EVAL_SEED,
        **test.as_dict(),
    }
    cached.write_text(json.dumps(selection, indent=2))
    return selection


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--last", type=int, default=5, help="checkpoints considered, the latest ones")
    parser.add_argument("--episodes", type=int, default=50, help="validation episodes per checkpoint")
    args = parser.parse_args()
    for folder in args.folders:
        chosen = select(folder, args.last, args.episodes)
        print(f"{folder}: {chosen['checkpoint']}  test S% {100 * chosen['success_rate']:.0f}", flush=True)


if __name__ == "__main__":
    main()
