"""Docs that cannot rot: every relative link points at a file that exists, every Python block of
the docs runs (at a tiny budget), and the site builds with warnings as errors."""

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
