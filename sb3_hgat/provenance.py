"""Where a result comes from: the code's commit, the package versions and the CPU, recorded in
every result JSON so that a table can tell runs of today's code from older ones."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from stable_baselines3.common.utils import get_system_info

PACKAGES = ("sb3-hgat", "pettingzoo", "mpe2", "supersuit", "optuna")
PROVENANCE_KEYS = ("commit", "versions", "cpu")  # what a result needs to be adopted into a table


def cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what ``platform`` knows."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


RESULT_FILES = ":(top,exclude)benchmarks/results"  # results the runs write: not the code a run ran


def git_commit(folder: Path = Path(__file__).parent) -> tuple[str | None, bool]:
    """The commit of the checkout ``folder`` is in, and whether tracked files other than the
    committed results differ from it (a run beside others that have written theirs is not dirty);
    (None, False) outside a git checkout (an installed wheel)."""

    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=folder, capture_output=True, text=True, check=True).stdout.strip()

    try:
        changed = git("status", "--porcelain", "--untracked-files=no", "--", ":(top)", RESULT_FILES)
        return git("rev-parse", "HEAD"), bool(changed)
    except (OSError, subprocess.CalledProcessError):
        return None, False


def package_versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    """SB3's system report (Python, SB3, PyTorch, NumPy, Gymnasium, OS...), the MARL stack's
    versions and those of the ``extra`` packages a result also depends on."""
    versions = dict(get_system_info(print_info=False)[0])
    for package in PACKAGES + extra:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def provenance(extra_packages: tuple[str, ...] = ()) -> dict[str, Any]:
    """``{"commit", "dirty", "versions", "cpu"}`` of this process's code and machine; ``versions``
    also names ``extra_packages`` (an optional stack a benchmark ran on)."""
    commit, dirty = git_commit()
    return {"commit": commit, "dirty": dirty, "versions": package_versions(extra_packages), "cpu": cpu_model()}


def has_provenance(result: dict[str, Any]) -> bool:
    """Whether a result JSON records its commit, package versions and CPU (and its settings)."""
    recorded = result.get("provenance") or {}
    return "settings" in result and all(recorded.get(key) for key in PROVENANCE_KEYS)
