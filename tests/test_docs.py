"""Docs that cannot rot: every relative link points at a file that exists, every Python block of
the docs runs (at a tiny budget), and the site builds with warnings as errors."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PAGES = [
    ROOT / "README.md",
    *sorted((ROOT / "docs").glob("*.md")),
    *sorted((ROOT / "benchmarks" / "results").glob("*.md")),
]
LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_relative_link_points_at_a_file(page):
    missing = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue  # a URL or an anchor on the page
        if not (page.parent / target.split("#")[0]).exists():
            missing.append(target)
    assert not missing, f"{page.relative_to(ROOT)} links to files that do not exist: {missing}"


def test_the_bring_your_own_env_page_runs(monkeypatch, tmp_path):
    page = (ROOT / "docs" / "byo-env.md").read_text()
    (code,) = re.findall(r"```python\n(.*?)```", page, re.S)
    monkeypatch.syspath_prepend(str(ROOT / "docs" / "examples"))
    monkeypatch.chdir(tmp_path)
    from sb3_hgat.registry import TASKS

    monkeypatch.setitem(TASKS, "rendezvous", None)  # the registration is undone after the test
    scope: dict = {}
    exec(code.replace(".learn(3_000)", ".learn(200)"), scope)
    assert scope["model"].num_timesteps >= 200


@pytest.mark.slow
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    build = [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(ROOT / "docs"), str(tmp_path)]
    result = subprocess.run(build, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


# the shell lines of the README's and the docs' ```bash blocks that are not run here, and why
NOT_RUN = (
    "pip install",  # the install: CI runs it first
    "git clone",
    "python -m pytest",  # the tests themselves
)
# what makes each runnable command tiny: (pattern, replacement) on the line, flags appended
TINY = {  # the first command a line starts with applies
    "sb3-hgat train --resume": ([], "--timesteps 600 --no-progress-bar"),  # on past the first line's 300
    "sb3-hgat train": ([], "--timesteps 300 --eval-freq 150 --eval-episodes 2 --no-progress-bar"),
    "sb3-hgat evaluate": ([(r"--episodes \d+", "--episodes 2")], ""),
    "sb3-hgat render": ([], ""),
    "sb3-hgat attention": ([], ""),
    "sb3-hgat curriculum": ([], "--timesteps-per-stage 300 --eval-freq 150 --eval-episodes 2"),
    "sb3-hgat tune": ([(r"--n-trials \d+", "--n-trials 2")], "--timesteps 300 --n-evaluations 1 --eval-episodes 2"),
    "python -m benchmarks.paper": ([], "--budget smoke --seeds 0 --workers 1 --results results --runs runs"),
    "python -m benchmarks.tuning": (
        [],
        "--budget smoke --methods sac --seeds 0 --workers 1 --results results --runs runs",
    ),
}


def shell_lines(page: Path) -> list[str]:
    """The commands of a page's ```bash blocks, comments dropped."""
    blocks = re.findall(r"```bash\n(.*?)```", page.read_text(), re.S)
    lines = [line.split("  #")[0].strip() for block in blocks for line in block.splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def tiny(line: str) -> str | None:
    """``line`` at a smoke budget, or None where it is one of NOT_RUN."""
    if line.startswith(NOT_RUN):
        return None
    for command, (substitutions, flags) in TINY.items():
        if line.startswith(command):
            for pattern, replacement in substitutions:
                line = re.sub(pattern, replacement, line)
            if command == "python -m benchmarks.paper" and "--table 3" not in line and "--plan" not in line:
                flags += " --methods sac --tasks navigation3"
            return f"{line} {flags}".strip()
    raise AssertionError(f"a shell line of the docs no test knows how to run: {line!r} (add it to TINY or NOT_RUN)")


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if shell_lines(p)], ids=lambda page: str(page.relative_to(ROOT)))
def test_every_shell_line_runs_at_a_tiny_budget(page, tmp_path):
    """Each page's commands, in order (a later line uses an earlier one's run), in a fresh folder."""
    for line in shell_lines(page):
        command = tiny(line)
        if command is None:
            continue
        env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}  # benchmarks is the checkout's
        result = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True, text=True, env=env)
        assert result.returncode == 0, f"{page.name}: `{command}` failed:\n{result.stderr[-3000:]}"


PYTHON_PAGES = [p for p in PAGES if p.parent.name == "docs" and p.name != "byo-env.md"]  # byo-env: above


@pytest.mark.parametrize("page", PYTHON_PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_python_block_of_the_docs_runs(page, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # what a block saves stays there
    for code in re.findall(r"```python\n(.*?)```", page.read_text(), re.S):
        exec(code, {})
