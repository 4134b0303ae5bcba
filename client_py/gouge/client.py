"""The Gouge client: typed commands over ZeroMQ (proto/gouge.proto).

Every value is nondimensional — length d̄, stress E, time t0, velocity d̄/t0 —
unless a docstring says otherwise; ``Client.info().units`` gives their SI size.
Each call waits at most ``timeout`` seconds for the reply and then raises
ServerTimeout, so a dead or silent server never hangs the caller (unless the
caller asked for no limit: ``timeout=None``).
"""
from __future__ import annotations

import itertools
import os
import time as _time
from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, Iterator, Optional, Union

import numpy as np
import zmq

from gouge.errors import (GougeError, HandshakeRefused, ServerError, ServerExited, ServerPreparing,
                          ServerTimeout)
from gouge.handshake import (CLOSED_BEFORE_HANDSHAKE_LIMIT, HANDSHAKE_EVENTS, MECHANISM_MISMATCH, PEERS_FULL,
                             PROBE_SECONDS, plain_handshake_succeeds)
from gouge.keys import KeySpec, load_client_keys, make_curve_client
from gouge.types import (Event, Info, RunResult, RunStatus, State, Units, loads_dict,
                         profiles_to_arrays)
from gouge.wire import PROTOCOL_VERSION, pb

ConditionSpec = Union[str, tuple, dict]


# What ZeroMQ can connect to; a bare host:port is the common slip.
_TRANSPORTS = ("tcp://", "ipc://", "inproc://")

_CONDITION_KINDS = {
    "velocity_above": pb.Condition.VELOCITY_ABOVE,
    "velocity_below": pb.Condition.VELOCITY_BELOW,
    "dilation_above": pb.Condition.DILATION_ABOVE,
    "failure": pb.Condition.FAILURE,
    "arrest": pb.Condition.ARREST,
    "steady_state": pb.Condition.STEADY_STATE,
}


@dataclass(frozen=True)
class Frame:
    """One diagnostics frame: ``state`` (State at ``state.step``), publisher
    sequence number, messages dropped so far, optional depth profiles."""

    seq: int
    dropped: int
    state: State
    profiles: Optional[Dict[str, np.ndarray]] = None


def condition(kind: str, threshold: float = 0.0, window: float = 0.0):
    """A Run stop condition. kind: velocity_above / velocity_below (threshold
    [d̄/t0]), dilation_above ([d̄]), failure, arrest (velocity threshold
    [d̄/t0], 0 = server default), steady_state (relative tolerance). window [t0]:
    how long it must hold (0 = the default)."""
    if kind not in _CONDITION_KINDS:
        raise ValueError(f"unknown condition {kind!r}; one of {', '.join(_CONDITION_KINDS)}")
    return pb.Condition(kind=_CONDITION_KINDS[kind], threshold=threshold, window=window)


def check_endpoint(endpoint: str) -> str:
    """The endpoint, or a GougeError naming it and what is allowed: ZeroMQ's
    own complaint about "127.0.0.1:5555" is "Invalid argument" and a traceback."""
    if not isinstance(endpoint, str) or not endpoint.startswith(_TRANSPORTS) \
            or not endpoint.split("://", 1)[1]:
        hint = f" (did you mean tcp://{endpoint}?)" if isinstance(endpoint, str) and ":" in endpoint \
            and "://" not in endpoint else ""
        raise GougeError(f"endpoint = {endpoint!r}: allowed tcp://HOST:PORT (or ipc://PATH){hint}")
    return endpoint


def _to_condition(spec: ConditionSpec):
    if isinstance(spec, pb.Condition):
        return spec
    if isinstance(spec, str):
        return condition(spec)
    if isinstance(spec, dict):
        return condition(**spec)
    return condition(*spec)


