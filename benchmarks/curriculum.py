"""A curriculum over seeds: ``sb3-hgat curriculum`` for each seed, and what each stage's policy does
on the larger teams before it trains there.

    python -m benchmarks.curriculum --task navigation --stages 3,7 [--seeds 0 1 2] [--workers 2]
                                    [--compare] [--hyperparams FILE] [--carried-lr LR]
                                    [--name curriculum_navigation3-7]
    python -m benchmarks.curriculum --name NAME --aggregate-only   # rebuild the summary

Each seed is the whole command, ``sb3-hgat curriculum --task T --stages S --seed S --out
runs/<name>/seed<S> --resume`` (``--no-compare`` unless ``--compare``); a seed with its
``curriculum.json`` is finished and not run again, a killed one goes on. Every stage's final
model is also evaluated, before any training there, on each later stage's team size (the weights
carried over unchanged, 100 held-out games; cached in ``seed<S>/zero_shot.json``). A run from
scratch on the last team is read where it is: the command's own comparison, or ``sb3-hgat train
--hyperparams seed<S>/stage-<N>/hyperparams.yaml --timesteps <all stages'> --seed S --out
runs/<name>/seed<S>/scratch-<N>``, the same run.

The summary, ``benchmarks/results/<name>.json`` with ``<name>.md``, holds per seed every stage's
evaluation and training minutes, the zero-shot results and the run from scratch, and mean ± std
over seeds; seeds it holds that did not run here (run folders stay on their machine) are kept.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import yaml

from benchmarks.attempts import cpu_model
from benchmarks.main_job import runs_elsewhere
from benchmarks.stats import mean_std

RESULTS = Path(__file__).parent / "results"


def curriculum_command(
    task: str,
    stages: list[int],
    seed: int,
    out: Path,
    compare: bool,
    hyperparams: str | None = None,
    carried_lr: float | None = None,
) -> list[str]:
    command = ["sb3-hgat", "curriculum", "--task", task, "--stages", ",".join(map(str, stages))]
    command += ["--hyperparams", hyperparams] if hyperparams else []
    command += ["--carried-lr", str(carried_lr)] if carried_lr is not None else []
    return command + ["--seed", str(seed), "--out", str(out)] + ([] if compare else ["--no-compare"])


def run_seed(
    task: str,
    stages: list[int],
    seed: int,
    out: Path,
    compare: bool,
    hyperparams: str | None,
    carried_lr: float | None = None,
) -> None:
    """The seed's whole curriculum; a killed one goes on (``--resume``: finished stages kept)."""
    command = curriculum_command(task, stages, seed, out, compare, hyperparams, carried_lr)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    command = [sys.executable, "-m", "sb3_hgat", *command[1:], "--no-progress-bar", "--resume"]
    subprocess.run(command, check=True, env=env)


def finished_seeds(runs: Path) -> list[int]:
    return sorted(int(p.parent.name.removeprefix("seed")) for p in runs.glob("seed*/curriculum.json"))


def zero_shot(folder: Path, sizes: list[int], episodes: int = 100) -> dict[str, dict[str, dict]]:
    """``{stage: {team size: evaluation}}``: each stage's final model on every later stage's team
    size, untrained there; computed once and kept in ``zero_shot.json``."""
    cache = folder / "zero_shot.json"
    if cache.is_file():
        return json.loads(cache.read_text())
    from sb3_hgat.curriculum import stage_folder
    from sb3_hgat.experiment import evaluate_saved

    results: dict[str, dict[str, dict]] = {}
    for i, stage in enumerate(sizes[:-1]):
        model = str(stage_folder(folder, stage) / "model.zip")
        results[str(stage)] = {str(n): evaluate_saved(model, episodes, n_agents=n)[0].as_dict() for n in sizes[i + 1 :]}
    cache.write_text(json.dumps(results, indent=2))
    return results


