"""Resuming a case where it was interrupted, to the same bits.

The server is deterministic, and so is a protocol that decides from the
replies it gets. A case is therefore fully determined by the sequence of
client calls and their replies. ``JournaledClient`` stands between the
protocol and the live client and appends every call with its reply to
``calls.log`` in the case folder; every ``checkpoint_every`` seconds of wall
time, when no run is in progress, it asks the server for a checkpoint and
then writes ``resume.json``: how many calls the checkpoint has seen, and its
state hash.

To resume, the server starts from that checkpoint and the protocol starts
from the beginning with the recorded replies: the first ``calls`` calls are
answered from the journal (each must be the call that was recorded, else
JournalDiverged), and from there on calls go to the server. The protocol
reaches the checkpoint with the same Python state it had then, the server
holds the same state, and the case continues as if never interrupted.

Files (all in the case folder): ``calls.log`` (length-prefixed pickled
records), ``resume.json`` (written atomically after the checkpoint and the
journal are on disk), ``checkpoint-N.state`` (the current one and the one
before). A protocol may checkpoint and restore states of its own (under
other names): those calls are journaled like any other, so on resume they
are answered from the journal, and the files they wrote in the earlier
attempt are still in the case folder for the calls made live.
"""
from __future__ import annotations

import json
import os
import pickle
import re
import struct
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, List, Optional

from gouge.errors import GougeError, ServerError
from gouge.sweep.files import write_json_atomic

_LENGTH = struct.Struct("<Q")

#: Client calls a protocol may make; each is recorded with its reply.
RECORDED = ("info", "query", "status", "set_load", "run", "start_run", "wait", "pause", "resume",
            "stop", "set_stream", "snapshot", "profiles", "pressure_grid", "checkpoint", "restore")
#: Calls whose reply depends on more than the simulated state, or that
#: would step outside the case folder: refused inside a sweep protocol.
REFUSED = {"stream": "frames arrive at wall-clock moments; query() between runs instead",
           "shutdown": "the sweep owns the server", "request": "use the typed calls",
           "send_raw": "use the typed calls"}
#: The sweep's own checkpoint names: a protocol may checkpoint and restore
#: states of its own (a branch point, say), under any other name.
SWEEP_CHECKPOINT = re.compile(r"checkpoint-\d+\.state")


class JournalDiverged(GougeError):
    """On resume, the protocol made a call other than the one recorded: it
    does not decide from the replies alone (wall time, randomness, files)."""


@dataclass
class Record:
    signature: str
    reply: Any = None
    error: Optional[ServerError] = None


@dataclass
class ResumePoint:
    calls: int
    offset: int
    checkpoint: str
    state_hash: int
    step: int
    time: float


def _signature(name: str, args: tuple, kwargs: dict) -> str:
    # repr() of floats round-trips exactly, so equal signatures mean equal calls.
    return f"{name}{args!r}{sorted(kwargs.items())!r}"


def read_resume_point(case_dir: Path) -> Optional[ResumePoint]:
    """The last resume point of a case, if its checkpoint file is there."""
    path = case_dir / "resume.json"
    if not path.exists():
        return None
    point = ResumePoint(**json.loads(path.read_text()))
    return point if (case_dir / point.checkpoint).exists() else None


def read_records(case_dir: Path, point: ResumePoint) -> List[Record]:
    """The first ``point.calls`` records of calls.log."""
    records = []
    with open(case_dir / "calls.log", "rb") as f:
        while len(records) < point.calls:
            header = f.read(_LENGTH.size)
            if len(header) < _LENGTH.size:
                raise GougeError(f"{case_dir / 'calls.log'} ends before call {point.calls}")
            records.append(pickle.loads(f.read(_LENGTH.unpack(header)[0])))
    return records


class JournaledClient:
    """Records (or, up to ``replay``'s end, replays) a protocol's calls; see
    the module docstring. ``on_checkpoint(point)`` is called after each
    resume point is written."""

    def __init__(self, client: Any, case_dir: Path, checkpoint_every: float,
                 replay: Optional[List[Record]] = None, resume: Optional[ResumePoint] = None,
                 on_checkpoint=None):
        self._client = client
        self._dir = Path(case_dir)
        self._every = float(checkpoint_every)
        self._replay = replay or []
        self._index = 0
        self._checkpoints = 0 if resume is None else int(resume.checkpoint.split("-")[1].split(".")[0])
        self._log = open(self._dir / "calls.log", "r+b" if resume else "wb")
        if resume is not None:
            self._log.truncate(resume.offset)  # calls after the checkpoint are made again
            self._log.seek(resume.offset)
        self._run_active = False
        self._last_checkpoint = time.monotonic()
        self._on_checkpoint = on_checkpoint
        self.replayed = 0

    def close(self) -> None:
        self._log.close()

    @property
    def calls(self) -> int:
        return self._index

    @property
    def replaying(self) -> bool:
        """True while calls are still answered from the journal."""
        return self._index < len(self._replay)

    def __getattr__(self, name: str):
        if name in REFUSED:
            raise GougeError(f"Client.{name}() is not available to a sweep protocol: {REFUSED[name]}")
        if name not in RECORDED:
            return getattr(self._client, name)
        method = getattr(self._client, name)

        def call(*args, **kwargs):
            if name in ("checkpoint", "restore"):
                path = str(args[0] if args else kwargs.get("path", ""))
                if SWEEP_CHECKPOINT.fullmatch(os.path.basename(path)):
                    raise GougeError(f"Client.{name}({path!r}): names like checkpoint-N.state are the "
                                     "sweep's own resume points; use another name")
            return self._call(name, method, args, kwargs)

        return call

    def _call(self, name: str, method, args: tuple, kwargs: dict):
        signature = _signature(name, args, kwargs)
        if self._index < len(self._replay):
            record = self._replay[self._index]
            if record.signature != signature:
                raise JournalDiverged(f"call {self._index} was {record.signature}, now {signature}: "
                                      "the protocol must decide from the replies only")
            self._index += 1
            self.replayed += 1
            self._track(name)
            if record.error is not None:
                raise record.error
            return record.reply
        try:
            reply = method(*args, **kwargs)
            record = Record(signature, reply)
        except ServerError as e:  # a refusal is a reply like any other
            reply, record = e, Record(signature, error=e)
        self._append(record)
        self._index += 1
        self._track(name)
        if not self._run_active and time.monotonic() - self._last_checkpoint >= self._every:
            self.checkpoint_now()
        if record.error is not None:
            raise reply
        return reply

    def _track(self, name: str) -> None:
        if name == "start_run":
            self._run_active = True
        elif name in ("run", "wait", "stop"):
            self._run_active = False

    def _append(self, record: Record) -> None:
        payload = pickle.dumps(record, protocol=pickle.HIGHEST_PROTOCOL)
        self._log.write(_LENGTH.pack(len(payload)) + payload)

    def checkpoint_now(self) -> ResumePoint:
        """Checkpoint of the idle server, then the resume point that names it."""
        self._checkpoints += 1
        name = f"checkpoint-{self._checkpoints}.state"
        state_hash = self._client.checkpoint(name)
        q = self._client.query()
        self._log.flush()
        os.fsync(self._log.fileno())
        point = ResumePoint(self._index, self._log.tell(), name, state_hash, q.step, q.time)
        write_json_atomic(self._dir / "resume.json", point.__dict__)
        stale = self._dir / f"checkpoint-{self._checkpoints - 2}.state"
        if stale.exists():
            stale.unlink()
        self._last_checkpoint = time.monotonic()
        if self._on_checkpoint:
            self._on_checkpoint(point)
        return point
