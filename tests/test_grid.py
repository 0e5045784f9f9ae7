"""The grid on a distributed engine: workers in separate processes share one grid through Optuna's
storage, a killed worker's run is picked up by another from its last checkpoint, and every run is
done exactly once."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from conftest import finished_navigation3_runs, started_run
from optuna.trial import TrialState

from benchmarks.grid import main
from benchmarks.paper import finished_runs

ROOT = Path(__file__).parents[1]


@pytest.mark.slow
def test_two_workers_finish_a_smoke_grid_once_each_after_one_is_killed_mid_run(tmp_path):
    storage, results, runs = tmp_path / "grid.log", tmp_path / "results", tmp_path / "runs"
    grid = ["--storage", str(storage), "--budget", "smoke", "--methods", "hgatsac", "--tasks", "navigation"]
    grid += ["--seeds", "0", "1", "2", "3", "--results", str(results), "--runs", str(runs)]
    main(["submit", *grid])
    main(["submit", *grid])  # submitting again queues nothing twice
    work = [sys.executable, "-m", "benchmarks.grid", "work", *grid]
    killed, other = (subprocess.Popen(work, cwd=ROOT, stdout=subprocess.PIPE, text=True) for _ in range(2))
    study = optuna.load_study(
        study_name="paper-grid",
        storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(storage))),
    )
    victim, deadline = None, time.time() + 300
    while victim is None and time.time() < deadline:  # kill it mid-run, after the run's first checkpoint
        time.sleep(0.05)
        for trial in study.get_trials(states=(TrialState.RUNNING,)):
            folder = runs / "paper" / "smoke" / trial.user_attrs["name"]
            by_killed = trial.user_attrs.get("worker", "").split(":")[1:2] == [str(killed.pid)]  # host:pid:start
            if by_killed and any(folder.glob("checkpoints/*.zip")):
                victim = trial.user_attrs["name"]
    assert victim is not None, "the worker to kill never reached a checkpoint"
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    assert other.wait(timeout=600) == 0, other.stdout.read()
    trials = study.get_trials()
    done = sorted(t.user_attrs["name"] for t in trials if t.state == TrialState.COMPLETE)
    assert done == [f"hgatsac-navigation3-seed{s}" for s in range(4)]  # every run, each exactly once
    died = [t for t in trials if "died mid-run" in t.user_attrs.get("fail_reason", "")]
    assert [t.user_attrs["name"] for t in died] == [victim]
    attempts = (runs / "paper" / "smoke" / victim / "attempts.jsonl").read_text().splitlines()
    assert len(attempts) == 2  # the killed run went on in the other worker, from its checkpoint
    main(["collect", *grid])
    collected = finished_runs("smoke", results)
    assert sorted(collected) == done and all(run["settings"] and run["provenance"] for run in collected.values())
    assert json.loads((results / "paper_runs" / "smoke" / f"{victim}.json").read_text())["timesteps"] == 600


def test_submit_queues_a_run_of_unknown_code_again_and_not_one_of_todays(tmp_path):
    from benchmarks.grid import grid_storage, open_grid, submit
    from benchmarks.paper import grid
    from sb3_hgat.provenance import provenance

    folder = tmp_path / "results" / "paper_runs" / "smoke"
    folder.mkdir(parents=True)
    (folder / "sac-navigation3-seed0.json").write_text(json.dumps({"success_rate": 0.1}))  # no commit, no settings
    today = {"success_rate": 0.2, "settings": {}, "provenance": provenance()}
    (folder / "sac-navigation3-seed1.json").write_text(json.dumps(today))
    study = open_grid(grid_storage(str(tmp_path / "grid.log")), "g")
    jobs = grid(1, ["sac"], [0, 1], "smoke", ["navigation3"])
    assert [job[3] for job in submit(study, jobs, tmp_path / "results")] == [0]
    assert submit(study, jobs, tmp_path / "results") == []  # queued once


def test_submit_tuned_queues_the_tuned_cells_of_the_methods_whose_study_finished(tmp_path, capsys):
    folder = tmp_path / "results" / "tuning" / "smoke" / "navigation3" / "sac"
    folder.mkdir(parents=True)
    (folder / "tuned.yaml").write_text("algorithm:\n  learning_rate: 0.002\n")
    argv = ["submit", "--tuned", "--budget", "smoke", "--seeds", "0", "1", "--storage", str(tmp_path / "g.log")]
    main([*argv, "--results", str(tmp_path / "results")])
    assert "queued 2 runs: tuned_sac-navigation3-seed0, tuned_sac-navigation3-seed1" in capsys.readouterr().out


def test_status_says_what_waits_runs_and_failed_and_a_missing_grid_is_refused(tmp_path, capsys):
    from benchmarks.grid import grid_storage, open_grid

    storage = str(tmp_path / "g.log")
    with pytest.raises(SystemExit):
        main(["status", "--storage", storage])
    assert "no grid in" in capsys.readouterr().err and not Path(storage).exists()  # and none made
    argv = ["--storage", storage, "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3"]
    argv += ["--seeds", "0", "1"]
    main(["submit", *argv, "--results", str(tmp_path / "results")])
    study = open_grid(grid_storage(storage), "paper-grid")
    taken = study.ask()  # a worker takes the first run and fails it
    taken.set_user_attr("worker", "somewhere:1")
    taken.set_user_attr("fail_reason", "ValueError: a bug")
    study.tell(taken, state=TrialState.FAIL)
    capsys.readouterr()
    main(["status", "--storage", storage])
    out = capsys.readouterr().out
    assert "1 waiting, 0 running, 0 done, 1 failed" in out
    assert "failed: smoke/sac-navigation3-seed0 (ValueError: a bug)\n" in out
    assert "next: smoke/sac-navigation3-seed1" in out
    main(["submit", "--again", "smoke/sac-navigation3-seed0", *argv, "--runs", str(tmp_path / "runs")])
    capsys.readouterr()
    main(["status", "--storage", storage])
    out = capsys.readouterr().out  # a failed run queued again says so, and counts once as failed
    assert "2 waiting, 0 running, 0 done, 1 failed" in out
    assert "failed: smoke/sac-navigation3-seed0 (ValueError: a bug; queued again: waiting)" in out


def test_a_worker_with_a_time_limit_runs_only_what_fits_and_leaves_the_rest_queued(tmp_path, monkeypatch):
    import benchmarks.grid as grid_module
    from benchmarks.grid import grid_storage, open_grid, work
    from sb3_hgat.provenance import cpu_model, provenance

    results = tmp_path / "results"
    folder = results / "paper_runs" / "smoke"
    folder.mkdir(parents=True)
    for name, minutes in [("sac-navigation3-seed0", 100.0), ("ppo-navigation3-seed0", 1.0)]:  # the siblings
        run = {"success_rate": 0.5, "minutes": minutes, "cpus": [cpu_model()], "settings": {}}
        (folder / f"{name}.json").write_text(json.dumps(dict(run, provenance=provenance())))
    storage = str(tmp_path / "g.log")
    for method in ["sac", "maddpg", "ppo"]:  # 100 min, no estimate, 1 min: in this order
        argv = ["--storage", storage, "--budget", "smoke", "--methods", method, "--tasks", "navigation3"]
        main(["submit", *argv, "--seeds", "1", "--results", str(results)])

    def run_cell(job, results, runs, stop_at=None):  # a run that takes no time, writing its JSON as run_cell does
        name = grid_module.job_name(job)
        (results / "paper_runs" / job[4] / f"{name}.json").write_text(json.dumps({"success_rate": 1.0}))
        return name

    monkeypatch.setattr(grid_module, "run_cell", run_cell)
    said = []
    study = open_grid(grid_storage(storage), "paper-grid")
    assert work(study, grid_storage(storage), results, tmp_path / "runs", said.append, time_limit=10) == [
        "ppo-navigation3-seed1"  # the later run that fits, over the earlier ones that do not or cannot tell
    ]
    assert "no waiting run is expected to finish in the time left" in said[-1]
    waiting = study.get_trials(states=(TrialState.WAITING,))
    assert [t.user_attrs["name"] for t in waiting] == ["sac-navigation3-seed1", "maddpg-navigation3-seed1"]
    assert work(study, grid_storage(storage), results, tmp_path / "runs", said.append) == [  # no limit: in order
        "sac-navigation3-seed1",
        "maddpg-navigation3-seed1",
    ]
    with pytest.raises(SystemExit):
        main(["work", "--storage", storage, "--time-limit", "0"])


def test_withdraw_takes_a_waiting_run_out_of_the_queue_and_refuses_a_name_that_waits_nowhere(tmp_path, capsys):
    storage = str(tmp_path / "g.log")
    argv = ["--storage", storage, "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3"]
    main(["submit", *argv, "--seeds", "0", "1", "--results", str(tmp_path / "results")])
    main(["withdraw", "--storage", storage, "smoke/sac-navigation3-seed0"])
    assert "withdrew smoke/sac-navigation3-seed0" in capsys.readouterr().out
    main(["status", "--storage", storage])
    out = capsys.readouterr().out
    assert "1 waiting, 0 running, 0 done, 1 failed" in out and "next: smoke/sac-navigation3-seed1" in out
    with pytest.raises(SystemExit):
        main(["withdraw", "--storage", storage, "smoke/sac-navigation3-seed0", "smoke/sac-navigation3-seed1"])
    assert "not waiting in the grid: smoke/sac-navigation3-seed0" in capsys.readouterr().err
    main(["status", "--storage", storage])
    assert "next: smoke/sac-navigation3-seed1" in capsys.readouterr().out  # nothing withdrawn by the refused call
    main(["submit", *argv, "--seeds", "0", "1", "--results", str(tmp_path / "results")])
    assert "queued 1 runs: sac-navigation3-seed0" in capsys.readouterr().out  # submitted again, it waits again
    main(["status", "--storage", storage])  # never begun, it waits behind the runs submitted before it
    assert "next: smoke/sac-navigation3-seed1, smoke/sac-navigation3-seed0" in capsys.readouterr().out


def test_a_run_folder_set_aside_twice_in_one_second_keeps_both(tmp_path, monkeypatch):
    from benchmarks.grid import set_aside

    monkeypatch.setattr(time, "strftime", lambda _: "20261225-142730")  # both within one second
    folder = tmp_path / "sac-navigation3-seed0"
    for attempt in ("first", "second"):
        folder.mkdir()
        (folder / "attempt.txt").write_text(attempt)
        set_aside(folder)
    kept = sorted(tmp_path.iterdir())
    assert [p.name for p in kept] == [
        "sac-navigation3-seed0.replaced-20261225-142730",
        "sac-navigation3-seed0.replaced-20261225-142730-1",
    ]
    assert [(p / "attempt.txt").read_text() for p in kept] == ["first", "second"] and not folder.exists()


def test_submit_again_queues_a_finished_run_to_start_over_and_refuses_a_name_not_in_the_grid(tmp_path, capsys):
    storage, results, runs = str(tmp_path / "g.log"), tmp_path / "results", tmp_path / "runs"
    argv = ["--storage", storage, "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3", "--seeds", "0"]
    argv += ["--results", str(results), "--runs", str(runs)]
    main(["submit", *argv])
    main(["work", *argv])
    finished = json.loads((results / "paper_runs/smoke/sac-navigation3-seed0.json").read_text())
    old_folder = runs / "paper" / "smoke" / "sac-navigation3-seed0"
    assert (old_folder / "evaluation.json").is_file()
    capsys.readouterr()
    main(["submit", *argv])
    assert "queued 0 runs: none" in capsys.readouterr().out  # finished: not queued without --again
    main(["submit", *argv, "--again", "smoke/sac-navigation3-seed0"])
    main(["submit", *argv, "--again", "smoke/sac-navigation3-seed0"])  # waiting already: left as it is
    out = capsys.readouterr().out
    assert "queued 1 runs again: sac-navigation3-seed0" in out and "queued 0 runs again: none" in out
    (set_aside,) = (runs / "paper" / "smoke").glob("sac-navigation3-seed0.replaced-*")
    assert (set_aside / "evaluation.json").is_file() and not old_folder.exists()  # kept, out of the way
    main(["work", *argv])
    again = json.loads((results / "paper_runs/smoke/sac-navigation3-seed0.json").read_text())
    assert again["history"] == finished["history"] and again["timesteps"] == 600  # trained again from the start
    assert len((old_folder / "attempts.jsonl").read_text().splitlines()) == 1  # a new folder: one attempt
    for wrong in (["--again"], ["--again", "smoke/sac-navigation3-seed7"]):
        with pytest.raises(SystemExit):
            main(["submit", *argv, *wrong])
    err = capsys.readouterr().err
    assert "--again needs the finished runs to queue again, as budget/name" in err
    assert "not runs of the grid given: smoke/sac-navigation3-seed7 (as budget/name, e.g. smoke/sac-" in err
    swallowed = ["submit", *argv, "--again", "--tasks", "navigation3", "smoke/sac-navigation3-seed0"]
    with pytest.raises(SystemExit):  # --tasks takes the run's name as a task
        main(swallowed)
    assert "--tasks took the run names smoke/sac-navigation3-seed0" in capsys.readouterr().err
    main([*swallowed[:-1], "--", swallowed[-1]])  # ended with --, the name is a run's
    assert "queued 1 runs again: sac-navigation3-seed0" in capsys.readouterr().out


def test_withdraw_leaves_a_run_that_a_worker_claims_meanwhile_running(tmp_path):
    from benchmarks.grid import grid_storage, open_grid, take_run, withdraw

    storage = grid_storage(str(tmp_path / "g.log"))
    study = open_grid(storage, "paper-grid")
    argv = ["--storage", str(tmp_path / "g.log"), "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3"]
    main(["submit", *argv, "--seeds", "0", "--results", str(tmp_path / "results")])
    update, claims = storage.set_trial_state_values, []

    def worker_claims_first(trial_id, state, values=None):  # between withdraw's read of the queue and its write
        if not claims:
            claims.append(None)
            claims[0] = take_run(study, storage, lambda job: True)
        return update(trial_id, state, values)

    storage.set_trial_state_values = worker_claims_first
    assert withdraw(study, storage, ["smoke/sac-navigation3-seed0"]) == []
    (trial,) = study.get_trials()
    assert claims[0] is not None and trial.state == TrialState.RUNNING and "fail_reason" not in trial.user_attrs


def test_a_worker_with_a_time_limit_leaves_a_method_that_has_not_run_at_the_budget_to_a_worker_without(tmp_path):
    from benchmarks.grid import time_left_check
    from benchmarks.paper import grid

    results = tmp_path / "results"
    finished_navigation3_runs(results, [("laptop", "maddpg", 6.0), ("laptop", "ppo", 2.0), ("paper", "ppo", 16.0)])
    fits = time_left_check(time.time() + 60 * 10_000, results)  # days to spare
    (ppo,) = grid(1, ["ppo"], [1], "paper", ["navigation3"])
    (maddpg,) = grid(1, ["maddpg"], [0], "paper", ["navigation3"])
    assert fits(ppo)  # its sibling's 16 min
    assert not fits(maddpg)  # only a guess from its laptop run: how long its paper-budget updates take is unknown


def test_a_run_longer_than_a_workers_time_goes_in_pieces_each_from_the_last_ones_checkpoint(
    tmp_path, monkeypatch, capsys
):
    from benchmarks.grid import grid_storage, open_grid, work
    from sb3_hgat.checkpoints import StopAt

    storage, results, runs = str(tmp_path / "g.log"), tmp_path / "results", tmp_path / "runs"
    argv = ["--storage", storage, "--budget", "smoke", "--tasks", "navigation3", "--results", str(results)]
    main(["submit", *argv, "--methods", "hgatsac", "--seeds", "0"])
    main(["submit", *argv, "--methods", "ppo", "--seeds", "1"])
    calls = []

    def clock() -> float:  # the worker's time is up at step 50: 300 agent-steps (2 games x 3 agents)
        calls.append(None)
        return time.time() + (3600 if len(calls) >= 50 else 0)

    monkeypatch.setattr(StopAt, "clock", staticmethod(clock))
    study, said = open_grid(grid_storage(storage), "paper-grid"), []
    assert work(study, grid_storage(storage), results, runs, said.append, time_limit=30) == []  # no estimate: not run
    assert work(study, grid_storage(storage), results, runs, said.append, time_limit=30, in_pieces=True) == []
    assert "hgatsac-navigation3-seed0: paused at 300 agent-steps (the time limit); queued again" in said
    out = runs / "paper" / "smoke" / "hgatsac-navigation3-seed0"
    assert [p.name for p in (out / "checkpoints").glob("*.pkl")] == ["model_replay_buffer_300_steps.pkl"]
    capsys.readouterr()
    main(["status", "--storage", storage])
    out_now = capsys.readouterr().out
    assert "2 waiting, 0 running, 0 done, 0 failed, 1 paused once or more" in out_now
    assert "paused: smoke/hgatsac-navigation3-seed0 (last at 300 agent-steps; queued again: waiting)" in out_now
    # queued again behind PPO's run, the paused one goes on first: its piece to go ends in a result
    assert "next: smoke/hgatsac-navigation3-seed0, smoke/ppo-navigation3-seed1" in out_now
    monkeypatch.setattr(StopAt, "clock", staticmethod(time.time))
    done = work(study, grid_storage(storage), results, runs, said.append)
    assert done == ["hgatsac-navigation3-seed0", "ppo-navigation3-seed1"]
    states = [(t.user_attrs["name"], t.state) for t in study.get_trials()]
    assert states == [
        ("hgatsac-navigation3-seed0", TrialState.PRUNED),  # one run, two pieces
        ("ppo-navigation3-seed1", TrialState.COMPLETE),
        ("hgatsac-navigation3-seed0", TrialState.COMPLETE),
    ]
    run = json.loads((results / "paper_runs" / "smoke" / "hgatsac-navigation3-seed0.json").read_text())
    assert run["timesteps"] == 600 and len((out / "attempts.jsonl").read_text().splitlines()) == 2
    assert (out / "model.zip").is_file() and not list(out.rglob("*.pkl"))  # finished: its buffers go, its model stays
    main(["status", "--storage", storage])  # the paused piece's run is done, and status says so
    done_now = capsys.readouterr().out
    assert "paused: smoke/hgatsac-navigation3-seed0 (last at 300 agent-steps; queued again: done)" in done_now


def test_a_worker_with_a_time_limit_goes_on_with_a_started_run_that_its_own_pace_says_fits(tmp_path):
    from benchmarks.grid import time_left_check
    from benchmarks.paper import grid

    runs = tmp_path / "runs"
    started_run(runs / "paper" / "paper" / "hgatsac-navigation3-seed0", 3_000_000, 3_750_000, 160.0)
    (job,) = grid(1, ["hgatsac"], [0], "paper", ["navigation3"])
    assert time_left_check(time.time() + 60 * 60, tmp_path / "results", runs)(job)  # 40 min to go, x 1.25
    assert not time_left_check(time.time() + 60 * 45, tmp_path / "results", runs)(job)
    assert not time_left_check(time.time() + 60 * 60, tmp_path / "results")(job)  # not started: no estimate


def test_status_says_how_far_a_running_run_is_and_its_minutes_to_go(tmp_path, capsys):
    from benchmarks.grid import grid_storage, open_grid, take_run

    storage, runs = str(tmp_path / "g.log"), tmp_path / "runs"
    argv = ["--storage", storage, "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3", "--seeds", "0"]
    main(["submit", *argv, "--results", str(tmp_path / "results")])
    grid_store = grid_storage(storage)
    take_run(open_grid(grid_store, "paper-grid"), grid_store, lambda job: True).set_user_attr("worker", "w:1")
    started_run(runs / "paper" / "smoke" / "sac-navigation3-seed0", 150, 600, 3.0)
    capsys.readouterr()
    main(["status", "--storage", storage, "--runs", str(runs)])
    assert "running: smoke/sac-navigation3-seed0 (w:1; 150 of 600 agent-steps, about 9 min to go)" in (
        capsys.readouterr().out
    )


def test_status_says_which_stage_a_running_curriculum_is_in_and_how_far(tmp_path, capsys):
    from benchmarks.grid import grid_storage, open_grid, take_run

    storage, runs = str(tmp_path / "g.log"), tmp_path / "runs"
    main(["submit", "--storage", storage, "--table", "3", "--budget", "smoke", "--seeds", "0"])
    grid_store = grid_storage(storage)
    take_run(open_grid(grid_store, "paper-grid"), grid_store, lambda job: True).set_user_attr("worker", "w:1")
    folder = runs / "paper" / "smoke" / "hgatsac-line10-seed0-curriculum"
    (folder / "stage-10").mkdir(parents=True)  # begun, no checkpoint yet
    started_run(folder / "stage-5", 400, 450, 2.0)
    main(["status", "--storage", storage, "--runs", str(runs)])
    said = "running: smoke/hgatsac-line10-seed0-curriculum (w:1; stage N = 5: 400 of 450 agent-steps)"
    assert said in capsys.readouterr().out
    started_run(folder / "stage-10", 100, 460, 1.0)
    main(["status", "--storage", storage, "--runs", str(runs)])
    assert "(w:1; stage N = 10: 100 of 460 agent-steps)" in capsys.readouterr().out


def test_status_says_a_running_runs_worker_died_and_leaves_the_run_as_it_is(tmp_path, capsys):
    from benchmarks.grid import grid_storage, open_grid, take_run
    from sb3_hgat.tune.storage import worker_name

    storage = str(tmp_path / "g.log")
    argv = ["--storage", storage, "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3", "--seeds", "0"]
    main(["submit", *argv, "--results", str(tmp_path / "results")])
    grid_store = grid_storage(storage)
    study = open_grid(grid_store, "paper-grid")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = worker_name().split(":")[0]
    take_run(study, grid_store, lambda job: True).set_user_attr("worker", f"{host}:{dead.pid}")
    capsys.readouterr()
    main(["status", *argv[:2]])
    out = capsys.readouterr().out
    assert f"running: smoke/sac-navigation3-seed0 ({host}:{dead.pid}; its worker died: the next worker queues" in out
    assert [t.state for t in study.get_trials()] == [TrialState.RUNNING]  # status only looks


def test_a_worker_told_to_exit_when_idle_leaves_another_workers_running_run_and_one_not_told_stays(
    tmp_path, monkeypatch
):
    from benchmarks import grid as grid_module
    from benchmarks.grid import grid_storage, open_grid, take_run, work
    from sb3_hgat.tune.storage import worker_name

    storage = grid_storage(str(tmp_path / "g.log"))
    study = open_grid(storage, "paper-grid")
    argv = ["--storage", str(tmp_path / "g.log"), "--budget", "smoke", "--methods", "sac", "--tasks", "navigation3"]
    main(["submit", *argv, "--seeds", "0", "--results", str(tmp_path / "results")])
    other = take_run(study, storage, lambda job: True)  # another worker's run, going on (this live process)
    other.set_user_attr("worker", worker_name())

    class Polled(Exception):
        pass

    def sleep(seconds):
        raise Polled

    monkeypatch.setattr(grid_module.time, "sleep", sleep)
    assert work(study, storage, tmp_path / "results", tmp_path / "runs", exit_when_idle=True) == []
    with pytest.raises(Polled):  # without the flag it waits, in case the other worker dies
        work(study, storage, tmp_path / "results", tmp_path / "runs")
    (trial,) = study.get_trials()
    assert trial.state == TrialState.RUNNING  # the other worker's run left as it was


def test_a_worker_finishes_table_3_and_its_curriculum_holds_the_last_stages_success_rate(tmp_path, capsys):
    storage, results, runs = str(tmp_path / "g.log"), tmp_path / "results", tmp_path / "runs"
    argv = ["--storage", storage, "--table", "3", "--budget", "smoke", "--seeds", "0"]
    argv += ["--results", str(results), "--runs", str(runs)]
    main(["submit", *argv])
    main(["work", *argv])
    main(["status", *argv])
    assert "0 waiting, 0 running, 2 done, 0 failed" in capsys.readouterr().out
    study = optuna.load_study(
        study_name="paper-grid",
        storage=optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(storage)),
    )
    values = {t.user_attrs["name"]: t.value for t in study.get_trials()}
    written = finished_runs("smoke", results)
    curriculum = written["hgatsac-line10-seed0-curriculum"]["curriculum"]["stages"]
    assert values == {
        "hgatsac-line10-seed0-curriculum": curriculum[-1]["success_rate"],  # stage N = 10's, not stage 5's
        "hgatsac-line10-seed0": written["hgatsac-line10-seed0"]["success_rate"],
    }
