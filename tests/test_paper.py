"""The paper's comparison harness on the smoke budget: the grid runs, resumes and tabulates."""

import json

from benchmarks.paper import main


def test_a_smoke_grid_runs_every_cell_resumes_and_writes_its_table(tmp_path, capsys):
    argv = ["--table", "1", "--budget", "smoke", "--seeds", "0", "--methods", "hgatsac", "maddpg", "sac"]
    argv += ["--tasks", "pursuit", "--workers", "2", "--results", str(tmp_path / "results"), "--runs", str(tmp_path)]
    main(argv)
    runs = sorted(p.name for p in (tmp_path / "results" / "paper_runs" / "smoke").iterdir())
    assert runs == ["hgatsac-pursuit4-seed0.json", "maddpg-pursuit4-seed0.json", "sac-pursuit4-seed0.json"]
    run = json.loads((tmp_path / "results" / "paper_runs" / "smoke" / runs[0]).read_text())
    assert run["n_episodes"] == 4 and run["timesteps"] >= 600 and run["history"]
    table = (tmp_path / "results" / "paper_table1_smoke.md").read_text()
    assert "| MADDPG | " in table and "(53.9)" in table  # the paper's MADDPG pursuit figure beside ours
    assert "ceiling: scripted team / chase heuristic" in table
    assert (tmp_path / "results" / "paper_table1_smoke.png").is_file()
    capsys.readouterr()
    main(argv)  # every run finished: nothing runs again
    assert "0 of 3 runs to go" in capsys.readouterr().out


def test_table_3_is_the_curriculum_against_scratch(tmp_path):
    argv = ["--table", "3", "--budget", "smoke", "--seeds", "0", "--workers", "1"]
    main([*argv, "--results", str(tmp_path / "results"), "--runs", str(tmp_path)])
    table = (tmp_path / "results" / "paper_table3_smoke.md").read_text()
    for row in ("curriculum, stage N = 5", "curriculum, stage N = 10", "from scratch N = 10, same budget"):
        assert row in table
