"""Whether a table cell's runs on different commits trained the same: the cell run small on each.

    python -m benchmarks.same_training                         # every laptop cell whose runs span commits
    python -m benchmarks.same_training --cells maddpg-line5    # one cell (its commits, and today's)
    python -m benchmarks.same_training --again                 # every one again, checked or not

A cell's runs record their commit; a cell whose seeds ran on different commits is like for like
only if the code between them trains the same. Each commit (and the checkout's own, ``HEAD``) is
checked out in a temporary git worktree and runs the cell's method on the cell's task at the
``smoke`` budget, seed 0, as ``benchmarks.paper`` runs a cell (``run_cell``, its own process, one
torch thread). Two commits train the same where those runs' learning curves and final evaluations
are equal, float for float (training here is deterministic on one CPU). A tuned cell runs its
method with the shared settings (the code is what differs; its runs' recorded settings are
compared beside). Writes ``benchmarks/results/same_training.md`` and ``.json``, keeping the rows
already there whose cell has the same seeds on the same commits (a check costs minutes a commit),
so that a cell whose runs span commits anew is the one checked.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from benchmarks.paper import BENCHMARL_METHODS, RESULTS, final_evaluation, job_name, method_and_cell, tuned_name
from benchmarks.paper_tables import settings_agree, version_counts
from sb3_hgat.provenance import has_provenance, provenance

ROOT = Path(__file__).resolve().parents[1]
FINGERPRINT = ("timesteps", "success_rate", "mel", "mean_return", "history")  # what training decides
RUN_CELL = (  # BenchMARL's runs went through their own runner before run_cell took them
    "import json, pathlib, sys\n"
    "job, results, runs = tuple(json.loads(sys.argv[1])), pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])\n"
    "if job[5] == 'benchmarl':\n"
    "    from benchmarks.benchmarl_baselines import run\n"
    "    run(job[0].removeprefix('benchmarl_'), *job[1:5], results, runs)\n"
    "else:\n"
    "    from benchmarks.paper import run_cell\n"
    "    run_cell(job, results, runs)\n"
)


def recorded_runs(results: Path, budget: str = "laptop") -> dict[str, list[dict[str, Any]]]:
    """Each cell's runs that record their commit and settings (a cell: a run's name less its seed,
    ``maddpg-line5``, ``hgatsac-line10-curriculum``)."""
    cells: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for path in sorted((results / "paper_runs" / budget).glob("*.json")):
        if has_provenance(run := json.loads(path.read_text())):
            cells[re.sub(r"-seed\d+", "", path.stem)].append(run)
    return dict(cells)


def commits_of(runs: list[dict[str, Any]]) -> dict[str, list[int]]:
    """A cell's commits (full hashes) with the seeds that ran on each."""
    commits: dict[str, list[int]] = {}
    for run in runs:
        commits.setdefault(run["provenance"]["commit"], []).append(run["seed"])
    return commits


def cell_job(cell: str) -> tuple[str, str, int, int, str, str]:
    """The smoke run that stands for ``cell`` (``maddpg-line5``, ``tuned_sac-navigation3``)."""
    curriculum = cell.endswith("-curriculum")
    method, task_n = method_and_cell(cell.removesuffix("-curriculum") + "-seed0")
    task, n = re.fullmatch(r"([a-z]+)(\d+)", task_n).groups()  # type: ignore[union-attr]
    base = method.removeprefix(tuned_name(""))  # a tuned cell: its method's code, at the shared settings
    kind = "curriculum" if curriculum else "benchmarl" if base in BENCHMARL_METHODS else "train"
    return (base, task, int(n), 0, "smoke", kind)


class NotRunnable(RuntimeError):
    """A commit's code that does not run with the packages installed here (its run JSONs say which it had)."""


