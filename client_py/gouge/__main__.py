"""Command line: ``python -m gouge COMMAND [options]`` (see --help).

Each subcommand is one function registered with @command; adding one means
writing one function. Functions receive the parsed arguments and return an
exit status (None = 0). Commands that talk to a server get ``--endpoint``
and ``--timeout`` and a connected client via ``connect(args)``.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from typing import Callable, Dict, List, Tuple

COMMANDS: Dict[str, Tuple[Callable, str, List[Tuple[tuple, dict]], bool]] = {}


def arg(*flags, **options):
    """One argparse argument of a subcommand."""
    return flags, options


def command(name: str, help: str, args=(), server: bool = True):
    """Registers the decorated function as subcommand `name`. server=True adds
    --endpoint/--timeout."""

    def register(function):
        COMMANDS[name] = (function, help, list(args), server)
        return function

    return register


def connect(args):
    from gouge.client import Client

    return Client(args.endpoint, timeout=args.timeout, keys=args.keys)


def _print(value):
    if hasattr(value, "__dataclass_fields__"):
        value = asdict(value)
    print(json.dumps(value, indent=2, default=str))


@command("info", "versions, scene, units (nondimensional and SI), capabilities")
def cmd_info(args):
    with connect(args) as c:
        _print(c.info())


@command("query", "observables now (nondimensional; --si for SI)",
         [arg("--profile-bins", type=int, default=0, help="include depth profiles"),
          arg("--si", action="store_true", help="convert to SI with the scene's units")])
def cmd_query(args):
    with connect(args) as c:
        state = c.query(profile_bins=args.profile_bins)
        if args.si:
            _print(state.si(c.info().units))
        else:
            d = asdict(state)
            if state.profiles is not None:
                d["profiles"] = {k: v.tolist() for k, v in state.profiles.items()}
            _print(d)


@command("set-load", "change tau, sigma_n, p_inj [E] at the next step boundary",
         [arg("--tau", type=float), arg("--sigma-n", type=float), arg("--p-inj", type=float),
          arg("--ramp", type=float, help="ramp duration [t0]")])
def cmd_set_load(args):
    with connect(args) as c:
        _print(c.set_load(tau=args.tau, sigma_n=args.sigma_n, p_inj=args.p_inj, ramp=args.ramp))


@command("run", "run N steps, a duration [t0] or until a condition; waits for the end",
         [arg("--steps", type=int), arg("--duration", type=float, help="[t0]"),
          arg("--until", action="append",
              help="failure, arrest, steady_state, velocity_above:V, velocity_below:V, "
                   "dilation_above:D (repeatable)"),
          arg("--max-duration", type=float, help="cap for --until [t0]"),
          arg("--no-wait", action="store_true"), arg("--progress", action="store_true")])
def cmd_run(args):
    until = []
    for u in args.until or []:
        kind, _, threshold = u.partition(":")
        until.append((kind, float(threshold)) if threshold else kind)
    with connect(args) as c:
        if args.no_wait:
            _print(c.start_run(args.steps, args.duration, until or None, args.max_duration))
        else:
            _print(c.run(args.steps, args.duration, until or None, timeout=None,
                         max_duration=args.max_duration, progress=args.progress))


@command("pause", "hold the current run")
def cmd_pause(args):
    with connect(args) as c:
        _print(c.pause())


@command("resume", "continue a paused run")
def cmd_resume(args):
    with connect(args) as c:
        _print(c.resume())


@command("stop", "end the current run")
def cmd_stop(args):
    with connect(args) as c:
        _print(c.stop())


@command("snapshot", "grain arrays (saved as .npz)",
         [arg("output", help="file.npz"), arg("--record", action="store_true",
                                              help="also store it in the run file")])
def cmd_snapshot(args):
    import numpy as np

    with connect(args) as c:
        np.savez(args.output, **c.snapshot(record=args.record))


@command("checkpoint", "write the whole state to NAME in the server's data directory",
         [arg("path", metavar="NAME")])
def cmd_checkpoint(args):
    with connect(args) as c:
        print(f"{c.checkpoint(args.path):016x}")


@command("restore", "replace the state by checkpoint NAME in the server's data directory",
         [arg("path", metavar="NAME")])
def cmd_restore(args):
    with connect(args) as c:
        print(f"{c.restore(args.path):016x}")


@command("stream", "print diagnostics frames and events as JSON lines",
         [arg("--every", type=int, help="frame cadence [steps]"),
          arg("--events", action="store_true"), arg("--count", type=int, default=0)])
def cmd_stream(args):
    with connect(args) as c:
        if args.every:
            c.set_stream(every=args.every)
        for n, item in enumerate(c.stream(events=args.events, timeout=None), 1):
            print(json.dumps(asdict(item), default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v)),
                  flush=True)
            if args.count and n >= args.count:
                break


@command("shutdown", "stop the server cleanly")
def cmd_shutdown(args):
    with connect(args) as c:
        print(c.shutdown())


@command("serve", "start build/bin/gouge-server in the foreground",
         [arg("--scene", required=True), arg("--run-file"), arg("--bind", default="tcp://127.0.0.1:5555"),
          arg("--cache"), arg("--data-dir", help="where checkpoint names live"),
          arg("--keys", help="server key directory (CURVE)"),
          arg("--allow-remote", action="store_true", help="bind a non-loopback address (needs --keys)")],
         server=False)
def cmd_serve(args):
    import os
    import subprocess

    from gouge.server import find_server_binary

    command_line = [str(find_server_binary()), "--scene", args.scene, "--bind", args.bind]
    if args.run_file:
        command_line += ["--run-file", args.run_file]
    if args.cache:
        command_line += ["--cache", args.cache]
    if args.data_dir:
        command_line += ["--data-dir", args.data_dir]
    if args.keys:
        command_line += ["--keys", args.keys]
    if args.allow_remote:
        command_line.append("--allow-remote")
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    return subprocess.call(command_line)


@command("keygen", "write a CURVE key pair OUT/NAME.key and OUT/NAME.key_secret (0600)",
         [arg("name", help="the key's name (a server's own pair is named server)"),
          arg("--out", default=".", help="folder to write the pair into"),
          arg("--server-keys", help="also list the public key in this server key directory "
                                    "(under --role) and copy its server.key next to the pair"),
          arg("--role", choices=["observe", "steer", "admin"], default="observe",
              help="with --server-keys: what the key may do")], server=False)
def cmd_keygen(args):
    import shutil
    from pathlib import Path

    from gouge import keys

    public, secret = keys.keygen(args.name, args.out)
    print(f"wrote {public} and {secret} (mode 0600)")
    if args.server_keys:
        listed = keys.authorize(public, args.server_keys, args.role)
        server_public = Path(args.server_keys) / "server.key"
        keys.read_public(server_public)
        shutil.copyfile(server_public, Path(args.out) / "server.key")
        print(f"listed as {args.role} in {listed}; copied {server_public} to {args.out}")


_LOOP_ARGS = [
    arg("--out", default="build/loop", help="output directory (run.h5, results.json, PNGs)"),
    arg("--step-fraction", type=float, help="load step / sigma_n [-]"),
    arg("--hold", type=float, help="minimum hold of a step [t0]"),
    arg("--max-hold", type=float, help="maximum hold of a step [t0]"),
    arg("--window", type=float, help="steady/arrest window [t0]"),
    arg("--sample-every", type=float, help="query interval [t0]"),
    arg("--cycles", type=int, help="load cycles"),
    arg("--cache", help="packing cache directory")]


def _settings(args, base):
    """LoopSettings from `base` with the options given on the command line."""
    import dataclasses

    changes = {name: getattr(args, name) for name in
               ("step_fraction", "hold", "max_hold", "window", "sample_every", "cycles")
               if getattr(args, name, None) is not None}
    if getattr(args, "setup", None):
        changes["setup"] = args.setup
    return dataclasses.replace(base, **changes)


def _experiment(args, scene, base, name):
    from pathlib import Path

    from gouge import experiments

    settings = _settings(args, base)
    print(f"{name}: setup {settings.setup} on {scene if isinstance(scene, str) else scene['name']}, "
          f"output in {args.out}", flush=True)
    results = experiments.run_experiment(scene, settings, Path(args.out), command=name,
                                         printer=lambda line: print(line, flush=True),
                                         cache=args.cache)
    print(experiments.summary(results))
    print(f"wrote {Path(args.out) / 'results.json'}, {Path(args.out) / 'run.h5'} and "
          f"{len(results['figures'])} figures")


@command("demo", "wet hysteresis loop (setup B) on default-wet: run.h5, results.json, figures",
         [arg("--out", default="build/demo", help="output directory"),
          arg("--quick", action="store_true", help="small layer, coarse steps (about a minute)"),
          arg("--cache", help="packing cache directory")], server=False)
def cmd_demo(args):
    from gouge import experiments

    if args.quick:
        return _experiment(args, experiments.QUICK_WET_SCENE, experiments.QUICK_SETTINGS, "demo")
    return _experiment(args, "default-wet", experiments.DEMO_SETTINGS, "demo")


@command("loop", "hysteresis loop (setup A: tau stepped; B: p_inj stepped) on any scene",
         [arg("--scene", required=True, help="built-in name or scene JSON file"),
          arg("--setup", choices=["A", "B"], required=True), *_LOOP_ARGS], server=False)
def cmd_loop(args):
    from gouge import experiments

    return _experiment(args, args.scene, experiments.DEMO_SETTINGS, "loop")


@command("plot", "figures and results.json from a run file",
         [arg("run_file", help="RUN.h5"), arg("--out", help="output directory (default: next to it)"),
          arg("--window", type=float, help="steady/arrest window [t0] of the loop"),
          arg("--sample-every", type=float, help="query interval [t0] of the loop")], server=False)
def cmd_plot(args):
    from pathlib import Path

    from gouge import experiments

    out = Path(args.out) if args.out else Path(args.run_file).parent
    results = experiments.plot_run(Path(args.run_file), out, _settings(args, experiments.DEMO_SETTINGS))
    print(experiments.summary(results))
    print(f"wrote {out / 'results.json'} and {len(results['figures'])} figures")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m gouge",
                                     description="Drive a gouge-server (values nondimensional: d̄, E, t0).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (function, help_text, arguments, server) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if server:
            p.add_argument("--endpoint", default="tcp://127.0.0.1:5555", help="command socket")
            p.add_argument("--timeout", type=float, default=10.0, help="reply timeout [s]")
            p.add_argument("--keys", help="client key folder (NAME.key_secret + server.key) "
                                          "for a server started with --keys")
        for flags, options in arguments:
            p.add_argument(*flags, **options)
        p.set_defaults(function=function)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from gouge.errors import GougeError

    try:
        return args.function(args) or 0
    except GougeError as e:
        print(f"gouge: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