def brief(run: Path) -> dict:
    """What the summary keeps of a run's folder: its final model's figures, its minutes, and the
    settings a curriculum sets per stage (the batch grows with the team)."""
    evaluation = json.loads((run / "evaluation.json").read_text())
    keys = ("n_agents", "timesteps", "train_seconds", "success_rate", "mel", "mean_return", "within")
    kept = {key: evaluation[key] for key in keys if key in evaluation}
    if "chosen_checkpoint" in evaluation:
        kept["chosen_success_rate"] = evaluation["chosen_checkpoint"]["success_rate"]
    algorithm = yaml.safe_load((run / "hyperparams.yaml").read_text())["algorithm"]
    return kept | {key: algorithm[key] for key in ("batch_size", "train_freq")}


def seed_record(folder: Path, seed: int) -> dict:
    """A finished seed's entry in its summary."""
    from sb3_hgat.curriculum import scratch_folder, stage_folder

    sizes = [stage["stage"] for stage in json.loads((folder / "curriculum.json").read_text())["stages"]]
    stages = [brief(stage_folder(folder, n)) for n in sizes]
    record = {"seed": seed, "cpu": cpu_model(), "stages": stages, "zero_shot": zero_shot(folder, sizes)}
    scratch = scratch_folder(folder, sizes[-1])
    if (scratch / "evaluation.json").is_file():
        record["scratch"] = brief(scratch)
    return record


def summarise(
    runs: Path, task: str, elsewhere: list[dict], hyperparams: str | None = None, carried_lr: float | None = None
) -> dict:
    here = [seed_record(runs / f"seed{seed}", seed) for seed in finished_seeds(runs)]
    per_seed = sorted([*elsewhere, *here], key=lambda run: run["seed"])
    sizes = [stage["n_agents"] for stage in per_seed[0]["stages"]]
    command = curriculum_command(task, sizes, 0, runs / "seedS", False, hyperparams, carried_lr)
    summary: dict = {"command": " ".join(command).replace("--seed 0", "--seed S"), "task": task, "stages": sizes}
    summary["hyperparams"] = hyperparams
    if carried_lr is not None:
        summary["carried_lr"] = carried_lr
    summary["seeds"] = [run["seed"] for run in per_seed]
    for i, n in enumerate(sizes):
        rows = [run["stages"][i] for run in per_seed]
        summary[f"stage_{n}"] = {
            "success_rate_percent": mean_std([r["success_rate"] for r in rows], 100),
            "mel": mean_std([r["mel"] for r in rows], digits=2),
            "train_minutes": mean_std([r["train_seconds"] for r in rows], 1 / 60),
        }
    for stage, later in per_seed[0]["zero_shot"].items():
        for n in later:
            rates = [run["zero_shot"][stage][n]["success_rate"] for run in per_seed]
            summary[f"zero_shot_{stage}_at_{n}"] = mean_std(rates, 100)
    scratch = [run["scratch"] for run in per_seed if "scratch" in run]
    if scratch:
        summary["scratch"] = {
            "seeds": [run["seed"] for run in per_seed if "scratch" in run],
            "success_rate_percent": mean_std([r["success_rate"] for r in scratch], 100),
            "train_minutes": mean_std([r["train_seconds"] for r in scratch], 1 / 60),
        }
    summary["runs"] = per_seed
    return summary


