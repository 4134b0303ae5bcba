"""Between one gouge-server and any number of open pages.

Frames and events arrive on a SUB socket (zmq.asyncio) as fast as the server
publishes them; pages get one update at most UPDATES_PER_SECOND times a
second, carrying the frames since the last one (thinned evenly to at most
FRAMES_PER_UPDATE, the newest always kept, so the plots show the whole run)
and the events (all of them), so a browser never sees (or slows) the
server's cadence. Each page has its own outbox (gouge.dashboard.outbox), so
a page that reads slowly misses updates of its own and never delays another's.
Commands from the pages, the layer
snapshots and the traffic-light controller's load changes all go through one
Client on one worker thread: ZeroMQ sockets are not thread-safe, and one
queue keeps the commands in the order people gave them.
"""
from __future__ import annotations

import asyncio
import concurrent.futures
from dataclasses import asdict
from typing import Any, Dict, List, Optional, Set

import numpy as np
import zmq
import zmq.asyncio

from gouge.client import Client
from gouge.dashboard.outbox import PageOutbox
from gouge.errors import GougeError, ServerError
from gouge.keys import KeySpec, load_client_keys, make_curve_client
from gouge.protocols.controllers import TrafficLight
from gouge.types import State, loads_dict
from gouge.wire import pb

UPDATES_PER_SECOND = 10
FRAMES_PER_UPDATE = 40     # frames since the last update, evenly thinned to at most this many
SNAPSHOT_SECONDS = 3.0     # the layer view (snapshot, and the pressure grid) refreshed this often
STATUS_SECONDS = 1.0       # run status (idle, running, paused) polled this often
MAX_CHAIN_CONTACTS = 4000  # strongest contacts drawn as force chains
FRAME_FIELDS = ("step", "time", "tau", "sigma_n", "p_inj", "mu", "velocity", "slip", "dilation",
                "porosity", "coordination", "mean_pressure", "top_pressure")


def frame_message(state: State, seq: int) -> Dict[str, Any]:
    """The values a page plots, nondimensional (the page converts with the units it got)."""
    return {"seq": seq, **{name: getattr(state, name) for name in FRAME_FIELDS}}


def snapshot_message(snap: Dict[str, np.ndarray]) -> Dict[str, Any]:
    """Grains (x, z, radius [d̄], vx [d̄/t0], kind) and the strongest contacts
    (pairs of grain indices, normal force [E·d̄²]), rounded for the wire."""
    force = snap["contact_normal_force"]
    strongest = np.argsort(force)[::-1][:MAX_CHAIN_CONTACTS]
    return {"step": int(snap["step"]), "box_length": float(snap["box_length"]),
            "x": np.round(snap["x"], 3).tolist(), "z": np.round(snap["z"], 3).tolist(),
            "r": np.round(snap["radius"], 3).tolist(), "vx": snap["vx"].astype(np.float32).tolist(),
            "kind": snap["kind"].tolist(),
            "ci": snap["contact_i"][strongest].tolist(), "cj": snap["contact_j"][strongest].tolist(),
            "cf": force[strongest].astype(np.float32).tolist()}


def pressure_message(grid: Optional[Dict[str, Any]]) -> Optional[Dict[str, Any]]:
    """The pore-pressure grid for colouring grains: values [E] row by row
    (row 0 at z0 [d̄]), spacings dx, dz [d̄]."""
    if grid is None:
        return None
    p = grid["pressure"]
    return {"nx": int(p.shape[1]), "nz": int(p.shape[0]), "dx": grid["dx"], "dz": grid["dz"],
            "z0": grid["z0"], "values": p.astype(np.float32).ravel().tolist()}


