"""Command line: ``python -m gouge COMMAND [options]`` (see --help).

Each subcommand is one function registered with @command (gouge.cli.registry);
adding one means writing one function in the module of its topic, imported
here so that it registers.
"""
from __future__ import annotations

import argparse
import sys

# Importing a command module registers its commands; the order is --help's.
from gouge.cli import keygen, live, shut_in, dashboard, loop, sweep, studies, study  # noqa: F401
from gouge.cli.registry import (COMMANDS, DEFAULT_ENDPOINT, START_HINT, negative_values_joined,
                                reply_timeout)

def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m gouge",
        description="Drive a gouge-server. Numbers without a unit are nondimensional (stress E, "
                    "time t0, length d̄); set-load, run and shut-in also take SI values with a "
                    "unit (3.2MPa, 10ms).",
        epilog=f"Server verbs talk to --endpoint (default {DEFAULT_ENDPOINT}); with no server "
               f"there, {START_HINT}.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (function, help_text, arguments, server) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if server:
            p.add_argument("--endpoint", default=DEFAULT_ENDPOINT,
                           help="command socket of the server (default %(default)s)")
            p.add_argument("--timeout", type=reply_timeout, default=10.0,
                           help="reply timeout [s] (stream: longest silence; 0 = none) "
                                "(default %(default)s)")
            p.add_argument("--keys", help="client key folder (NAME.key_secret + server.key) "
                                          "for a server started with --keys")
        for flags, options in arguments:
            p.add_argument(*flags, **options)
        p.set_defaults(function=function)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(negative_values_joined(argv))
    from gouge.errors import GougeError, ServerTimeout

    try:
        return args.function(args) or 0
    except ServerTimeout as e:
        print(f"gouge: {e}: is a server running there? {START_HINT}", file=sys.stderr)
        return 1
    except (GougeError, ValueError, OSError) as e:
        # Every mistake a person can make ends in one line, never a traceback.
        print(f"gouge: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130

