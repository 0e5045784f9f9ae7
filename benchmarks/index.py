"""The results index, ``benchmarks/results/README.md``: the headline tables, then an index of every
result file with where it comes from (command, date, CPU, commit, settings), superseded ones
marked. ``±`` everywhere is the sample standard deviation (ddof 1) over the n seeds a table states.

    python -m benchmarks.index        # rebuild benchmarks/results/README.md
"""

from __future__ import annotations

import json
import subprocess
from fnmatch import fnmatch
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).parent / "results"
HEADLINES = ("paper_table1.md", "paper_table2.md", "paper_table3.md", "tasks.md")
SUPERSEDED = {  # file patterns (fnmatch) and why their results no longer measure today's code
    "superseded/dgn_entity_attention/*": "the old DGN, which attended over its own observation's entities only "
    "(no teammates); replaced by DGN as Jiang et al. built it (a convolution over the nearest teammates)",
    "tune_*/*": "studies whose trials were scored on the held-out games, over HGATSAC's own settings; replaced by"
    " `benchmarks.tuning`'s studies of equal size on the validation games (`tuning/`)",
    "tuned_maac_navigation3.json": "MAAC re-run with the best trial of such a study (`tune_nav3_maac/`)",
}


def first_table(markdown: str) -> str:
    """The first Markdown table of a page, with the heading above it."""
    lines, table, heading = markdown.splitlines(), [], ""
    for line in lines:
        if line.startswith("#") and not table:
            heading = line.lstrip("# ")
        if line.startswith("|"):
            table.append(line)
        elif table:
            break
    return "\n".join([f"**{heading}**", "", *table])


def committed(path: Path) -> tuple[str, str]:
    """The date and short commit of the last commit that changed ``path`` ("–" outside git)."""
    try:
        out = subprocess.run(
            ["git", "log", "-1", "--format=%cs %h", "--", str(path)], cwd=RESULTS, capture_output=True, text=True
        ).stdout.split()
    except OSError:
        out = []
    return (out[0], out[1]) if len(out) == 2 else ("–", "–")


def recorded(data: Any) -> dict[str, str]:
    """What a result JSON says of itself: its command, CPU, code commit and whether it has settings."""
    if not isinstance(data, dict):
        return {}
    runs = data.get("runs") if isinstance(data.get("runs"), list) else []
    provenance = data.get("provenance") or {}
    cpus = provenance.get("cpu") or data.get("cpu") or data.get("machine") or data.get("cpus")
    cpus = cpus or sorted({cpu for run in runs if isinstance(run, dict) for cpu in run.get("cpus", [])})
    settings = (
        "settings" in data or "hyperparams" in data or any("algorithm" in run for run in runs if isinstance(run, dict))
    )
    return {
        "command": str(data.get("command") or data.get("commands") or "–"),
        "cpu": ", ".join(cpus) if isinstance(cpus, list) else str(cpus or "–"),
        "commit": (provenance.get("commit") or "")[:8] or "not recorded",
        "settings": "yes" if settings else "no",
    }


def index_rows() -> list[str]:
    rows = [
        "| file | command | committed | CPU | code commit | settings | superseded |",
        "|---|---|---|---|---|---|---|",
    ]
    for path in sorted(RESULTS.rglob("*")):
        relative = path.relative_to(RESULTS).as_posix()
        if not path.is_file() or relative == "README.md" or relative.startswith("paper_runs/"):
            continue
        data = json.loads(path.read_text()) if path.suffix == ".json" else None
        facts = recorded(data)
        date, commit = committed(path)
        old = next((why for pattern, why in SUPERSEDED.items() if fnmatch(relative, pattern)), "")
        command = facts.get("command", "–").replace("|", "\\|")
        rows.append(
            f"| [{relative}]({relative}) | {command[:90]} | {date} {commit} | {facts.get('cpu', '–')} "
            f"| {facts.get('commit', '–')} | {facts.get('settings', '–')} | {'yes' if old else ''} |"
        )
    return rows


def paper_runs_rows() -> list[str]:
    """The grid's run JSONs, one row per budget: how many, how many record commit and settings."""
    rows = ["| folder | runs | recording commit and settings |", "|---|---|---|"]
    for folder in sorted((RESULTS / "paper_runs").glob("*")):
        runs = [json.loads(p.read_text()) for p in folder.glob("*.json")]
        with_provenance = sum(bool(r.get("provenance", {}).get("commit")) and "settings" in r for r in runs)
        rows.append(f"| [paper_runs/{folder.name}](paper_runs/{folder.name}) | {len(runs)} | {with_provenance} |")
    return rows


def build() -> str:
    parts = [
        "# Results",
        "",
        "Every number in this project's README and tables, with where it comes from. Tables are rebuilt from",
        "the run JSONs (`python -m benchmarks.paper --table T --aggregate-only`, `python -m benchmarks.tasks`);",
        "`±` is the sample standard deviation (ddof 1) over the n seeds each table states. How each figure",
        "was reached, probe by probe: [narrative.md](narrative.md). This page: `python -m benchmarks.index`.",
        "",
        "## Headline tables",
        "",
    ]
    for name in HEADLINES:
        parts += [
            first_table((RESULTS / name).read_text()),
            "",
            f"Whole table, with returns and notes: [{name}]({name}).",
            "",
        ]
    parts += ["## Superseded results", ""]
    parts += [f"- `{pattern}`: {why}." for pattern, why in SUPERSEDED.items()]
    parts += [
        "- Cells marked † in the tables come from runs that predate the per-run record of commit and",
        "  settings; their code version is not known, and they are to be re-run.",
        "",
        "## The grid's runs",
        "",
        *paper_runs_rows(),
        "",
        "## Every result file",
        "",
        "`committed`: the last commit that changed the file; `code commit`: the commit of the code that",
        "produced it, where the file records one; `settings`: whether it records the settings of its runs.",
        "",
        *index_rows(),
        "",
    ]
    return "\n".join(parts)


def main() -> None:
    (RESULTS / "README.md").write_text(build())


if __name__ == "__main__":
    main()
