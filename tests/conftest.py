import pytest
import torch


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Tests run on one thread, so that timings and seeded results are those of CI."""
    torch.set_num_threads(1)


TINY = {"net_arch": [32], "features_extractor_kwargs": {"embed_dim": 16, "n_heads": 2, "hops": 2}}


def killed_at_evaluation(monkeypatch, kill_at: int) -> None:
    """Make the run raise KeyboardInterrupt (a session's end) when it starts evaluation ``kill_at``
    (counted from 1, over every run of the process)."""
    from sb3_hgat.evaluation import TeamEvalCallback

    evaluate, calls = TeamEvalCallback._on_event, []

    def killed(self):
        calls.append(1)
        if len(calls) == kill_at:
            raise KeyboardInterrupt
        return evaluate(self)

    monkeypatch.setattr(TeamEvalCallback, "_on_event", killed)


def finished_navigation3_runs(results, runs: list[tuple[str, str, float]]) -> None:
    """Write run JSONs of today's code on navigation 3, seed 0, on this CPU: (budget, method, minutes)
    each, what the estimates read."""
    import json

    from sb3_hgat.provenance import cpu_model, provenance

    run = {"seed": 0, "cpus": [cpu_model()], "settings": {}, "provenance": provenance()}
    for budget, method, minutes in runs:
        (results / "paper_runs" / budget).mkdir(parents=True, exist_ok=True)
        path = results / "paper_runs" / budget / f"{method}-navigation3-seed0.json"
        path.write_text(json.dumps(dict(run, minutes=minutes)))


def started_run(out, steps: int, total: int, minutes: float) -> None:
    """A run folder as a run killed or paused after ``minutes`` leaves it: its attempt, its settings
    (``total`` agent-steps) and a checkpoint at ``steps`` (the time its archive records)."""
    import json
    import time
    import zipfile

    import yaml

    (out / "checkpoints").mkdir(parents=True)
    start = time.time() - 3600
    (out / "attempts.jsonl").write_text(json.dumps({"start": start, "cpu": "a CPU"}) + "\n")
    (out / "hyperparams.yaml").write_text(yaml.safe_dump({"timesteps": total}))
    with zipfile.ZipFile(out / "checkpoints" / f"model_{steps}_steps.zip", "w") as archive:
        archive.writestr(zipfile.ZipInfo("data", time.localtime(start + 60 * minutes)[:6]), "{}")
