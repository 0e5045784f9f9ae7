"""A task's default recipe over seeds: ``sb3-hgat train --task T --seed S``, each run the whole command.

    python -m benchmarks.main_job [--task navigation] [--seeds 0 1 2] [--workers 1]
                                  [--hyperparams FILE] [--name main_job_navigation3]
    python -m benchmarks.main_job --name NAME --aggregate-only  # rebuild the summary from the runs

Each run writes its folder under ``runs/<name>/seed<S>/`` with its wall-clock; a finished seed is
not run again, a seed killed mid-way goes on from its last checkpoint (``--save-replay-buffer``
keeps the buffer for it), and runs of one name may be started by several commands (two at a time
on two cores, one torch thread each). The summary, over every finished seed of
that name, with each seed's ``evaluation.json`` and the mean ± std of S%, MEL, return and
minutes, goes to ``benchmarks/results/<name>.json``. Seeds that summary already holds and that
did not run here (run folders stay on the machine that ran them) are kept in it and not run again;
a seed is added to a summary only with the settings its seeds ran with.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import yaml

from benchmarks.attempts import attempt_cpus, kept_seconds, record_attempt, written_wall_clock
from benchmarks.stats import mean_std

RESULTS = Path(__file__).parent / "results"


def train_command(task: str | None, seed: int, hyperparams: str | None) -> list[str]:
    command = ["sb3-hgat", "train"] + (["--task", task] if task else []) + ["--seed", str(seed)]
    return command + (["--hyperparams", hyperparams] if hyperparams else [])


def run_seed(task: str | None, seed: int, out: Path, hyperparams: str | None, keep_buffer: bool) -> None:
    """One seed's whole command; a seed killed mid-way (a session's end) goes on from its last
    checkpoint (``sb3-hgat train --resume``), with its replay buffer if ``keep_buffer``."""
    from sb3_hgat.experiment import has_checkpoints, has_finished

    if has_finished(out):  # killed after its evaluation, before its wall-clock was written
        command = None
    elif has_checkpoints(out):
        command = [sys.executable, "-m", "sb3_hgat", "train", "--resume", str(out)]
    else:
        command = [sys.executable, "-m", "sb3_hgat", *train_command(task, seed, hyperparams)[1:], "--out", str(out)]
        command += ["--save-replay-buffer"] if keep_buffer else []
    if command is not None:
        record_attempt(out)
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        subprocess.run([*command, "--no-progress-bar"], check=True, stdout=subprocess.DEVNULL, env=env)
    wall_clock = {"command_seconds": round(kept_seconds(out), 1), "cpus": attempt_cpus(out)}
    (out / "wall_clock.json").write_text(json.dumps(wall_clock))


def finished_seeds(runs: Path) -> list[int]:
    return sorted(int(p.parent.name.removeprefix("seed")) for p in runs.glob("seed*/wall_clock.json"))


def seed_record(folder: Path, seed: int) -> dict:
    """A finished seed's entry in its summary: its evaluation, minutes, CPUs and settings."""
    evaluation = json.loads((folder / "evaluation.json").read_text())
    if "chosen_checkpoint" not in evaluation and (folder / "selection.json").is_file():  # benchmarks.checkpoints'
        evaluation["chosen_checkpoint"] = json.loads((folder / "selection.json").read_text())
    # what the seed trained with, from its own settings: the command line alone goes stale when
    # a default changes (a half-updates run of `--task line` reads as every step now)
    settings = yaml.safe_load((folder / "hyperparams.yaml").read_text())
    minutes, cpus = written_wall_clock(folder)
    run = {"seed": seed, "command_minutes": round(minutes, 2), "cpus": cpus}
    run.update(env_kwargs=settings["env_kwargs"], algorithm=settings["algorithm"])
    return {**run, **evaluation}


def summarise(runs: Path, task: str | None, hyperparams: str | None, elsewhere: list[dict] | None = None) -> dict:
    """The summary of the finished seeds under ``runs`` and of ``elsewhere``, runs of seeds not
    run here as a summary written on another machine holds them."""
    here = [seed_record(runs / f"seed{seed}", seed) for seed in finished_seeds(runs)]
    per_seed = sorted([*(elsewhere or []), *here], key=lambda run: run["seed"])

    def stat(key: str, scale: float = 1.0) -> str:
        return mean_std([run[key] for run in per_seed], scale, digits=2)

    return {
        "command": " ".join(train_command(task, 0, hyperparams)).replace("--seed 0", "--seed S"),
        "task": per_seed[0]["task"],
        "n_agents": per_seed[0]["n_agents"],
        "timesteps": per_seed[0]["timesteps"],
        "seeds": [run["seed"] for run in per_seed],
        "success_rate_percent": stat("success_rate", 100),
        "mel": stat("mel"),
        "mean_return": stat("mean_return"),
        "command_minutes": stat("command_minutes"),
        "runs": per_seed,
    }


