"""Where a study lives: an SQLite file (default), a journal file (several processes on one host),
or an RDB URL such as PostgreSQL (workers on many machines)."""

from __future__ import annotations

import os
import socket
import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import optuna
from optuna.storages import BaseStorage, JournalStorage, RDBStorage
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

DEFAULT_SQLITE = Path("runs") / "optuna.db"


class StorageError(ValueError):
    """A storage that cannot be opened: a bad URL, an unreachable database."""


def open_storage(spec: str | None, failed_trial_callback: Any = None) -> BaseStorage:
    """``None`` -> ``runs/optuna.db``; ``*.log`` -> journal file; ``*.db`` -> SQLite; ``URL`` -> RDB."""
    if spec is None:
        DEFAULT_SQLITE.parent.mkdir(parents=True, exist_ok=True)
        spec = f"sqlite:///{DEFAULT_SQLITE}"
    elif spec.endswith(".log"):
        Path(spec).parent.mkdir(parents=True, exist_ok=True)
        return JournalStorage(JournalFileBackend(spec))
    elif "://" not in spec:
        if not spec.endswith((".db", ".sqlite", ".sqlite3")):
            raise StorageError(
                f"storage {spec!r} is neither a journal file (*.log), an SQLite file (*.db) nor a URL "
                "(sqlite:///..., postgresql://user@host/db)"
            )
        Path(spec).parent.mkdir(parents=True, exist_ok=True)
        spec = f"sqlite:///{spec}"
    try:
        # heartbeats let a restarted worker fail the trials of a worker that was killed
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return RDBStorage(spec, heartbeat_interval=30, grace_period=90, failed_trial_callback=failed_trial_callback)
    except ImportError as error:
        raise StorageError(f"storage {spec!r} needs a database driver: {error}") from error
    except Exception as error:  # sqlalchemy's ArgumentError, OperationalError, ...
        kind = type(error).__name__
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else kind
        if "ArgumentError" in kind or "NoSuchModule" in kind:
            raise StorageError(f"bad storage URL {spec!r}: {first_line}") from error
        raise StorageError(f"cannot reach the database at {spec!r}: {first_line}") from error


def worker_name() -> str:
    """``host:pid:start`` of this process; ``start`` (where the OS tells it) tells this process from
    a later one given the same pid, as a machine started again for the next session hands out."""
    start = process_start(os.getpid())
    return f"{socket.gethostname()}:{os.getpid()}" + (f":{start}" if start else "")


def process_start(pid: int) -> str | None:
    """When process ``pid`` started: the boot's id and the kernel's clock ticks since boot (Linux's
    /proc), unique across reboots; None where the OS does not tell it."""
    try:
        boot = Path("/proc/sys/kernel/random/boot_id").read_text().strip()
        ticks = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None
    return f"{boot[:8]}-{ticks}"


def mark_worker(trial: optuna.Trial) -> None:
    """Record which process runs a trial, so a later worker on this host can tell it died."""
    trial.set_user_attr("worker", worker_name())


def trial_id(storage: BaseStorage, study: optuna.Study, number: int) -> int:
    """The storage's id of the study's trial ``number`` (through the storage's public interface)."""
    return storage.get_trial_id_from_study_id_trial_number(storage.get_study_id_from_name(study.study_name), number)


def fail_dead_workers_trials(study: optuna.Study, storage: BaseStorage) -> list[int]:
    """Fail the RUNNING trials whose worker is gone: by heartbeat on RDB storages, by process id
    for trials started on this host (journal files have no heartbeat). Returns their numbers.
    Optuna's Study has no call that fails another process's trial with a reason, so this goes
    through ``storage``, the study's storage (``BaseStorage``'s public methods)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)  # a no-op on storages without heartbeats
    failed = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = trial.user_attrs.get("worker", "")
        if is_dead(worker):
            number = trial_id(storage, study, trial.number)
            storage.set_trial_user_attr(number, "fail_reason", f"worker {worker} died mid-trial")
            storage.set_trial_state_values(number, TrialState.FAIL)
            failed.append(trial.number)
    return failed


def is_dead(worker: str) -> bool:
    """Whether ``worker`` (:func:`worker_name`; ``host:pid`` before it named the start) is a process
    of this host that has exited, its pid gone or now another process's."""
    name, _, rest = worker.partition(":")
    pid, _, start = rest.partition(":")
    if name != socket.gethostname() or not pid.isdigit():
        return False
    if not _alive(int(pid)):
        return True
    return bool(start) and process_start(int(pid)) not in (None, start)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def heartbeat(study: optuna.Study, storage: BaseStorage, trial: optuna.Trial) -> Iterator[None]:
    """Beat for ``trial`` while the block runs (Optuna only beats inside ``Study.optimize``), on
    storages that take heartbeats (RDB)."""
    interval = storage.get_heartbeat_interval() if hasattr(storage, "get_heartbeat_interval") else None
    if not interval:
        yield
        return
    stop = threading.Event()
    beating = trial_id(storage, study, trial.number)

    def beat() -> None:
        while not stop.is_set():
            storage.record_heartbeat(beating)
            stop.wait(interval)

    thread = threading.Thread(target=beat, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
