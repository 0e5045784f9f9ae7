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
