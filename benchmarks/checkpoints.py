"""Choose a run's model among its last checkpoints on validation games, then test it.

The learned policies swing between evaluations (a seed at 100 % may be at 50 % 50 000 agent-steps
later), so the final model alone is a draw. As SB3's ``EvalCallback(best_model_save_path=...)``
does, pick the checkpoint that scores best, but on *validation* games (seeds 20000+), never on
the held-out test games (seeds 10000+) that the reported S% comes from.

    python -m benchmarks.checkpoints runs/main_job_line5/seed0 [--last 5] [--episodes 50]

Writes ``selection.json`` and ``best_model.zip`` in the run folder, as ``sb3-hgat train`` now does
at the end of a run (:func:`sb3_hgat.experiment.choose_checkpoint`); for runs made before that.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_hgat.experiment import choose_checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--last", type=int, default=5, help="checkpoints considered, the latest ones")
    parser.add_argument("--episodes", type=int, default=50, help="validation episodes per checkpoint")
    args = parser.parse_args()
    for folder in args.folders:
        chosen = choose_checkpoint(folder, args.last, args.episodes)
        print(f"{folder}: {chosen['checkpoint']}  test S% {100 * chosen['success_rate']:.0f}", flush=True)


if __name__ == "__main__":
    main()
