"""Verbs that drive a running server: info, query, set-load, run, pause,
resume, stop, snapshot, checkpoint, restore, stream, set-stream, shutdown, and
serve (which starts one).

Values a person types may carry a unit (``--p-inj 3.2MPa``, ``--duration
10ms``); without one they are nondimensional (E, t0, d̄/t0, d̄), as in the
protocol. Outputs give both.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict
from pathlib import Path

from gouge import quantities
from gouge.cli.registry import DEFAULT_ENDPOINT, arg, command, connect, print_json, timeout_of
from gouge.errors import GougeError, ServerError

# Conditions and the kind of their threshold; None: the threshold is optional.
_CONDITIONS = {"velocity_above": ("velocity", True), "velocity_below": ("velocity", True),
               "dilation_above": ("length", True), "failure": ("velocity", False),
               "arrest": ("velocity", False), "steady_state": ("number", False)}
# A run shorter than this many steps given as a bare number is probably a
# number meant in seconds: say what it was read as.
_FEW_STEPS = 100


def _loads_with_units(loads: dict, units) -> dict:
    return {k: {"E": v, "Pa": v * units.stress_pa} for k, v in loads.items()}


@command("info", "versions, scene, units (nondimensional and SI), capabilities")
def cmd_info(args):
    with connect(args) as c:
        info = asdict(c.info())
    # The scene as the JSON object it is, not a string of JSON inside JSON.
    info = {**{k: v for k, v in info.items() if k != "scene_json"},
            "scene": json.loads(info["scene_json"])} if info["scene_json"] else info
    print_json(info)


@command("query", "observables now (nondimensional; --si adds SI beside each value)",
         [arg("--profile-bins", type=int, default=0, help="include depth profiles"),
          arg("--si", action="store_true",
              help="print every value twice, nondimensional and SI, each with its unit")])
def cmd_query(args):
    with connect(args) as c:
        state = c.query(profile_bins=args.profile_bins)
        d = state.with_units(c.info().units) if args.si else asdict(state)
        if state.profiles is not None:
            d["profiles"] = {k: v.tolist() for k, v in state.profiles.items()}
        if args.si and state.status is not None:
            d["status"] = asdict(state.status)
        print_json(d)


def _stress(field):
    return lambda text: _typed(text, "stress", field)


def _time(field):
    return lambda text: _typed(text, "time", field)


def _typed(text, kind, field):
    try:
        return quantities.parse(text, kind, field)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


_SI_HINT = ("numbers without a unit are read in units of E (here 1 E = {E:g} Pa); "
            "SI values need their unit, e.g. --tau 2MPa")


@command("set-load", "change tau, sigma_n, p_inj at the next step boundary "
                     "(numbers in E, or with a unit: 3.2MPa)",
         [arg("--tau", type=_stress("--tau"), help="[E] or with a unit (Pa, kPa, MPa, GPa, bar)"),
          arg("--sigma-n", type=_stress("--sigma-n"), help="[E] or with a unit"),
          arg("--p-inj", type=_stress("--p-inj"), help="[E] or with a unit"),
          arg("--ramp", type=_time("--ramp"), help="ramp duration [t0] or with a unit (s, ms, ...)")])
def cmd_set_load(args):
    given = {k: getattr(args, k) for k in ("tau", "sigma_n", "p_inj", "ramp")}
    with connect(args) as c:
        units = c.info().units
        values = {k: q.to_nondimensional(units) if q is not None else None for k, q in given.items()}
        try:
            change = c.set_load(**values)
        except ServerError as e:
            name = e.field.rpartition(".")[2]
            if given.get(name) is not None and not given[name].has_si_unit:
                raise GougeError(f"{e} ({_SI_HINT.format(E=units.stress_pa)})") from None
            raise
        change["from"] = _loads_with_units(change["from"], units)
        change["target"] = _loads_with_units(change["target"], units)
        change["ramp"] = {"steps": change.pop("ramp_steps"),
                          "t0": (values["ramp"] or 0.0), "s": (values["ramp"] or 0.0) * units.time_s}
        print_json(change)


def _condition(text):
    """``kind`` or ``kind:threshold`` (threshold with or without a unit)."""
    kind, _, threshold = text.partition(":")
    if kind not in _CONDITIONS:
        raise argparse.ArgumentTypeError(
            f"--until = {text!r}: unknown condition {kind!r}; allowed {', '.join(_CONDITIONS)}")
    unit_kind, needed = _CONDITIONS[kind]
    if needed and not threshold:
        raise argparse.ArgumentTypeError(
            f"--until = {text!r}: {kind} needs a threshold, e.g. {kind}:1e-3 "
            f"([{ 'd̄/t0' if unit_kind == 'velocity' else 'd̄'}] or with a unit)")
    if not threshold:
        return kind, None
    if unit_kind == "number":
        try:
            return kind, float(threshold)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--until = {text!r}: the steady-state tolerance must be a number (relative, e.g. 0.02)"
            ) from None
    return kind, _typed(threshold, unit_kind, f"--until {kind}")


def _check_duration(name, quantity, value, dt, units):
    """Refuses a duration shorter than one step; notes a bare one of few steps."""
    if quantity is None:
        return
    if value < dt:
        raise GougeError(
            f"run {name} = {quantity.text} is {quantities.describe(value, 'time', units)}, "
            f"shorter than one time step dt = {quantities.describe(dt, 'time', units)}; "
            "a number without a unit is in t0 (for seconds write e.g. 0.01s); allowed ≥ dt")
    if not quantity.has_si_unit and value / dt < _FEW_STEPS:
        print(f"gouge: note: run {name} {quantity.text} read as "
              f"{quantities.describe(value, 'time', units)} = {int(value / dt + 0.999)} steps "
              "(a number without a unit is in t0)", file=sys.stderr)


@command("run", "run N steps, a duration or until a condition; waits for the end",
         [arg("--steps", type=int, help="[steps]"),
          arg("--duration", type=_time("--duration"), help="[t0] or with a unit (s, ms, us, ...)"),
          arg("--until", action="append", type=_condition,
              help="failure, arrest, steady_state, velocity_above:V, velocity_below:V, "
                   "dilation_above:D (repeatable; V in d̄/t0 or e.g. 1mm/s, D in d̄ or e.g. 0.1mm)"),
          arg("--max-duration", type=_time("--max-duration"), help="cap for --until [t0] or with a unit"),
          arg("--no-wait", action="store_true"), arg("--progress", action="store_true")])
def cmd_run(args):
    with connect(args) as c:
        info = c.info()
        units = info.units
        until = [(kind, 0.0 if q is None else q if isinstance(q, float) else q.to_nondimensional(units))
                 for kind, q in (args.until or [])]
        duration = args.duration.to_nondimensional(units) if args.duration else None
        max_duration = args.max_duration.to_nondimensional(units) if args.max_duration else None
        _check_duration("--duration", args.duration, duration, info.dt, units)
        _check_duration("--max-duration", args.max_duration, max_duration, info.dt, units)
        if args.no_wait:
            print_json(c.start_run(args.steps, duration, until or None, max_duration))
            return
        r = c.run(args.steps, duration, until or None, timeout=None, max_duration=max_duration,
                  progress=args.progress)
        steps = r.end_step - r.start_step
        print_json({**asdict(r), "duration": {"steps": steps, "t0": steps * info.dt,
                                              "s": steps * info.dt * units.time_s}})


@command("pause", "hold the current run")
def cmd_pause(args):
    with connect(args) as c:
        print_json(c.pause())


@command("resume", "continue a paused run")
def cmd_resume(args):
    with connect(args) as c:
        print_json(c.resume())


@command("stop", "end the current run")
def cmd_stop(args):
    with connect(args) as c:
        print_json(c.stop())


@command("snapshot", "grain arrays (saved as .npz)",
         [arg("output", help="file.npz"), arg("--record", action="store_true",
                                              help="also store it in the run file")])
def cmd_snapshot(args):
    import numpy as np

    folder = Path(args.output).resolve().parent
    if not folder.is_dir():
        raise GougeError(f"snapshot output = {args.output!r}: folder {str(folder)!r} does not exist; "
                         "allowed a file in an existing folder")
    with connect(args) as c:
        s = c.snapshot(record=args.record)
        np.savez(args.output, **s)
    print(f"wrote {args.output}: {len(s['id'])} grains, {len(s['contact_i'])} contacts at step "
          f"{s['step']} (x, z, radius [d̄]; vx, vz [d̄/t0]; theta [rad]; omega [rad/t0]; "
          "contact forces [E·d̄²])")


def _state_file_command(args, kind: str, request_type: str) -> None:
    """Checkpoint or Restore of NAME; prints the name, state hash, step and time."""
    from gouge.wire import pb

    with connect(args) as c:
        reply = c.request(**{kind: getattr(pb, request_type)(path=os.fspath(args.path))})
        result, units = getattr(reply, kind), c.info().units
        print_json({"path": result.path or args.path, "state_hash": f"{result.state_hash:016x}",
                    "step": reply.step, "time": {"t0": reply.time, "s": reply.time * units.time_s}})


@command("checkpoint", "write the whole state to NAME in the server's data directory",
         [arg("path", metavar="NAME")])
def cmd_checkpoint(args):
    _state_file_command(args, "checkpoint", "CheckpointRequest")


@command("restore", "replace the state by checkpoint NAME in the server's data directory (ends any run)",
         [arg("path", metavar="NAME")])
def cmd_restore(args):
    _state_file_command(args, "restore", "RestoreRequest")


@command("stream", "print diagnostics frames (and events) as JSON lines; ends after --count "
                   "messages or --timeout seconds without one",
         [arg("--every", type=int, default=0,
              help="print a frame only every this many steps [steps] (this viewer only; the "
                   "server's frame cadence is `set-stream --every`)"),
          arg("--events", action="store_true", help="events too (run started/finished, slip, ...)"),
          arg("--events-only", action="store_true", help="events and no frames"),
          arg("--count", type=int, default=0, help="stop after this many messages (0: no limit)")])
def cmd_stream(args):
    """Exit 0 once it printed what came (a quiet spell then ends it); 1 when
    nothing came at all, with why."""
    from gouge.errors import ServerTimeout

    silence = timeout_of(args)
    last_step = None
    printed = 0
    with connect(args) as c:
        try:
            for item in c.stream(events=args.events or args.events_only, frames=not args.events_only,
                                 timeout=silence):
                step = item.state.step if hasattr(item, "state") else None
                if step is not None and args.every and last_step is not None \
                        and step - last_step < args.every:
                    continue
                if step is not None:
                    last_step = step
                print(json.dumps(asdict(item), default=lambda v: v.tolist() if hasattr(v, "tolist")
                                 else str(v)), flush=True)
                printed += 1
                if args.count and printed >= args.count:
                    return 0
        except ServerTimeout:
            if printed:
                return 0
            print(f"gouge: nothing published within {silence:g} s: {_why_silent(c, args)}; "
                  "--timeout 0 waits for ever", file=sys.stderr)
            return 1


def _why_silent(c, args) -> str:
    """Why a stream saw nothing, from what the server says now."""
    status = c.status()
    wanted = "events" if args.events_only else "frames"
    if status.state == "idle":
        return (f"no run is going on and {wanted} are published only while one runs "
                "(`python -m gouge run ...`)")
    try:
        cadence = f"every {c.set_stream()['every']} steps"
    except GougeError:  # a role that may not ask
        cadence = "at the server's cadence"
    return (f"a run is {status.state} ({status.steps_done} of {status.max_steps} steps done) but "
            f"no {wanted} reached this client: frames go out {cadence} (`set-stream --every`) "
            f"on {c.info().pub_endpoint}, which must be reachable from here")


@command("set-stream", "server-wide diagnostics settings: frame cadence for every client, "
                       "run-file cadence, profiles, recorded snapshots, slip-event threshold",
         [arg("--every", type=int, help="publish a frame every N steps [steps] (all clients)"),
          arg("--record-every", type=int, help="run-file series every N steps [steps]"),
          arg("--profile-every", type=int, help="run-file profiles every N steps [steps], -1 never"),
          arg("--profile-bins", type=int, help="z bins of profiles"),
          arg("--profiles", action=argparse.BooleanOptionalAction, help="frames carry depth profiles"),
          arg("--slip-velocity", type=float, help="slip-event threshold [d̄/t0]"),
          arg("--snapshot-every", type=int,
              help="record a snapshot (run file and its XDMF) every N steps [steps], 0 never; "
                   "at least max(100, grains/4)")])
def cmd_set_stream(args):
    with connect(args) as c:
        print_json(c.set_stream(every=args.every, record_every=args.record_every,
                                profile_every=args.profile_every, profile_bins=args.profile_bins,
                                profiles=args.profiles, slip_velocity=args.slip_velocity,
                                snapshot_every=args.snapshot_every))


@command("shutdown", "stop the server cleanly")
def cmd_shutdown(args):
    with connect(args) as c:
        print(f"server stopped at step {c.shutdown()}")


@command("serve", "start gouge-server in the foreground (on " + DEFAULT_ENDPOINT +
         ", where the other verbs look by default)",
         [arg("--scene", required=True, help="built-in name (e.g. wet-1k) or scene JSON file"),
          arg("--run-file", help="HDF5 run file to record"),
          arg("--bind", default=DEFAULT_ENDPOINT, help="command socket (default %(default)s)"),
          arg("--cache", help="prepared packings (default: $GOUGE_CACHE, else cache/ beside the "
                              "server's bin/ folder, as Server() uses)"),
          arg("--data-dir", help="where checkpoint names live (default: the run file's folder)"),
          arg("--keys", help="server key directory (CURVE)"),
          arg("--allow-remote", action="store_true", help="bind a non-loopback address (needs --keys)")],
         server=False)
def cmd_serve(args):
    from gouge.server import default_cache_dir, find_server_binary

    binary = find_server_binary()
    cache = args.cache or str(default_cache_dir(binary))
    command_line = [str(binary), "--scene", args.scene, "--bind", args.bind, "--cache", cache]
    if args.run_file:
        command_line += ["--run-file", args.run_file]
    if args.data_dir:
        command_line += ["--data-dir", args.data_dir]
    if args.keys:
        command_line += ["--keys", args.keys]
    if args.allow_remote:
        command_line.append("--allow-remote")
    print(f"gouge: serving {args.scene} on {args.bind} (packings cached in {cache})", flush=True)
    # The server takes this process's place: a signal meant for `gouge serve`
    # (Ctrl-C, a service manager's SIGTERM) reaches the server itself, which
    # shuts down cleanly, where a child would be left running without it.
    os.execv(str(binary), command_line)
