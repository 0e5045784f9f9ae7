"""The main job over seeds: ``sb3-hgat train --seed S`` (defaults otherwise), one run at a time.

    python -m benchmarks.main_job [--seeds 0 1 2] [--hyperparams FILE] [--name main_job_navigation3]
    python -m benchmarks.main_job --aggregate-only      # rebuild the summary from finished runs

Each run is the whole command, timed by the wall-clock, and writes its folder under
``runs/<name>/seed<S>/`` (a finished seed is not run again). The summary, with every seed's
``evaluation.json`` and the mean ± std of S%, MEL and minutes, goes to
``benchmarks/results/<name>.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).parent / "results"


def run_seed(seed: int, out: Path, hyperparams: str | None) -> None:
    command = [sys.executable, "-m", "sb3_hgat", "train", "--seed", str(seed), "--out", str(out), "--no-progress-bar"]
    if hyperparams:
        command += ["--hyperparams", hyperparams]
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    (out / "wall_clock.json").write_text(json.dumps({"command_seconds": round(time.perf_counter() - start, 1)}))


def summarise(name: str, runs: Path, seeds: list[int], hyperparams: str | None) -> dict:
    per_seed = []
    for seed in seeds:
        folder = runs / f"seed{seed}"
        evaluation = json.loads((folder / "evaluation.json").read_text())
        wall = json.loads((folder / "wall_clock.json").read_text())["command_seconds"]
        per_seed.append({"seed": seed, "command_minutes": round(wall / 60, 2), **evaluation})

    def stat(key: str, scale: float = 1.0) -> str:
        values = scale * np.array([run[key] for run in per_seed], dtype=float)
        return f"{values.mean():.2f} ± {values.std():.2f}"

    command = "sb3-hgat train --seed S" + (f" --hyperparams {hyperparams}" if hyperparams else "")
    return {
        "command": command,
        "seeds": seeds,
        "success_rate_percent": stat("success_rate", 100),
        "mel": stat("mel"),
        "mean_return": stat("mean_return"),
        "command_minutes": stat("command_minutes"),
        "runs": per_seed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--hyperparams", help="YAML file of settings, as for sb3-hgat train")
    parser.add_argument("--name", default="main_job_navigation3", help="name of the summary and the runs folder")
    parser.add_argument("--aggregate-only", action="store_true", help="only rebuild the summary")
    args = parser.parse_args()
    runs = Path("runs") / args.name
    if not args.aggregate_only:
        for seed in args.seeds:
            out = runs / f"seed{seed}"
            if not (out / "wall_clock.json").is_file():
                print(f"seed {seed} ...", flush=True)
                run_seed(seed, out, args.hyperparams)
    summary = summarise(args.name, runs, args.seeds, args.hyperparams)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{args.name}.json").write_text(json.dumps(summary, indent=2))
    print({key: value for key, value in summary.items() if key != "runs"})


if __name__ == "__main__":
    main()
