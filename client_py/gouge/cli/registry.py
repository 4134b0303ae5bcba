"""How a subcommand is declared, and what the server verbs share.

Each subcommand is one function registered with @command; it receives the
parsed arguments and returns an exit status (None = 0). Commands that talk to
a server get ``--endpoint`` and ``--timeout`` and a connected client via
``connect(args)``.
"""
from __future__ import annotations

import argparse
import json
import re
import socket
from dataclasses import asdict
from typing import Callable, Dict, List, Optional, Tuple
from urllib.parse import urlparse

from gouge.errors import GougeError

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"
#: What to tell someone whose verb found no server.
START_HINT = "start one with `python -m gouge serve --scene wet-1k` (or give --endpoint)"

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


def reply_timeout(text: str) -> float:
    """--timeout: seconds ≥ 0, where 0 means no limit."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"--timeout = {text!r}: allowed a number of seconds ≥ 0 "
                                         "(0 = no limit)")
    return value


def timeout_of(args) -> Optional[float]:
    """The client timeout --timeout asks for: None for 0 (no limit)."""
    return args.timeout or None


def refuse_if_nobody_listens(endpoint: str, timeout: Optional[float]):
    """A ZeroMQ connect never fails, so without this a verb would wait its
    whole reply timeout for a server that is not there. A TCP connect to a
    closed local port is refused at once; anything else (a slow network, a
    firewall that drops) is left to the reply timeout."""
    url = urlparse(endpoint)
    if url.scheme != "tcp" or not url.hostname or not url.port:
        return
    try:
        with socket.create_connection((url.hostname, url.port), timeout=min(timeout or 2.0, 2.0)):
            pass
    except ConnectionRefusedError:
        raise GougeError(f"no server at {endpoint} (connection refused): {START_HINT}") from None
    except OSError:
        pass


def connect(args):
    from gouge.client import Client, check_endpoint

    check_endpoint(args.endpoint)
    refuse_if_nobody_listens(args.endpoint, timeout_of(args))
    return Client(args.endpoint, timeout=timeout_of(args), keys=getattr(args, "keys", None))


def print_json(value):
    """JSON for a person: units in their own letters (d̄, not \\u0304) and
    floats to 12 significant digits, so that a unit conversion's last-bit
    noise (3200000.0000000005) does not show; a double carries about 16."""
    if hasattr(value, "__dataclass_fields__"):
        value = asdict(value)
    print(json.dumps(_without_float_noise(value), indent=2, default=str, ensure_ascii=False))


def _without_float_noise(value):
    if isinstance(value, float):
        return float(f"{value:.12g}")
    if isinstance(value, dict):
        return {k: _without_float_noise(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_without_float_noise(v) for v in value]
    return value


def negative_values_joined(argv: List[str]) -> List[str]:
    """argparse reads "--tau -1MPa" as two options (only bare numbers such as
    -1 pass as values): an option followed by something that starts like a
    negative number is joined into "--tau=-1MPa", which argparse takes."""
    out: List[str] = []
    for word in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE.match(word):
            out[-1] = f"{out[-1]}={word}"
        else:
            out.append(word)
    return out


_NEGATIVE = re.compile(r"^-(\d|\.\d)")