class Client:
    """Connection to one gouge-server.

    endpoint: the command socket, e.g. ``tcp://127.0.0.1:5555``.
    timeout: seconds to wait for any reply before raising ServerTimeout
    (None: no limit).
    keys: for a server started with --keys: a folder holding this client's
    NAME.key_secret and the server's server.key, a (secret file, server.key)
    pair, or gouge.keys.ClientKeys. Both the commands and the diagnostics
    stream are then authenticated and encrypted (CURVE). A key the server
    does not list, or no key for a server that needs one, raises
    HandshakeRefused at once (the server is there and said no), not a
    timeout.
    """

    def __init__(self, endpoint: str = "tcp://127.0.0.1:5555", timeout: Optional[float] = 10.0,
                 context: Optional[zmq.Context] = None, keys: Optional[KeySpec] = None,
                 server_alive: Optional[Callable[[], bool]] = None):
        """server_alive: for a client of a server this program started, a test
        that its process still runs; a reply is then waited for only while it
        does (a dead server is reported within half a second, not at the
        timeout)."""
        self.endpoint = check_endpoint(endpoint)
        self.timeout = None if timeout is None else float(timeout)
        self._server_alive = server_alive
        self._keys = None if keys is None else load_client_keys(keys)
        self._context = context or zmq.Context.instance()
        self._ids = itertools.count(int.from_bytes(os.urandom(3), "little") << 20)
        self._socket = None
        self._monitor = None
        self._info: Optional[Info] = None
        self._connect()

    # ------------------------------------------------------------ plumbing
    def _connect(self):
        self._close_sockets()
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        if self._keys is not None:
            make_curve_client(self._socket, self._keys)
        # A refused handshake is otherwise silent (ZeroMQ just retries), and a
        # server that wants keys would look like no server at all.
        address = f"inproc://gouge-monitor-{id(self):x}-{next(self._ids):x}"
        self._socket.monitor(address, HANDSHAKE_EVENTS)
        self._handshaken = False
        self._closed_before_handshake = 0
        self._monitor = self._context.socket(zmq.PAIR)
        self._monitor.setsockopt(zmq.LINGER, 0)
        self._monitor.connect(address)
        self._socket.connect(self.endpoint)

    def _close_sockets(self):
        if self._socket is not None:
            self._socket.disable_monitor()
            self._socket.close(linger=0)
            self._socket = None
        if self._monitor is not None:
            self._monitor.close(linger=0)
            self._monitor = None

    def close(self):
        """Closes the connection (the server keeps running)."""
        self._close_sockets()

    def _refusal(self) -> Optional[HandshakeRefused]:
        """The HandshakeRefused the monitor's queued event means, or None for
        an event that refuses nothing (a handshake done, a connection closed
        after one, or closed before one where that does not yet say why)."""
        from zmq.utils.monitor import recv_monitor_message

        event = recv_monitor_message(self._monitor)
        if event["event"] == zmq.EVENT_HANDSHAKE_SUCCEEDED:
            self._handshaken, self._closed_before_handshake = True, 0
            return None
        if event["event"] == zmq.EVENT_DISCONNECTED:
            if self._handshaken:
                self._handshaken = False  # the next connection must shake hands again
                return None
            self._closed_before_handshake += 1
            if self._closed_before_handshake < CLOSED_BEFORE_HANDSHAKE_LIMIT:
                return None
            if self._keys is not None:
                return self._refused_as(self._keyed_closing_reason())
        if event["event"] == zmq.EVENT_HANDSHAKE_FAILED_AUTH:
            return self._refused_as("too_many_peers" if event["value"] == PEERS_FULL
                                    else "key_not_listed")
        if self._keys is None:
            return self._refused_as("keys_needed")
        return self._refused_as("no_keys_on_server" if event["value"] == MECHANISM_MISMATCH
                                else "key_mismatch")

    def _keyed_closing_reason(self) -> str:
        """Why a server keeps closing this keyed client's connections before
        any handshake. Its mismatch event races its close (libzmq sends it
        only if the greeting got out first; one keyed client in forty of a
        server without keys heard nothing within five seconds), so ask the
        server directly: if it serves a client without keys it runs without
        them; if not, it wants keys and this client's server.key is not its
        public key."""
        if plain_handshake_succeeds(self._context, self.endpoint, PROBE_SECONDS):
            return "no_keys_on_server"
        return "key_mismatch"

    def _refused_as(self, reason: str) -> HandshakeRefused:
        keys_hint = ("give --keys DIR (a folder with NAME.key_secret and the server's server.key; "
                     "`python -m gouge keygen NAME --server-keys ... --role ...` makes one, "
                     "docs/deploy.md)")
        text = {
            "too_many_peers": (
                f"the server at {self.endpoint} refused this connection: it already serves as "
                "many clients as it takes at once (its --max-peers); close one, or try again "
                "later"),
            "key_not_listed": (
                f"the server at {self.endpoint} refused this client's key "
                f"({self._keys.public if self._keys else None}): it is not listed in the "
                "server's keys/{observe,steer,admin}/; ask the server's admin to add it "
                "(`python -m gouge keygen ... --server-keys KEYS --role ROLE`)"),
            "keys_needed": (
                f"a server is there at {self.endpoint} but refused the handshake: it needs "
                f"keys; {keys_hint}"),
            "no_keys_on_server": (
                f"the server at {self.endpoint} runs without keys but this client gave some: "
                "drop --keys (or keys=)"),
            "key_mismatch": (
                f"the server at {self.endpoint} refused the encrypted handshake: the server.key "
                "beside this client's key is not that server's public key"),
        }[reason]
        return HandshakeRefused(text, reason)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send_raw(self, payload: bytes, timeout: Optional[float] = None):
        """Sends raw bytes as a request; returns the parsed Reply or raises
        ServerTimeout (for testing the server's handling of bad input)."""
        self._socket.send_multipart([b"", payload])
        return self._receive(None, timeout)

    def _receive(self, request_id: Optional[int], timeout: Optional[float]):
        limit = self.timeout if timeout is None else timeout
        deadline = float("inf") if limit is None else _time.monotonic() + limit
        while True:
            remaining = deadline - _time.monotonic()
            # Polls of at most half a second: a dead server this program
            # started is noticed, and "no limit" needs no infinite poll.
            wait = min(remaining, 0.5) if self._server_alive is not None or limit is None else remaining
            ready = dict(self._poller().poll(int(wait * 1000) + 1)) if remaining > 0 else {}
            if self._monitor in ready:
                refusal = self._refusal()
                if refusal is None:
                    continue
                self._connect()  # ZeroMQ would retry the handshake for ever
                raise refusal
            if self._socket not in ready:
                exited = self._server_alive is not None and not self._server_alive()
                if remaining > wait and not exited:
                    continue  # still within the timeout, and the server still runs
                # Drop whatever is queued for the dead peer; later replies to this
                # request would be stale.
                self._connect()
                if exited:
                    raise ServerExited(f"the server at {self.endpoint} exited before replying")
                raise ServerTimeout(f"no reply from {self.endpoint} within {limit:g} s")
            frames = self._socket.recv_multipart()
            reply = pb.Reply()
            reply.ParseFromString(frames[-1])
            if request_id is None or reply.request_id == request_id or reply.request_id == 0:
                return reply
            # A late reply to an earlier, timed-out request: ignore it.

    def _poller(self) -> zmq.Poller:
        poller = zmq.Poller()
        poller.register(self._socket, zmq.POLLIN)
        poller.register(self._monitor, zmq.POLLIN)
        return poller

    def request(self, timeout: Optional[float] = None, **command) -> "pb.Reply":
        """Sends one command (e.g. ``query=pb.QueryRequest()``) and returns the
        Reply; raises ServerError if the server refused it."""
        limit = self.timeout if timeout is None else timeout
        deadline = None if limit is None else _time.monotonic() + limit
        while True:
            request_id = next(self._ids)
            message = pb.Request(protocol=PROTOCOL_VERSION, request_id=request_id, **command)
            self._socket.send_multipart([b"", message.SerializeToString()])
            left = None if deadline is None else max(deadline - _time.monotonic(), 0.001)
            reply = self._receive(request_id, left)
            if reply.ok or reply.error.code != "preparing":
                break
            # The server is bound but still making its layer ready (only
            # Shutdown and Stop act then): wait for it as for a server that
            # has not bound yet, within the same timeout.
            if deadline is not None and _time.monotonic() + 0.2 > deadline:
                raise ServerPreparing(
                    f"the server at {self.endpoint} is still making its layer ready after "
                    f"{limit:g} s: {reply.error.value}", reply.error.value)
            _time.sleep(0.2)
        if not reply.ok:
            e = reply.error
            raise ServerError(e.code, e.field, e.value, e.allowed, e.message, reply.step)
        return reply

    # ------------------------------------------------------------ commands
    def info(self) -> Info:
        """Versions, scene, units (nondimensional and their SI size), capabilities."""
        r = self.request(info=pb.InfoRequest())
        i = r.info
        self._info = Info(i.server_version, i.protocol, i.scene_name, i.scene_json,
                          Units.from_proto(i.units), i.dt, i.grains, i.interior_grains,
                          i.box_length, i.wet, i.pub_endpoint, i.run_file, list(i.capabilities),
                          loads_dict(i.loads), r.step, i.fluid_model, i.diffusion_over_momentum,
                          i.fluid_model_note, i.fluid_model_poor, i.accuracy_preset, i.accuracy_measured,
                          i.c_dt, i.n_f, i.fluid_coupling, i.time_knobs, i.threads, i.threads_source)
        return self._info

    def may_steer(self) -> bool:
        """Whether this client's key may steer (set loads, run, pause, stop).
        Asks with a Run that gives nothing to run: a key that may steer has it
        refused as invalid and one that may not as forbidden, so either way
        nothing changes and nothing is journaled."""
        try:
            self.request(run=pb.RunRequest())
        except ServerError as e:
            if e.code == "forbidden":
                return False
            if e.code == "invalid_value":
                return True
            raise
        raise GougeError("the server ran an empty Run request; it should have refused it")

    def set_load(self, tau: Optional[float] = None, sigma_n: Optional[float] = None,
                 p_inj: Optional[float] = None, ramp: Optional[float] = None,
                 allow_p_inj_at_or_above_sigma_n: bool = False) -> dict:
        """Changes loads at the next step boundary; None keeps a load.

        tau, sigma_n, p_inj [E]; ramp: duration of a linear ramp [t0] (None or
        0: a step change). Returns {step, from, target, ramp_steps}.
        """
        kwargs = {k: v for k, v in (("tau", tau), ("sigma_n", sigma_n), ("p_inj", p_inj))
                  if v is not None}
        r = self.request(set_load=pb.SetLoadRequest(
            ramp=ramp or 0.0, allow_p_inj_at_or_above_sigma_n=allow_p_inj_at_or_above_sigma_n,
            **kwargs))
        return {"step": r.step, "from": loads_dict(getattr(r.set_load, "from")),
                "target": loads_dict(r.set_load.target), "ramp_steps": r.set_load.ramp_steps}

    def start_run(self, steps: Optional[int] = None, duration: Optional[float] = None,
                  until: Optional[Union[ConditionSpec, Iterable[ConditionSpec]]] = None,
                  max_duration: Optional[float] = None, continued: bool = False) -> dict:
        """Starts a run and returns at once: {run_id, start_step, max_steps}.

        steps [steps] or duration [t0], and/or until: a condition or a list
        (any one ends the run) — "failure", "arrest", "steady_state",
        ("velocity_above", v), ("velocity_below", v), ("dilation_above", d) or
        condition(...). max_duration [t0] caps a run given only conditions.
        continued: another Run will continue this one (a client stepping in
        chunks), so the run file shows one run_started/run_finished pair for
        all the chunks; a run ended by anything but its bound closes anyway.
        """
        if until is None:
            conditions = []
        elif isinstance(until, (str, dict, pb.Condition)) or (
                isinstance(until, tuple) and until and isinstance(until[0], str)):
            conditions = [_to_condition(until)]
        else:
            conditions = [_to_condition(c) for c in until]
        r = self.request(run=pb.RunRequest(steps=int(steps or 0), duration=float(duration or 0.0),
                                           until=conditions, max_duration=float(max_duration or 0.0),
                                           continued=bool(continued)))
        return {"run_id": r.run.run_id, "start_step": r.run.start_step,
                "max_steps": r.run.max_steps}

    def wait(self, run_id: int, timeout: Optional[float] = None, progress: bool = False,
             poll: float = 0.02, start_step: Optional[int] = None,
             max_steps: Optional[int] = None) -> RunResult:
        """Blocks until run `run_id` has finished (timeout [s] of wall time, None
        = forever; each poll still times out after the client timeout).
        progress: a tqdm bar on stderr, drawn to the steps the run took when it
        ends and left on its own line (start_step and max_steps, as start_run
        returned them, let it start at once and end exactly). A server that
        can (Info.capabilities "query.after_run") answers at the run's end
        itself; an older one is asked every `poll` s, growing to 0.2 s."""
        deadline = None if timeout is None else _time.monotonic() + timeout
        told = "query.after_run" in (self._info or self.info()).capabilities
        bar = None
        if progress and max_steps:
            bar = self._progress_bar(max_steps)
        try:
            while True:
                status = self._status_after(run_id, deadline, bar is not None or progress) if told \
                    else self.status()
                if status.last_finished >= run_id:
                    if bar is not None and start_step is not None:
                        bar.update(status.last_end_step - start_step - bar.n)
                    elif bar is not None and status.last_reason in ("steps", "duration"):
                        bar.update(bar.total - bar.n)
                    return RunResult(run_id, start_step if start_step is not None else -1,
                                     status.last_end_step, status.last_reason)
                if progress and bar is None and status.run_id == run_id:
                    bar = self._progress_bar(status.max_steps)
                if bar is not None and status.run_id == run_id:
                    bar.update(status.steps_done - bar.n)
                if deadline is not None and _time.monotonic() > deadline:
                    raise ServerTimeout(f"run {run_id} still going after {timeout:g} s")
                if not told:
                    _time.sleep(poll)
                    poll = min(poll * 1.5, 0.2)
        finally:
            if bar is not None:
                bar.close()

    #: How long the server may hold a Query for a run's end [s]: well within
    #: its limit of 60 s, and short enough for a progress bar to move.
    _WAIT_FOR_END = 20.0
    _WAIT_FOR_END_WITH_BAR = 0.2

    def _status_after(self, run_id: int, deadline: Optional[float], drawing: bool) -> RunStatus:
        """The run status once run `run_id` has ended, or as it stands when
        the server's wait (at most until `deadline`, or one bar update) ran out."""
        wait = self._WAIT_FOR_END_WITH_BAR if drawing else self._WAIT_FOR_END
        if deadline is not None:
            wait = min(wait, max(deadline - _time.monotonic(), 0.001))
        wait_ms = max(1, int(wait * 1000))
        # The reply comes after the wait at the latest: the client timeout
        # counts from there.
        reply_timeout = None if self.timeout is None else self.timeout + wait_ms / 1000
        r = self.request(timeout=reply_timeout,
                         query=pb.QueryRequest(after_run=run_id, wait_ms=wait_ms))
        return RunStatus.from_proto(r.query.status)

    @staticmethod
    def _progress_bar(total: int):
        from tqdm import tqdm

        return tqdm(total=total, unit="step", leave=True)

    def run(self, steps: Optional[int] = None, duration: Optional[float] = None,
            until=None, timeout: Optional[float] = None, max_duration: Optional[float] = None,
            progress: bool = False, continued: bool = False) -> RunResult:
        """Runs and blocks until the run ends (see start_run for the arguments;
        timeout [s] of wall time, None = no limit; progress: a tqdm bar)."""
        started = self.start_run(steps, duration, until, max_duration, continued)
        result = self.wait(started["run_id"], timeout=timeout, progress=progress,
                           start_step=started["start_step"], max_steps=started["max_steps"])
        return RunResult(result.run_id, started["start_step"], result.end_step, result.reason)

    def status(self) -> RunStatus:
        """State of the current (or last) run."""
        return RunStatus.from_proto(self.request(query=pb.QueryRequest()).query.status)

    def pause(self) -> RunStatus:
        """Holds the current run at the next step boundary."""
        return RunStatus.from_proto(self.request(pause=pb.PauseRequest()).status)

    def resume(self) -> RunStatus:
        return RunStatus.from_proto(self.request(resume=pb.ResumeRequest()).status)

    def stop(self) -> RunStatus:
        """Ends the current run (reason "stopped")."""
        return RunStatus.from_proto(self.request(stop=pb.StopRequest()).status)

    def query(self, profile_bins: int = 0) -> State:
        """Observables now (State, nondimensional; State.si(units) for SI).
        profile_bins > 0 also returns depth profiles (State.profiles).
        state_hash is given while the layer stands still (no run, or paused)
        and is 0 while a run steps: hashing costs more than ten steps. The
        reply is of a step boundary after the request, and shows every
        command sent before it. While a run steps the server paces the
        states it answers from (300 µs for each Query the last one
        answered), so a flood of Queries waits for its replies rather than
        slowing the run; frames, from stream(), are the way to watch closely."""
        r = self.request(query=pb.QueryRequest(profile_bins=profile_bins))
        q = r.query
        profiles = profiles_to_arrays(q.profiles) if profile_bins > 0 else None
        return State.from_observables(q.observables, state_hash=q.state_hash,
                                      frames_dropped=q.frames_dropped,
                                      status=RunStatus.from_proto(q.status), profiles=profiles)

    def profiles(self, bins: int = 20) -> Dict[str, np.ndarray]:
        """Depth profiles in `bins` z bins: z [d̄] above the bottom wall face,
        velocity_x [d̄/t0], shear_rate [1/t0], porosity [1]; in a wet scene
        also pressure [E] (excess pore pressure at the bin centres)."""
        return self.query(profile_bins=bins).profiles

    def pressure_grid(self) -> Optional[Dict[str, Any]]:
        """The pore-pressure grid of a wet scene, or None for a dry one:
        pressure [E] as an (nz, nx) array, row 0 at the bottom wall face,
        the model's porosity [1] (3D, as its storage sees it) and
        permeability [d̄²] on the same nodes,
        the node spacings dx, dz [d̄], z0, the z of row 0 [d̄] (grain
        coordinates), and row_z, each row's height above row 0 [d̄] (on a
        cell grid, the default, rows 1 … nz−1 are cell centres)."""
        q = self.request(query=pb.QueryRequest(pressure=True)).query
        if not q.HasField("pressure") or not q.pressure.nx:
            return None
        g = q.pressure
        return {"pressure": np.asarray(g.pressure, dtype=float).reshape(g.nz, g.nx),
                "porosity": np.asarray(g.porosity, dtype=float).reshape(g.nz, g.nx),
                "permeability": np.asarray(g.permeability, dtype=float).reshape(g.nz, g.nx),
                "dx": g.spacing, "dz": g.spacing_z, "z0": g.z0, "row_z": np.asarray(g.row_z, dtype=float),
                "step": q.observables.step}

    def snapshot(self, record: bool = False) -> Dict[str, np.ndarray]:
        """Grain arrays ordered by grain id: id, kind (0 interior, 1 bottom wall,
        2 top wall), x, z, radius [d̄], vx, vz [d̄/t0], theta [rad], omega
        [rad/t0]; plus step and box_length [d̄]; and the touching pairs:
        contact_i, contact_j (grain ids, i.e. positions in these arrays),
        contact_normal_force, contact_tangential_force [E·d̄²]. record: also
        store the grain arrays in the run file."""
        r = self.request(snapshot=pb.SnapshotRequest(record=record))
        s = r.snapshot
        out = {"id": np.asarray(s.id, dtype=np.int32), "kind": np.asarray(s.kind, dtype=np.int32)}
        for name in ("x", "z", "vx", "vz", "theta", "omega", "radius"):
            out[name] = np.asarray(getattr(s, name), dtype=float)
        out["step"] = r.step
        out["box_length"] = s.box_length
        out["contact_i"] = np.asarray(s.contact_i, dtype=np.int32)
        out["contact_j"] = np.asarray(s.contact_j, dtype=np.int32)
        out["contact_normal_force"] = np.asarray(s.contact_normal_force, dtype=float)
        out["contact_tangential_force"] = np.asarray(s.contact_tangential_force, dtype=float)
        return out

    def checkpoint(self, path: Union[str, os.PathLike]) -> int:
        """Writes the whole state to `path`, a name inside the server's data
        directory (its --data-dir, by default the run file's folder; e.g.
        "a.state" or "runs/a.state"); returns its state hash. Absolute paths,
        '..' and symlinks leading out are refused (ServerError invalid_path)."""
        return self.request(checkpoint=pb.CheckpointRequest(path=os.fspath(path))).checkpoint.state_hash

    def restore(self, path: Union[str, os.PathLike]) -> int:
        """Replaces the state by a checkpoint's, `path` named as for
        checkpoint(); ends any run. Returns the state hash."""
        return self.request(restore=pb.RestoreRequest(path=os.fspath(path))).restore.state_hash

    def set_stream(self, every: Optional[int] = None, record_every: Optional[int] = None,
                   profile_every: Optional[int] = None, profile_bins: Optional[int] = None,
                   profiles: Optional[bool] = None, slip_velocity: Optional[float] = None,
                   contacts: Optional[bool] = None, snapshot_every: Optional[int] = None) -> dict:
        """Diagnostics cadence [steps] (every: PUB frames; record_every: run-file
        series; profile_every: run-file profiles, -1 never), profile bins, whether
        frames carry profiles, whether they carry the coordination (`contacts`:
        about half a step's work per frame; NaN in frames without it; run-file
        rows and queries always have it), slip-event threshold [d̄/t0],
        recorded snapshots (snapshot_every [steps], 0 never; at least
        max(100, grains/4)). None = unchanged."""
        fields = []
        if profiles is not None or contacts is not None:
            now = set(self.request(stream=pb.StreamRequest()).stream.fields)
            for name, wanted in (("contacts", contacts), ("profiles", profiles)):
                if wanted is not None:
                    now = now | {name} if wanted else now - {name}
            fields = ["observables"] + [n for n in ("contacts", "profiles") if n in now]
        request = pb.StreamRequest(
            every=every or 0, record_every=record_every or 0, profile_every=profile_every or 0,
            profile_bins=profile_bins or 0, fields=fields, slip_velocity=slip_velocity or 0.0)
        if snapshot_every is not None:  # a field with presence: 0 is "never", not "unchanged"
            request.snapshot_every = snapshot_every
        s = self.request(stream=request).stream
        return {"every": s.every, "record_every": s.record_every, "profile_every": s.profile_every,
                "profile_bins": s.profile_bins, "fields": list(s.fields),
                "slip_velocity": s.slip_velocity, "snapshot_every": s.snapshot_every}

    def shutdown(self) -> int:
        """Stops the server cleanly (run file flushed and closed); returns the last step."""
        return self.request(shutdown=pb.ShutdownRequest()).step

    # ------------------------------------------------------------ diagnostics
    def stream(self, events: bool = False, frames: bool = True,
               timeout: Optional[float] = -1.0) -> Iterator[Union[Frame, Event]]:
        """Iterates over diagnostics as they are published: Frame objects and,
        with events=True, Event objects. Raises ServerTimeout after `timeout`
        seconds without a message (default: the client timeout; None: wait
        forever). Frames published before the subscription took are not seen."""
        if timeout == -1.0:
            timeout = self.timeout
        endpoint = (self._info or self.info()).pub_endpoint
        socket = self._context.socket(zmq.SUB)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.RCVHWM, 100000)
        if self._keys is not None:
            make_curve_client(socket, self._keys)
        if frames:
            socket.setsockopt(zmq.SUBSCRIBE, b"frame")
        if events:
            socket.setsockopt(zmq.SUBSCRIBE, b"event")
        socket.connect(endpoint)
        try:
            while True:
                if not socket.poll(None if timeout is None else int(timeout * 1000) + 1):
                    raise ServerTimeout(f"no diagnostics from {endpoint} within {timeout:g} s")
                topic, payload = socket.recv_multipart()
                if topic == b"frame":
                    f = pb.Frame()
                    f.ParseFromString(payload)
                    profiles = profiles_to_arrays(f.profiles) if len(f.profiles.z) else None
                    yield Frame(f.seq, f.dropped, State.from_observables(f.observables), profiles)
                else:
                    e = pb.Event()
                    e.ParseFromString(payload)
                    yield Event(e.seq, e.step, e.time, e.kind, e.detail, e.value, e.run_id,
                                loads_dict(e.loads))
        finally:
            socket.close(linger=0)
