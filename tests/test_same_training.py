"""benchmarks.same_training: whether a cell's runs on different commits trained the same."""

import json

import pytest

from benchmarks import same_training
from benchmarks.paper_tables import settings_agree
from sb3_hgat.provenance import provenance


def test_a_cells_runs_are_grouped_by_commit_with_their_seeds_and_runs_of_unknown_code_left_out(tmp_path):
    folder = tmp_path / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    made_by = {0: "a" * 40, 1: "b" * 40, 2: None}
    for seed, commit in made_by.items():
        settings = {"seed": seed, "benchmarl": {"save_folder": f"runs/seed{seed}", "lr": 1e-3}}
        run = {"seed": seed} | ({} if commit is None else {"settings": settings, "provenance": provenance()})
        if commit is not None:
            run["provenance"]["commit"] = commit
        (folder / f"maac-line5-seed{seed}.json").write_text(json.dumps(run))
    cells = same_training.recorded_runs(tmp_path)
    assert list(cells) == ["maac-line5"]
    assert same_training.commits_of(cells["maac-line5"]) == {"a" * 40: [0], "b" * 40: [1]}
    assert settings_agree(cells["maac-line5"])  # the seed and the run's folder aside
    assert same_training.versions_differ(cells["maac-line5"]) == {}
    seed1 = json.loads((folder / "maac-line5-seed1.json").read_text())
    seed1["settings"]["benchmarl"]["lr"] = 3e-4
    seed1["provenance"]["versions"] |= {"mpe2": "0.9", "OS": "another kernel"}
    (folder / "maac-line5-seed1.json").write_text(json.dumps(seed1))
    cells = same_training.recorded_runs(tmp_path)
    assert not settings_agree(cells["maac-line5"])
    today = provenance()["versions"]["mpe2"]
    assert same_training.versions_differ(cells["maac-line5"]) == {"mpe2": sorted(["0.9", today])}  # the OS aside


def test_a_tuned_or_benchmarl_cell_stands_for_its_methods_code_run_small():
    assert same_training.cell_job("tuned_sac-navigation3") == ("sac", "navigation", 3, 0, "smoke", "train")
    masac = ("benchmarl_masac", "pursuit", 4, 0, "smoke", "benchmarl")
    assert same_training.cell_job("benchmarl_masac-pursuit4") == masac
    assert same_training.cell_job("dgn-navigation15") == ("dgn", "navigation", 15, 0, "smoke", "train")
    curriculum = ("hgatsac", "line", 10, 0, "smoke", "curriculum")
    assert same_training.cell_job("hgatsac-line10-curriculum") == curriculum


def test_curriculum_runs_are_compared_stage_by_stage():
    stage = {"timesteps": 450, "success_rate": 0.0, "mel": float("nan"), "mean_return": -5.0, "history": [1.0]}
    run = {"curriculum": {"stages": [dict(stage, stage=5), dict(stage, stage=10)]}}
    assert same_training.differences({"one": run, "two": json.loads(json.dumps(run))}) == []  # NaN equals NaN
    changed = {"curriculum": {"stages": [dict(stage, stage=5), dict(stage, stage=10, history=[2.0])]}}
    assert same_training.differences({"one": run, "two": changed}) == ["stage 10 history"]


@pytest.mark.slow
def test_one_commit_run_twice_trains_the_same_and_a_changed_curve_is_told(tmp_path):
    """The check's premise: a commit's smoke run, in its own worktree and process, is the same run
    every time; a curve that differs in its last digits is told apart."""
    head = same_training.git("rev-parse", "HEAD")
    job = ("maddpg", "navigation", 3, 0, "smoke", "train")
    with same_training.scratch_worktrees() as scratch:
        first = same_training.smoke_run(head, job, scratch)
        worktrees = same_training.git("worktree", "list")
        assert str(scratch / head) in worktrees
        (scratch / "out").rename(scratch / "first")  # the second run writes its own
        second = same_training.smoke_run(head, job, scratch)
    assert str(scratch / head) not in same_training.git("worktree", "list")  # gone with the folder
    assert first["provenance"]["commit"] == head and first["history"]
    assert same_training.differences({"one": first, "two": second}) == []
    nudged = [dict(h, mean_return=h["mean_return"] + 1e-12) for h in second["history"]]
    assert same_training.differences({"one": first, "two": dict(second, history=nudged)}) == ["history"]