def markdown(summary: dict) -> str:
    """One row per seed: each stage's S% and minutes, the zero-shot S%, the run from scratch."""
    sizes = summary["stages"]
    later = [(stage, n) for stage in map(str, sizes[:-1]) for n in map(str, sizes) if int(n) > int(stage)]
    header = [f"stage {n}: S% (minutes)" for n in sizes] + [f"stage {s} at {n}, untrained" for s, n in later]
    header += [f"from scratch at {sizes[-1]}, same agent-steps: S% (minutes)"]
    lines = ["| seed | " + " | ".join(header) + " |", "|---" * (len(header) + 1) + "|"]

    def cell(evaluation: dict) -> str:
        minutes = f" ({evaluation['train_seconds'] / 60:.1f})" if "train_seconds" in evaluation else ""
        return f"{100 * evaluation['success_rate']:.0f}{minutes}"

    for run in summary["runs"]:
        cells = [cell(stage) for stage in run["stages"]] + [cell(run["zero_shot"][s][n]) for s, n in later]
        cells.append(cell(run["scratch"]) if "scratch" in run else "–")
        lines.append(f"| {run['seed']} | " + " | ".join(cells) + " |")
    means = [summary[f"stage_{n}"]["success_rate_percent"] for n in sizes]
    means += [summary[f"zero_shot_{s}_at_{n}"] for s, n in later]
    means.append(summary["scratch"]["success_rate_percent"] if "scratch" in summary else "–")
    lines.append("| mean ± std | " + " | ".join(means) + " |")
    stages = summary["runs"][0]["stages"]
    budget = ", ".join(f"{stage['timesteps']:,} at {stage['n_agents']}" for stage in stages)
    return (
        f"# `{summary['command']}`\n\n"
        f"{summary['task']}, stages {' → '.join(map(str, sizes))}, agent-steps per stage: {budget}. "
        "S%: the final model of each stage on 100 held-out games (seeds 10000+); minutes: its training "
        f"(`train_seconds`). CPUs: {', '.join(sorted({run['cpu'] for run in summary['runs']}))}.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="navigation", help="task (default navigation)")
    parser.add_argument("--stages", default="3,7", help="team sizes, comma separated (default 3,7)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--workers", type=int, default=1, help="seeds at a time, one torch thread each")
    parser.add_argument("--compare", action="store_true", help="also train the last team from scratch")
    parser.add_argument("--hyperparams", help="YAML file of settings, as for sb3-hgat curriculum")
    parser.add_argument("--carried-lr", type=float, help="as for sb3-hgat curriculum")
    parser.add_argument("--name", help="name of the summary and the runs folder (default curriculum_TASK<stages>)")
    parser.add_argument("--aggregate-only", action="store_true", help="only rebuild the summary")
    args = parser.parse_args(argv)
    try:
        stages = [int(n) for n in args.stages.split(",")]
    except ValueError:
        parser.error(f"--stages must be team sizes separated by commas, like 3,7; got {args.stages!r}")
    name = args.name or f"curriculum_{args.task}{'-'.join(map(str, stages))}"
    runs, summary_path = Path("runs") / name, RESULTS / f"{name}.json"
    elsewhere = runs_elsewhere(summary_path, runs, finished_seeds)
    if summary_path.is_file():
        held = json.loads(summary_path.read_text())
        if not args.aggregate_only and (held["task"], held["stages"]) != (args.task, stages):
            raise SystemExit(
                f"error: {summary_path} holds {held['task']} over stages {held['stages']}, not {args.task} over "
                f"{stages}: give these runs another --name"
            )
        # the summary's runs were made with its settings: one given is refused unless the same, also
        # for a rebuild (--aggregate-only), which would otherwise label them with it
        for option, given, kept in (
            ("--carried-lr", args.carried_lr, held.get("carried_lr")),
            ("--hyperparams", args.hyperparams, held["hyperparams"]),
        ):
            if given not in (None, kept):
                raise SystemExit(
                    f"error: {summary_path} holds runs made with {option} {kept}, not {given}: "
                    "give these runs another --name"
                )
        args.task, args.hyperparams, args.carried_lr = held["task"], held["hyperparams"], held.get("carried_lr")
    if not args.aggregate_only:
        done = set(finished_seeds(runs)) | {run["seed"] for run in elsewhere}
        todo = [seed for seed in args.seeds if seed not in done]

        def run(seed: int) -> None:
            run_seed(args.task, stages, seed, runs / f"seed{seed}", args.compare, args.hyperparams, args.carried_lr)

        with ThreadPoolExecutor(max(1, args.workers)) as pool:
            list(pool.map(run, todo))
    if not finished_seeds(runs) and not elsewhere:
        raise SystemExit(f"no finished curriculum under {runs}/")
    summary = summarise(runs, args.task, elsewhere, args.hyperparams, args.carried_lr)
    summary_path.write_text(json.dumps(summary, indent=2))
    summary_path.with_suffix(".md").write_text(markdown(summary))
    print(markdown(summary))


if __name__ == "__main__":
    main()
