"""Running a sweep's cases on Dask distributed.

With no address, an embedded LocalCluster: one single-threaded worker
process per core, so one command is all a user needs. With a scheduler
address or scheduler file, any running cluster (the case folders must then
be on a filesystem every worker sees). Each case is one task: run_case in
gouge.sweep.task. Dask reschedules the task of a lost worker (up to the
spec's ``retries``); the task resumes the case from its last checkpoint.
"""
from __future__ import annotations

import logging
import os
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional

from gouge.sweep.cases import Case, status_of

POLL_S = 0.5


@dataclass
class Cluster:
    """Where to run: ``scheduler`` address or ``scheduler_file`` (else an
    embedded cluster of ``workers`` processes, default one per core);
    ``security``: a distributed.security.Security for TLS."""
    scheduler: Optional[str] = None
    scheduler_file: Optional[str] = None
    workers: Optional[int] = None
    security: object = None

    def __post_init__(self):
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"workers {self.workers}: allowed 1 or more (or none: one per core)")


def _orphan_watch(parent: int) -> None:
    """In an embedded cluster's worker: exit when the process that started
    it is gone (a killed driver must not leave workers, or their servers,
    running). The servers die with the worker (Server(own_group=True))."""
    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(3)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True, name="gouge-orphan-watch").start()


def _leave_ctrl_c_to_the_driver() -> None:
    """In an embedded cluster's worker: ignore SIGINT. A terminal's Ctrl-C
    reaches every process of its group; the driver alone should act on it
    (it closes the cluster, which ends the workers, and prints how to
    resume), not each worker with a traceback of its own."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the worker's main thread: nothing to install here
        pass


def _orphan_watch_plugin():
    """A Dask worker plugin that starts _orphan_watch in each worker process."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class OrphanWatch(WorkerPlugin):
        name = "gouge-orphan-watch"

        def setup(self, worker):
            _orphan_watch(os.getppid())
            _leave_ctrl_c_to_the_driver()

    return OrphanWatch()


def connect(cluster: Cluster, retries: int):
    """A distributed.Client for ``cluster`` (and the LocalCluster it started, or None)."""
    import dask
    from distributed import Client, LocalCluster

    if cluster.scheduler or cluster.scheduler_file:
        kwargs = {"security": cluster.security} if cluster.security is not None else {}
        if cluster.scheduler_file:
            return Client(scheduler_file=cluster.scheduler_file, **kwargs), None
        return Client(cluster.scheduler, **kwargs), None
    # A lost worker is a retry of its case; past `retries` losses the case fails.
    dask.config.set({"distributed.scheduler.allowed-failures": retries})
    logging.getLogger("distributed").setLevel(logging.ERROR)  # stale-lock notes and the like
    # Workers started while SIGINT is ignored keep ignoring it (Python leaves
    # an inherited SIG_IGN alone), so a Ctrl-C during start-up is the driver's too.
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        local = LocalCluster(n_workers=cluster.workers or os.cpu_count() or 1, threads_per_worker=1,
                             processes=True, silence_logs=40,
                             dashboard_address="127.0.0.1:0")  # None would mean 8787 on all interfaces
    finally:
        signal.signal(signal.SIGINT, previous)
    client = Client(local)
    client.register_worker_plugin(_orphan_watch_plugin())
    return client, local


@dataclass
class Progress:
    """Counts of the cases being run, read from their status files."""
    total: int
    done: int = 0
    failed: int = 0
    running: int = 0
    started: float = field(default_factory=time.monotonic)

    @property
    def left(self) -> int:
        return self.total - self.done - self.failed - self.running

    def line(self) -> str:
        elapsed = time.monotonic() - self.started
        finished = self.done + self.failed
        eta = "?" if finished == 0 else f"{elapsed / finished * (self.total - finished):.0f} s"
        return (f"{self.done} done, {self.running} running, {self.failed} failed, {self.left} left "
                f"of {self.total}; {elapsed:.0f} s elapsed, ETA {eta}")


def _count(progress: Progress, folders: List[Path], finished: Dict[str, dict]) -> None:
    progress.done = sum(1 for r in finished.values() if r["state"] == "done")
    progress.failed = sum(1 for r in finished.values() if r["state"] != "done")
    progress.running = sum(1 for f in folders if f.name not in finished
                           and status_of(f).get("state") == "running")


def run_cases(cases: List[Case], out: Path, cluster: Cluster, retries: int,
              binary: Optional[str], cache: Optional[str], show_progress: bool = True,
              printer: Callable[[str], None] = print,
              more: Optional[Callable[[Dict[str, dict]], List[Case]]] = None) -> Dict[str, dict]:
    """Runs ``cases`` (their folders written) to the end; returns the task
    summaries by case id. ``more(finished)``, called as cases finish, names
    cases to run next (a stop rule's next seeds). Ctrl-C cancels what has
    not finished."""
    from gouge.sweep.task import run_case

    folders = [c.folder(out) for c in cases]
    if not folders:
        return {}
    client, local = connect(cluster, retries)
    bar = None
    progress = Progress(len(folders))
    if show_progress:
        from tqdm import tqdm
        bar = tqdm(total=len(folders), unit="case", dynamic_ncols=True)
    finished: Dict[str, dict] = {}
    futures: Dict[object, Path] = {}

    def submit(batch: List[Path]) -> set:
        """Submits a task per case folder; returns their futures."""
        new = {client.submit(run_case, str(f), binary, cache, key=f"gouge-case-{f.name}",
                             pure=False, retries=0): f for f in batch}
        futures.update(new)
        return set(new)

    try:
        pending = submit(folders)
        last_line = time.monotonic()
        while pending:
            time.sleep(POLL_S)
            done = {f for f in pending if f.done()}
            pending -= done
            for future in done:
                folder = futures[future]
                try:
                    finished[folder.name] = future.result()
                except Exception as e:  # lost workers past `retries`
                    finished[folder.name] = _lost(folder, e)
                if finished[folder.name]["state"] != "done":
                    printer(f"case {folder.name} failed: {finished[folder.name]['error']}")
            if done and more is not None:
                extra = [c.folder(out) for c in more(finished)]
                pending |= submit(extra)
                folders += extra
                progress.total = len(folders)
                if bar is not None:
                    bar.total = len(folders)
            _count(progress, folders, finished)
            if bar is None and (done or time.monotonic() - last_line >= 60.0):
                printer(progress.line())  # for logs: a line per finished case, else a minute
                last_line = time.monotonic()
            if bar is not None:
                bar.n = progress.done + progress.failed
                bar.set_postfix_str(f"done {progress.done} running {progress.running} "
                                    f"failed {progress.failed} left {progress.left}", refresh=False)
                bar.refresh()
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if local is not None:
            local.close()
    return finished


def _lost(folder: Path, error: BaseException) -> dict:
    """A case whose task did not come back (its workers kept dying)."""
    from gouge.sweep.files import write_json_atomic

    message = f"{type(error).__name__}: {error}"
    status = dict(status_of(folder), state="failed", error=f"the task did not finish: {message}")
    write_json_atomic(folder / "status.json", status)
    return {"id": folder.name, "state": "failed", "error": status["error"], "skipped": False}