def thin(frames: List[Dict[str, Any]], at_most: int) -> List[Dict[str, Any]]:
    """Every k-th frame so that at most `at_most` remain, the newest included."""
    if len(frames) <= at_most:
        return frames
    step = -(-len(frames) // at_most)
    return frames[::-1][::step][::-1]


def error_message(e: Exception) -> Dict[str, str]:
    if isinstance(e, ServerError):
        return {"field": e.field, "value": e.value, "allowed": e.allowed, "message": str(e)}
    return {"field": "", "value": "", "allowed": "", "message": str(e)}


class Bridge:
    """Owns the subscription, the command client and the open pages' outboxes
    (the web layer adds and removes them)."""

    def __init__(self, endpoint: str, timeout: Optional[float] = 10.0, keys: Optional[KeySpec] = None):
        self.endpoint = endpoint
        self._worker = concurrent.futures.ThreadPoolExecutor(max_workers=1,
                                                             thread_name_prefix="gouge-commands")
        self._client: Optional[Client] = None
        self._timeout = timeout
        self._keys = None if keys is None else load_client_keys(keys)
        self.may_steer = False
        self.info = self._call(self._connect)
        #: The loads the server holds now [E] (tau, sigma_n, p_inj).
        self.loads: Dict[str, float] = dict(self.info.loads)
        self._loads_sent: Dict[str, float] = {}
        self.pages: Set[PageOutbox] = set()
        self.frames_in = 0
        self._frames: List[Dict[str, Any]] = []
        self._events: List[Dict[str, Any]] = []
        self.recent_events: List[Dict[str, Any]] = []
        self.status: Dict[str, Any] = {}
        self._status_sent: Dict[str, Any] = {}
        self.traffic: Optional[TrafficLight] = None
        self._traffic_busy = False
        self._tasks: List[asyncio.Task] = []
        self._context = zmq.asyncio.Context()

    # ------------------------------------------------------------ worker thread
    def _connect(self):
        self._client = Client(self.endpoint, timeout=self._timeout, keys=self._keys)
        info = self._client.info()
        self.may_steer = self._client.may_steer()
        return info

    def _current_loads(self) -> Dict[str, float]:
        state = self._client.query()
        return {"tau": state.tau, "sigma_n": state.sigma_n, "p_inj": state.p_inj}

    def _call(self, function, *args, **kwargs):
        return self._worker.submit(function, *args, **kwargs).result()

    async def run_in_worker(self, function, *args, **kwargs):
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self._worker, lambda: function(*args, **kwargs))

    async def hello(self) -> Dict[str, Any]:
        """The first message to a page: what it shows before any frame, with
        the loads read from the server as the page opens."""
        try:
            self.loads = await self.run_in_worker(self._current_loads)
        except GougeError:
            pass  # the last loads known; the status poll says the server is unreachable
        i = self.info
        return {"type": "hello", "scene": i.scene_name, "wet": i.wet, "dt": i.dt,
                "units": asdict(i.units), "loads": self.loads, "endpoint": self.endpoint,
                "grains": i.grains, "updates_per_second": UPDATES_PER_SECOND,
                "events": self.recent_events[-100:], "status": self.status,
                "traffic": self._traffic_state(), "may_steer": self.may_steer}

    # ------------------------------------------------------------ lifecycle
    async def start(self):
        self._tasks = [asyncio.create_task(coroutine) for coroutine in
                       (self._pump(), self._broadcast(), self._snapshots(), self._poll_status())]

    async def stop(self):
        for t in self._tasks:
            t.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        if self._client is not None:
            await self.run_in_worker(self._client.close)
        self._worker.shutdown(wait=True)
        self._context.destroy(linger=0)

    # ------------------------------------------------------------ PUB -> pages
    async def _pump(self):
        socket = self._context.socket(zmq.SUB)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.RCVHWM, 100000)
        if self._keys is not None:
            make_curve_client(socket, self._keys)
        for topic in (b"frame", b"event"):
            socket.setsockopt(zmq.SUBSCRIBE, topic)
        socket.connect(self.info.pub_endpoint)
        try:
            while True:
                topic, payload = await socket.recv_multipart()
                if topic == b"frame":
                    f = pb.Frame()
                    f.ParseFromString(payload)
                    state = State.from_observables(f.observables)
                    self.frames_in += 1
                    self._frames.append(frame_message(state, f.seq))
                    if len(self._frames) > 20 * FRAMES_PER_UPDATE:  # no page is reading
                        self._frames = thin(self._frames, FRAMES_PER_UPDATE)
                    if self.traffic is not None:
                        self._drive_traffic_light(state)
                else:
                    e = pb.Event()
                    e.ParseFromString(payload)
                    event = {"seq": e.seq, "step": e.step, "time": e.time, "kind": e.kind,
                             "detail": e.detail, "value": e.value, "run_id": e.run_id,
                             "loads": loads_dict(e.loads)}
                    self._events.append(event)
                    self.recent_events = (self.recent_events + [event])[-500:]
                    if e.kind == "load_changed" and event["loads"]:
                        # The loads as the change took effect, whichever client made it
                        # (a ramp's then go on moving: the status poll follows them).
                        self.loads = {k: event["loads"][k] for k in ("tau", "sigma_n", "p_inj")
                                      if k in event["loads"]} or self.loads
        finally:
            socket.close(linger=0)

    async def _broadcast(self):
        while True:
            await asyncio.sleep(1.0 / UPDATES_PER_SECOND)
            # A new run status goes out even without frames: a paused or
            # finished run publishes none, and the page would go on saying
            # "running".
            if not self.pages or not (self._frames or self._events
                                      or self.status != self._status_sent
                                      or self.loads != self._loads_sent):
                continue
            message = {"type": "update", "frames": thin(self._frames, FRAMES_PER_UPDATE),
                       "events": self._events, "frames_in": self.frames_in,
                       "traffic": self._traffic_state(), "status": self.status,
                       "loads": self.loads}
            self._frames, self._events = [], []
            self._status_sent, self._loads_sent = self.status, self.loads
            self.to_pages(message)

    def to_pages(self, message: Dict[str, Any]):
        """Never waits: each page's outbox writes (or drops) on its own."""
        for page in self.pages:
            page.offer(message)

    async def _snapshots(self):
        while True:
            if self.pages:
                try:
                    snap = await self.run_in_worker(self._client.snapshot)
                    message = {"type": "snapshot", **snapshot_message(snap)}
                    if self.info.wet:
                        grid = await self.run_in_worker(self._client.pressure_grid)
                        message["pressure"] = pressure_message(grid)
                    self.to_pages(message)
                except GougeError:
                    pass
            await asyncio.sleep(SNAPSHOT_SECONDS)

    async def _poll_status(self):
        while True:
            if self.pages:
                try:
                    state = await self.run_in_worker(self._client.query)
                    self.status = asdict(state.status)
                    # Between runs no frame says what the loads are: without
                    # this a shut-in while idle would leave the page behind.
                    self.loads = {"tau": state.tau, "sigma_n": state.sigma_n, "p_inj": state.p_inj}
                except GougeError:
                    self.status = {"state": "unreachable"}
            await asyncio.sleep(STATUS_SECONDS)

    # ------------------------------------------------------------ pages -> server
    async def command(self, op: str, args: Dict[str, Any]) -> Dict[str, Any]:
        """One control of the page: returns {"ok": True, "result": ...} or
        {"ok": False, "error": {field, value, allowed, message}}."""
        try:
            return {"ok": True, "result": await self._dispatch(op, args or {})}
        except (GougeError, ValueError, TypeError) as e:
            return {"ok": False, "error": error_message(e)}

    async def _dispatch(self, op: str, a: Dict[str, Any]):
        c = self._client
        if not self.may_steer:
            raise ValueError(f"{op}: this dashboard's key may only observe; controls need a key "
                             "with role steer (`python -m gouge keygen NAME --server-keys KEYS "
                             "--role steer`)")
        if op == "set_load":
            # Only what the person changed: a field they left alone is not
            # sent (it would set a load back to what the page last showed).
            loads = {k: float(a[k]) for k in ("tau", "sigma_n", "p_inj") if a.get(k) is not None}
            if not loads:
                raise ValueError("set_load: nothing to change; allowed one or more of tau, "
                                 "sigma_n, p_inj")
            ramp = float(a["ramp"]) if a.get("ramp") else None
            return await self.run_in_worker(c.set_load, ramp=ramp, **loads)
        if op == "run":
            duration = float(a["duration"])
            return await self.run_in_worker(c.start_run, None, duration)
        if op in ("pause", "resume", "stop"):
            return asdict(await self.run_in_worker(getattr(c, op)))
        if op == "shut_in":
            # Shutting in also switches a running controller off: it would
            # otherwise raise the pressure again at its next frame.
            self.traffic = None
            return await self.run_in_worker(c.set_load, p_inj=float(a["background"]))
        if op == "traffic_light":
            if not a.get("on"):
                self.traffic = None
                return self._traffic_state()
            values = {k: float(a[k]) for k in ("amber", "red", "background", "rise_rate", "p_max")}
            if not 0 < values["amber"] < values["red"]:
                raise ValueError(f"traffic light: amber = {values['amber']:g} and red = "
                                 f"{values['red']:g} d̄/t0: allowed 0 < amber < red")
            if not 0 <= values["background"] <= values["p_max"]:
                raise ValueError(f"traffic light: background = {values['background']:g} E and "
                                 f"p_max = {values['p_max']:g} E: allowed 0 ≤ background ≤ p_max")
            self.traffic = TrafficLight(**values)
            return self._traffic_state()
        raise ValueError(f"unknown control {op!r}; allowed set_load, run, pause, resume, stop, "
                         "shut_in, traffic_light")

    # ------------------------------------------------------------ traffic light
    def _traffic_state(self):
        t = self.traffic
        if t is None:
            return {"on": False}
        return {"on": True, "state": t.state, "amber": t.amber, "red": t.red,
                "background": t.background}

    def _drive_traffic_light(self, state: State):
        """Frame by frame, as they arrive (not lockstep: the run goes on while
        the load change travels, as it would for a person). At most one load
        change in flight, so a fast frame rate cannot queue up commands."""
        loads = self.traffic(state)
        if not loads or self._traffic_busy:
            return
        self._traffic_busy = True

        def apply():
            try:
                self._client.set_load(**loads)
            except GougeError as e:
                self._events.append({"kind": "controller_error", "detail": str(e), "step": state.step,
                                     "time": state.time, "value": 0.0})
            finally:
                self._traffic_busy = False

        self._worker.submit(apply)
