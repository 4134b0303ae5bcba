"""``python -m gouge dashboard``: the browser view of a server (started here
with --scene, or an existing one with --connect; gouge.dashboard)."""
from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys

from gouge.cli.registry import (DEFAULT_ENDPOINT, arg, command, refuse_if_nobody_listens,
                                reply_timeout, timeout_of)
from gouge.dashboard.origins import parse_origin
from gouge.errors import GougeError


def _origin(text):
    """argparse's type for --allowed-origin: its error names what is allowed."""
    try:
        return parse_origin(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


@command("dashboard", "live view and controls in the browser (on 127.0.0.1, URL with a token)",
         [arg("--connect", metavar="ENDPOINT",
              help=f"command socket of a running server (e.g. {DEFAULT_ENDPOINT})"),
          arg("--scene", help="start a server on this scene instead (built-in name or JSON file)"),
          arg("--run-file", help="with --scene: HDF5 run file to record"),
          arg("--cache", help="with --scene: prepared packings (default as for serve)"),
          arg("--port", type=int, default=8765, help="web port on 127.0.0.1 (0: any free one)"),
          arg("--allowed-origin", action="append", default=[], type=_origin, metavar="ORIGIN",
              help="another address the page is opened by, e.g. http://localhost:9000 through "
                   "an SSH tunnel (repeatable; pages are accepted from http://127.0.0.1:PORT "
                   "and http://localhost:PORT, and otherwise refused)"),
          arg("--timeout", type=reply_timeout, default=10.0,
              help="reply timeout of commands [s] (0 = none)"),
          arg("--keys", help="client key folder (NAME.key_secret + server.key) for a server "
                             "started with --keys; the page acts with the key's role (an observe "
                             "key gives a page without controls)")],
         server=False)
def cmd_dashboard(args):
    try:
        import aiohttp  # noqa: F401
    except ImportError:
        raise GougeError("the dashboard needs aiohttp: apt install python3-aiohttp "
                         "(or pip install 'gouge[dashboard]')") from None
    if (args.connect is None) == (args.scene is None):
        raise GougeError("dashboard: give exactly one of --connect ENDPOINT and --scene S")
    with contextlib.ExitStack() as stack:
        # SIGTERM (and SIGHUP) end the dashboard as Ctrl-C does: Python's
        # default would exit at once, leaving a server started here running.
        stack.enter_context(_interrupt_on(signal.SIGTERM, signal.SIGHUP))
        endpoint = args.connect
        if args.scene:
            from gouge.server import Server

            print(f"gouge: starting a server on {args.scene} ...", flush=True)
            # own_group: killed too should the dashboard be (SIGKILL), and
            # out of the terminal's group, so Ctrl-C reaches the dashboard,
            # which shuts it down.
            server = Server(scene=args.scene, run_file=args.run_file, cache=args.cache,
                            own_group=True)
            try:
                server.start()
            except BaseException:
                server.kill()  # interrupted before it was ready: nothing to save
                raise
            stack.callback(server.stop)
            endpoint = server.endpoint
        from gouge.client import check_endpoint

        check_endpoint(endpoint)
        refuse_if_nobody_listens(endpoint, timeout_of(args))
        try:
            asyncio.run(_main(endpoint, args))
        except KeyboardInterrupt:
            pass
    return 0


@contextlib.contextmanager
def _interrupt_on(*signals):
    """Within: these signals raise KeyboardInterrupt (once; a second one
    while shutting down is ignored, so the shutdown is not cut short).
    Signals already ignored (nohup) stay ignored."""
    def interrupt(signum, frame):
        for s in previous:
            signal.signal(s, signal.SIG_IGN)
        raise KeyboardInterrupt

    previous = {}
    try:
        for s in signals:
            if signal.getsignal(s) == signal.SIG_DFL:
                previous[s] = signal.signal(s, interrupt)
    except ValueError:  # not the main thread: nothing to install
        pass
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


async def _main(endpoint, args):
    from gouge.dashboard.bridge import Bridge
    from gouge.dashboard.web import new_token, serve

    bridge = Bridge(endpoint, timeout=timeout_of(args), keys=args.keys)

    def ready(url):
        role = "" if bridge.may_steer else " (observing: this key may not steer)"
        print(f"gouge dashboard for {bridge.info.scene_name} at {endpoint}{role}:\n    {url}",
              flush=True)
        print("(Ctrl-C ends the dashboard" + ("; the simulation keeps running)" if args.connect
                                               else " and the server it started)"),
              file=sys.stderr, flush=True)

    await serve(bridge, new_token(), port=args.port, allowed_origins=args.allowed_origin, ready=ready)
