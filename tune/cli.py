"""``sb3-hgat tune`` (``python -m sb3_hgat.tune``): tune what ``sb3-hgat train`` trains;
``sb3-hgat tune report``: summarise a study.

sb3-hgat tune --task navigation --n-agents 3 --n-trials 30 --timesteps 60000
sb3-hgat tune ... --storage runs/nav3.log --study-name nav3                   # processes on one host
sb3-hgat tune ... --storage postgresql://user@db/optuna --study-name nav3     # many machines
sb3-hgat tune report --storage ... --study-name nav3 --out runs/nav3-report   # table, PNGs, best.yaml
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

import optuna
from optuna.storages import BaseStorage

from sb3_hgat.experiment import ConfigError, load_hyperparams
from sb3_hgat.tune.objective import Objective
from sb3_hgat.tune.search_space import SPACES
from sb3_hgat.tune.storage import StorageError, open_storage
from sb3_hgat.tune.worker import pruners, run_worker, samplers


def base_config(args: argparse.Namespace) -> dict[str, Any]:
    from sb3_hgat.envs.tasks import get_task

    get_task(args.task)  # a clear error for an unknown task, before any study is touched
    config = load_hyperparams(args.hyperparams, args.task, args.algo, args.n_agents)
    config.update(timesteps=args.timesteps, seed=args.seed, eval_episodes=args.eval_episodes)
    if args.n_envs is not None:
        config["n_envs"] = args.n_envs
    return config


def open_study(storage: str | BaseStorage | None, name: str, create: bool, **kwargs: Any) -> optuna.Study:
    backend = storage if isinstance(storage, BaseStorage) else open_storage(storage)
    if create:
        return optuna.create_study(
            storage=backend, study_name=name, direction="maximize", load_if_exists=True, **kwargs
        )
    try:
        return optuna.load_study(study_name=name, storage=backend, **kwargs)
    except KeyError as error:
        known = ", ".join(s.study_name for s in optuna.get_all_study_summaries(backend)) or "none"
        raise ConfigError(f"no study {name!r} in that storage; studies there: {known}") from error


def cmd_tune(args: argparse.Namespace) -> None:
    config = base_config(args)
    name = args.study_name or f"{config['task']}{config['n_agents']}-{args.algo}"
    storage = open_storage(args.storage)
    study = open_study(
        storage,
        name,
        create=True,
        sampler=samplers(args.sampler_seed)[args.sampler],
        pruner=pruners()[args.pruner],
    )
    study.set_user_attr("base_config", config)
    study.set_user_attr("algo", args.algo)
    objective = Objective(config, args.algo, args.n_evaluations)
    ran = run_worker(study, objective, args.n_trials, args.max_total_trials, storage=storage)
    finished = [t for t in study.trials if t.state.is_finished() and t.state.name != "FAIL"]
    print(f"study {name}: this worker ran {ran} trials; {len(finished)} finished in the study")
    if any(t.value is not None for t in finished):
        print(f"best so far: trial {study.best_trial.number}, score {study.best_value:.4f}, {study.best_params}")


def cmd_report(args: argparse.Namespace) -> None:
    from sb3_hgat.tune.report import write_report

    study = open_study(args.storage, args.study_name, create=False)
    for line in write_report(study, Path(args.out), args.top):
        print(line)


def build_parser(report: bool) -> argparse.ArgumentParser:
    fmt = argparse.ArgumentDefaultsHelpFormatter
    if report:
        parser = argparse.ArgumentParser(prog="sb3-hgat tune report", formatter_class=fmt)
        parser.add_argument("--storage", help="as for tuning (default runs/optuna.db)")
        parser.add_argument("--study-name", required=True)
        parser.add_argument("--out", required=True, help="folder for report.md, PNGs and best.yaml")
        parser.add_argument("--top", type=int, default=10, help="best trials listed")
        parser.set_defaults(func=cmd_report)
        return parser
    parser = argparse.ArgumentParser(
        prog="sb3-hgat tune", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--task", default="navigation", help="navigation, line, polygon or pursuit")
    parser.add_argument("--n-agents", type=int, help="team size (default: the task's)")
    parser.add_argument("--n-envs", type=int, help="games per VecEnv (default: train's)")
    parser.add_argument(
        "--algo", default="hgatsac", choices=list(SPACES), help="what to tune (as sb3-hgat train --algo)"
    )
    parser.add_argument("--n-trials", type=int, default=30, help="trials this worker runs at most")
    parser.add_argument(
        "--max-total-trials", type=int, help="finished trials in the study, all workers (default: --n-trials)"
    )
    parser.add_argument("--timesteps", type=int, default=60_000, help="budget per trial, agent-steps")
    parser.add_argument("--n-evaluations", type=int, default=4, help="evaluations per trial (reported to the pruner)")
    parser.add_argument("--eval-episodes", type=int, default=50, help="episodes per evaluation")
    parser.add_argument("--storage", help="SQLite file (*.db, default runs/optuna.db), journal file (*.log) or RDB URL")
    parser.add_argument("--study-name", help="default TASKN-ALGO")
    parser.add_argument("--sampler", default="tpe", choices=["tpe", "random"])
    parser.add_argument("--sampler-seed", type=int, help="seed of the sampler (default: random)")
    parser.add_argument("--pruner", default="median", choices=["median", "halving", "none"])
    parser.add_argument("--seed", type=int, default=0, help="training seed (trial k trains with seed + k)")
    parser.add_argument("--hyperparams", help="base settings (YAML) that the search space overrides")
    parser.set_defaults(func=cmd_tune)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    is_report = bool(argv) and argv[0] == "report"
    args = build_parser(is_report).parse_args(argv[1:] if is_report else argv)
    import torch

    torch.set_num_threads(1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    try:
        args.func(args)
    except (ConfigError, StorageError, ValueError) as error:
        print(f"tune: error: {error}", file=sys.stderr)
        return 2
    return 0
