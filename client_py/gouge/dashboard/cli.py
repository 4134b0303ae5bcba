"""``python -m gouge dashboard``: the browser view of a server (started here
with --scene, or an existing one with --connect)."""
from __future__ import annotations

import asyncio
import contextlib
import sys

from gouge.cli.registry import DEFAULT_ENDPOINT, arg, command
from gouge.errors import GougeError


@command("dashboard", "live view and controls in the browser (on 127.0.0.1, URL with a token)",
         [arg("--connect", metavar="ENDPOINT",
              help=f"command socket of a running server (e.g. {DEFAULT_ENDPOINT})"),
          arg("--scene", help="start a server on this scene instead (built-in name or JSON file)"),
          arg("--run-file", help="with --scene: HDF5 run file to record"),
          arg("--cache", help="with --scene: prepared packings (default as for serve)"),
          arg("--port", type=int, default=8765, help="web port on 127.0.0.1 (0: any free one)"),
          arg("--timeout", type=float, default=10.0, help="reply timeout of commands [s]")],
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
        endpoint = args.connect
        if args.scene:
            from gouge.server import Server

            print(f"gouge: starting a server on {args.scene} ...", flush=True)
            server = stack.enter_context(Server(scene=args.scene, run_file=args.run_file,
                                                cache=args.cache))
            endpoint = server.endpoint
        from gouge.cli.registry import _refuse_if_nobody_listens

        _refuse_if_nobody_listens(endpoint, args.timeout)
        try:
            asyncio.run(_main(endpoint, args))
        except KeyboardInterrupt:
            pass
    return 0


async def _main(endpoint, args):
    from gouge.dashboard.bridge import Bridge
    from gouge.dashboard.web import new_token, serve

    bridge = Bridge(endpoint, timeout=args.timeout)

    def ready(url):
        print(f"gouge dashboard for {bridge.info.scene_name} at {endpoint}:\n    {url}", flush=True)
        print("(Ctrl-C ends the dashboard" + ("; the simulation keeps running)" if args.connect
                                               else " and the server it started)"),
              file=sys.stderr, flush=True)

    await serve(bridge, new_token(), port=args.port, ready=ready)