def test_a_cell_already_checked_on_the_same_commits_is_kept_and_a_cell_spanning_commits_anew_is_checked(
    tmp_path, monkeypatch
):
    folder = tmp_path / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    for cell, commits in {"maac-line5": ("a", "b"), "sac-line5": ("a", "c"), "ppo-line5": ("a", "a")}.items():
        for seed, commit in enumerate(commits):
            run = {"seed": seed, "settings": {"seed": seed}, "provenance": provenance()}
            run["provenance"]["commit"] = commit * 40
            (folder / f"{cell}-seed{seed}.json").write_text(json.dumps(run))
    asked = []

    def check(cells):  # what a check writes, without its smoke runs
        asked.append(sorted(cells))
        rows = [{"cell": c, "seeds_by_commit": same_training.commits_of(r)} for c, r in cells.items()]
        verdict = {
            "today": "h" * 40,
            "same_training": True,
            "differs_in": [],
            "not_run": {},
            "settings_agree": True,
            "versions_differ": {},
        }
        return [row | verdict for row in rows]

    monkeypatch.setattr(same_training, "check", check)
    maac = {"cell": "maac-line5", "seeds_by_commit": {"a" * 40: [0], "b" * 40: [1]}, "today": "t" * 40}
    maac |= {
        "same_training": False,
        "differs_in": ["history"],
        "not_run": {},
        "settings_agree": True,
        "versions_differ": {},
    }
    stale = dict(maac, cell="sac-line5", seeds_by_commit={"a" * 40: [0], "d" * 40: [1]})  # seed 1 ran again since
    (tmp_path / "same_training.json").write_text(json.dumps({"cells": [maac, stale]}))
    same_training.main(["--results", str(tmp_path)])
    assert asked == [["sac-line5"]]  # ppo-line5's runs are on one commit
    rows = json.loads((tmp_path / "same_training.json").read_text())["cells"]
    assert [row["cell"] for row in rows] == ["maac-line5", "sac-line5"]
    assert rows[0] == maac and rows[1]["today"] == "h" * 40  # maac's verdict kept, not made again
    assert (
        "| maac-line5 | aaaaaaa: 0; bbbbbbb: 1 | ttttttt | no: differs in history |"
        in (tmp_path / "same_training.md").read_text()
    )
    same_training.main(["--again", "--results", str(tmp_path)])
    assert asked[-1] == ["maac-line5", "sac-line5"]
    same_training.main(["--cells", "ppo-line5", "--results", str(tmp_path)])
    assert asked[-1] == ["ppo-line5"]
    rows = json.loads((tmp_path / "same_training.json").read_text())["cells"]
    assert [row["cell"] for row in rows] == ["maac-line5", "ppo-line5", "sac-line5"]


def test_a_kept_rows_settings_and_versions_are_read_again_from_the_runs_its_smoke_verdict_kept(tmp_path, monkeypatch):
    folder = tmp_path / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    for seed, commit in enumerate("ab"):
        run = {"seed": seed, "settings": {"seed": seed, "lr": 1e-3}, "provenance": provenance()}
        run["provenance"]["commit"] = commit * 40
        (folder / f"maac-line5-seed{seed}.json").write_text(json.dumps(run))
    monkeypatch.setattr(same_training, "check", lambda cells: pytest.fail(f"run again: {list(cells)}") if cells else [])
    kept = {"cell": "maac-line5", "seeds_by_commit": {"a" * 40: [0], "b" * 40: [1]}, "today": "t" * 40}
    kept |= {"same_training": True, "differs_in": [], "not_run": {}}
    kept |= {"settings_agree": False, "versions_differ": {"PyTorch": ["2.13.0", "2.14.1"]}}  # as written before
    (tmp_path / "same_training.json").write_text(json.dumps({"cells": [kept]}))
    same_training.main(["--results", str(tmp_path)])
    (row,) = json.loads((tmp_path / "same_training.json").read_text())["cells"]
    assert row == kept | {"settings_agree": True, "versions_differ": {}}  # the runs agree on every package