def runs_elsewhere(summary: Path, runs: Path, finished: Callable[[Path], list[int]] = finished_seeds) -> list[dict]:
    """The runs ``summary`` (a committed summary) holds of seeds that did not finish under ``runs``
    (``finished(runs)`` lists those that did): run folders stay on the machine that ran them."""
    if not summary.is_file():
        return []
    here = set(finished(runs))
    return [run for run in json.loads(summary.read_text())["runs"] if run["seed"] not in here]


def refuse_other_settings(runs: dict[str, dict], config: dict) -> None:
    """Stop if one of ``runs`` (where it is -> its summary entry) trained with other settings than
    ``config``: seeds are added to a summary only with the settings its seeds ran with."""
    per_step = config["n_envs"] * config["n_agents"]  # SB3 ends at the first VecEnv step past the budget
    expected = {**config, "timesteps": -(-config["timesteps"] // per_step) * per_step}
    for where, run in runs.items():
        ran = {key: run[key] for key in ("task", "n_agents", "timesteps")}
        ran.update({key: run[key] for key in ("env_kwargs", "algorithm") if key in run})
        differ = [key for key, value in ran.items() if expected[key] != value]
        if differ:
            raise SystemExit(
                f"error: {where} trained with other {', '.join(differ)} than these settings "
                f"({'; '.join(difference(key, ran[key], expected[key]) for key in differ)}); "
                "give these runs another --name, or the settings file those seeds ran with"
            )


def difference(key: str, ran: object, wanted: object) -> str:
    """``key: ran against wanted``, for settings dicts only the entries that differ."""
    if isinstance(ran, dict) and isinstance(wanted, dict):
        return "; ".join(
            difference(f"{key}.{k}", ran.get(k), wanted.get(k))
            for k in {**ran, **wanted}
            if ran.get(k) != wanted.get(k)
        )
    return f"{key}: {ran} against {wanted}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", help="task (default: sb3-hgat train's, navigation)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--workers", type=int, default=1, help="runs at a time (timings need 1)")
    parser.add_argument("--hyperparams", help="YAML file of settings, as for sb3-hgat train")
    parser.add_argument("--name", help="name of the summary and the runs folder (default main_job_TASKN)")
    parser.add_argument(
        "--save-replay-buffer", action="store_true", help="checkpoints keep the buffer, for resuming a killed seed"
    )
    parser.add_argument("--aggregate-only", action="store_true", help="only rebuild the summary")
    args = parser.parse_args(argv)
    from sb3_hgat.experiment import ConfigError, load_hyperparams

    try:  # the settings every seed will run with: a bad file stops here, before any seed is skipped
        config = load_hyperparams(args.hyperparams, args.task)
    except ConfigError as error:
        raise SystemExit(f"error: {error}") from error
    if args.name is None:
        args.name = f"main_job_{config['task']}{config['n_agents']}"
    runs = Path("runs") / args.name
    summary_path = RESULTS / f"{args.name}.json"
    elsewhere = runs_elsewhere(summary_path, runs)
    if not args.aggregate_only:
        # before any seed runs: new seeds join a summary only with the settings of those it holds
        finished = finished_seeds(runs)
        kept = {f"{summary_path}'s seed {run['seed']}": run for run in elsewhere}
        kept.update({f"{runs}/seed{seed}": seed_record(runs / f"seed{seed}", seed) for seed in finished})
        refuse_other_settings(kept, config)
        done = set(finished) | {run["seed"] for run in elsewhere}  # a seed run elsewhere too
        todo = [seed for seed in args.seeds if seed not in done]
        with ThreadPoolExecutor(max(1, args.workers)) as pool:
            list(
                pool.map(
                    lambda seed: run_seed(
                        args.task, seed, runs / f"seed{seed}", args.hyperparams, args.save_replay_buffer
                    ),
                    todo,
                )
            )
    if not finished_seeds(runs):
        if elsewhere and not args.aggregate_only:
            print(f"{summary_path} holds every seed asked for (run elsewhere): nothing ran, it stays as it is")
            return
        raise SystemExit(f"no finished run under {runs}/")
    summary = summarise(runs, args.task, args.hyperparams, elsewhere)
    RESULTS.mkdir(exist_ok=True)
    summary_path.write_text(json.dumps(summary, indent=2))
    print({key: value for key, value in summary.items() if key != "runs"})


if __name__ == "__main__":
    main()
