"""A Table 1 cell at both budgets: the S% reached and the first agent-steps past 80 % per seed."""

import json

import pytest

from benchmarks.budgets import first_past, main
from sb3_hgat.provenance import provenance


def write_run(folder, name, seed, successes, step):
    history = [
        {"timesteps": step * (k + 1), "success_rate": s, "mean_return": -10 + k} for k, s in enumerate(successes)
    ]
    run = {"seed": seed, "success_rate": successes[-1], "history": history, "minutes": 1.0, "cpus": ["x"]}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}-navigation3-seed{seed}.json").write_text(
        json.dumps(run | {"settings": {}, "provenance": provenance()})
    )


def test_first_past_is_the_first_evaluation_at_or_above_the_threshold_or_none():
    history = [{"timesteps": t, "success_rate": s} for t, s in [(10, 0.5), (20, 0.8), (30, 0.9)]]
    assert first_past(history) == 20 and first_past(history, 0.95) is None and first_past([]) is None


def test_the_page_gives_each_method_both_budgets_with_the_paper_figure_and_draws_both(tmp_path, capsys):
    runs = tmp_path / "paper_runs"
    write_run(runs / "laptop", "maac", 0, [0.0, 0.1], 50_000)
    write_run(runs / "laptop", "maac", 1, [0.0, 0.3], 50_000)
    write_run(runs / "paper", "maac", 0, [0.2, 0.85, 0.9], 1_250_000)
    write_run(runs / "paper", "tuned_sac", 0, [0.0, 0.0, 0.5], 1_250_000)
    main(["--results", str(tmp_path)])
    rows = {
        line.split(" | ")[0][2:]: line.split(" | ")[1:]
        for line in capsys.readouterr().out.splitlines()
        if line[:2] == "| "
    }
    assert rows["MAAC"] == ["20.0 ± 14.1 / never / never (n = 2)", "90.0 / 2.5M (n = 1)", "85.0 |"]
    assert rows["SAC (tuned)"] == ["not run", "50.0 / never (n = 1)", "– |"]
    assert rows["DGN"] == ["not run", "not run", "79.1 |"]
    assert (tmp_path / "budgets_navigation3.md").is_file() and (tmp_path / "budgets_navigation3.png").stat().st_size > 0


def test_an_unknown_cell_is_refused_with_the_known_ones(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--cell", "navigation9", "--results", str(tmp_path)])
    assert "no Table 1 cell 'navigation9': one of navigation3, line5, polygon4, pursuit4" in capsys.readouterr().err