def smoke_run(commit: str, job: tuple, scratch: Path) -> dict[str, Any]:
    """``job`` run by the code of ``commit``, in a worktree of it under ``scratch``: its JSON;
    :class:`NotRunnable`, with the error's last line, where that code fails here."""
    tree = scratch / commit
    if not tree.exists():
        git("worktree", "add", "--detach", str(tree), commit)
        for package in ("envs", "tune"):  # the installed namespace maps these into sb3_hgat
            if (tree / package).is_dir() and not (tree / "sb3_hgat" / package).exists():
                (tree / "sb3_hgat" / package).symlink_to(Path("..") / package)
    out = scratch / "out" / commit
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
    argv = [sys.executable, "-c", RUN_CELL, json.dumps(job), str(out / "results"), str(out / "runs")]
    done = subprocess.run(argv, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode:
        raise NotRunnable((done.stderr.strip().splitlines() or ["no output"])[-1])
    run = json.loads((out / "results" / "paper_runs" / "smoke" / f"{job_name(job)}.json").read_text())
    if run["provenance"]["commit"] != commit:  # an installed copy of the package came before the worktree's
        raise RuntimeError(f"{job} at {commit[:7]} ran the code of {run['provenance']['commit'][:7]}")
    return run


@contextmanager
def scratch_worktrees() -> Iterator[Path]:
    """A temporary folder for :func:`smoke_run`, whose worktrees go with it."""
    with tempfile.TemporaryDirectory() as scratch:
        try:
            yield Path(scratch)
        finally:
            for tree in Path(scratch).iterdir():
                if (tree / ".git").is_file():  # a worktree's: the link to the repository
                    git("worktree", "remove", "--force", str(tree))
            git("worktree", "prune")


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()


def fingerprint(run: dict[str, Any]) -> dict[str, Any]:
    """What training decided in a run: :data:`FINGERPRINT`'s fields, a curriculum's for each stage."""
    if "curriculum" in run:
        return {f"stage {s['stage']} {key}": s[key] for s in run["curriculum"]["stages"] for key in FINGERPRINT}
    return {key: run[key] for key in FINGERPRINT}


def differences(runs: dict[str, dict[str, Any]]) -> list[str]:
    """The fingerprint fields in which the commits' runs differ (NaN equal to NaN, as JSON has it)."""
    first, *others = map(fingerprint, runs.values())
    return [key for key in first if any(json.dumps(r[key]) != json.dumps(first[key]) for r in others)]


def versions_differ(runs: list[dict[str, Any]]) -> dict[str, list[str]]:
    """The packages whose versions differ between a cell's runs, with the versions; a smoke run
    here uses the versions installed today."""
    return {package: sorted(kept) for package, kept in version_counts(runs).items()}


def recorded_facts(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """What a cell's run JSONs say alone, without a smoke run: whether their settings agree, which
    package versions differ. Made afresh for a kept row too, as the rules that read them change."""
    return {"settings_agree": settings_agree(runs), "versions_differ": versions_differ(runs)}


def check(cells: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Each cell (its recorded runs) run small on each of its runs' commits and today's, compared."""
    head = git("rev-parse", "HEAD")
    rows = []
    with scratch_worktrees() as scratch:
        for cell, recorded in cells.items():
            job, runs, failed, commits = cell_job(cell), {}, {}, commits_of(recorded)
            for commit in dict.fromkeys([*commits, head]):
                try:
                    runs[commit] = smoke_run(commit, job, scratch)
                except NotRunnable as error:
                    failed[commit[:7]] = str(error)
            differ = differences(runs) if len(runs) > 1 else []
            row = {"cell": cell, "smoke_job": list(job), "seeds_by_commit": commits, "today": head}
            row |= {"same_training": None if failed else not differ, "differs_in": differ, "not_run": failed}
            row |= recorded_facts(recorded)
            row["smoke_return"] = {c[:7]: final_evaluation(r)["mean_return"] for c, r in runs.items()}
            rows.append(row)
            print(f"{cell}: {verdict(row)}", flush=True)
    return rows


def checked_rows(record: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The rows of a written ``same_training.json`` by cell."""
    return {row["cell"]: row for row in record.get("cells", [])}


def versions_text(versions: dict[str, list[str]]) -> str:
    return "; ".join(f"{package} {' / '.join(seen)}" for package, seen in versions.items())


def verdict(row: dict[str, Any]) -> str:
    if row["differs_in"]:
        return "no: differs in " + ", ".join(row["differs_in"])
    if row["not_run"]:
        return "not known: " + "; ".join(f"{c} does not run here ({why})" for c, why in row["not_run"].items())
    return "yes"


def table(rows: list[dict[str, Any]], mixed: dict[str, dict[str, list[str]]]) -> str:
    lines = [
        "# Cells whose runs span commits: do those commits train the same?",
        "",
        "Each commit of a cell's runs, and today's, runs the cell's method on its task at the `smoke` budget",
        "(seed 0) in a worktree of that commit; the same training means equal learning curves and final",
        "evaluations, float for float (`python -m benchmarks.same_training`).",
        "",
        "The smoke runs use the packages installed here; the last column gives the packages whose recorded",
        "versions differ between the cell's runs.",
        "",
        "| cell | seeds by commit | today | same training | the runs' settings agree | package versions that differ |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        seeds = "; ".join(f"{c[:7]}: {', '.join(map(str, s))}" for c, s in row["seeds_by_commit"].items())
        versions = versions_text(row["versions_differ"]) or "none"
        settings = "yes" if row["settings_agree"] else "no"
        lines.append(f"| {row['cell']} | {seeds} | {row['today'][:7]} | {verdict(row)} | {settings} | {versions} |")
    lines += ["", "## Cells whose runs ran on different package versions", ""]
    lines += [f"- {cell}: {versions_text(kept)}" for cell, kept in mixed.items()]
    return "\n".join(lines + ([] if mixed else ["none"])) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cells", nargs="+", help="cells by name, e.g. maddpg-line5 (default: those spanning commits)")
    parser.add_argument("--again", action="store_true", help="check every cell again, not only those not yet checked")
    parser.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    found = recorded_runs(args.results)
    unknown = sorted(set(args.cells or []) - set(found))
    if unknown:
        parser.error(f"no laptop runs that record their commit for {', '.join(unknown)}; cells: {', '.join(found)}")
    spanning = {c: runs for c, runs in found.items() if len(commits_of(runs)) > 1}
    record_file = args.results / "same_training.json"
    checked = {} if args.again or not record_file.exists() else checked_rows(json.loads(record_file.read_text()))
    kept = {c: row for c, row in checked.items() if c in spanning and row["seeds_by_commit"] == commits_of(spanning[c])}
    named = set(args.cells or [])
    to_check = {c: found[c] for c in args.cells} if args.cells else {c: r for c, r in spanning.items() if c not in kept}
    fresh = {row["cell"]: row for row in check(to_check)}
    rows = [fresh.get(c) or kept[c] | recorded_facts(found[c]) for c in sorted(set(fresh) | (set(kept) - named))]
    mixed = {c: v for c, runs in found.items() if (v := versions_differ(runs))}
    command = "python -m benchmarks.same_training" + (f" --cells {' '.join(args.cells)}" if args.cells else "")
    record = {"command": command, "settings": {"budget": "smoke", "seed": 0, "fingerprint": list(FINGERPRINT)}}
    record |= {"cells": rows, "versions_differ": mixed, "provenance": provenance()}
    (args.results / "same_training.json").write_text(json.dumps(record, indent=2))
    (args.results / "same_training.md").write_text(table(rows, mixed))
    print(f"written: {args.results / 'same_training.md'}")


if __name__ == "__main__":
    main()
