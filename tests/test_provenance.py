"""What a result JSON records of its code: the commit, and whether the code differed from it."""

import subprocess

from sb3_hgat.provenance import git_commit


def test_a_checkout_is_dirty_when_its_code_changed_not_when_runs_wrote_their_results(tmp_path):
    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    (tmp_path / "pkg").mkdir()
    (tmp_path / "benchmarks" / "results").mkdir(parents=True)
    (tmp_path / "pkg" / "code.py").write_text("x = 1\n")
    (tmp_path / "benchmarks" / "results" / "run.json").write_text("{}\n")
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    commit, dirty = git_commit(tmp_path / "pkg")
    assert len(commit) == 40 and not dirty
    (tmp_path / "benchmarks" / "results" / "run.json").write_text('{"success_rate": 1.0}\n')  # another run's result
    assert git_commit(tmp_path / "pkg") == (commit, False)
    (tmp_path / "pkg" / "code.py").write_text("x = 2\n")
    assert git_commit(tmp_path / "pkg") == (commit, True)
