"""The protocols a sweep can run, by name: each protocol module registers
itself here with its settings, how it runs on a live client and, where its
scalars can be computed again from results.json, how.

A protocol is a plain function of a live client and returns a dict whose
``scalars`` (numbers, units in the keys) become the columns of a sweep's
cases.csv; everything else lands in results.json as it is. It must take its
decisions from the simulated state only (the replies it gets), never from
wall time: that is what lets an interrupted case be replayed up to its
checkpoint and continued (gouge.sweep.journal).

Adding a protocol: a module in gouge/protocols that calls ``register``, and
its name in gouge/protocols/__init__.py. The sweep engine finds it here.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Dict, Optional, Tuple

#: (client, settings, log) -> results dict with "scalars".
Runner = Callable[[Any, dict, Callable[[str], None]], dict]
#: error(key, value, allowed) -> the exception to raise for a refused setting.
ErrorFactory = Callable[[str, Any, str], Exception]


@dataclasses.dataclass(frozen=True)
class Protocol:
    """``settings``: the dataclass of its settings, whose defaults say each
    setting's kind (None: ``check`` alone judges them); ``check(settings,
    error)``: rules beyond the kinds; ``rescore(results)``: the scalars again
    from a finished case's results.json."""
    name: str
    settings: Optional[type]
    run: Runner
    check: Optional[Callable[[dict, ErrorFactory], None]] = None
    rescore: Optional[Callable[[dict], Dict[str, Any]]] = None


_PROTOCOLS: Dict[str, Protocol] = {}


def register(protocol: Protocol) -> Protocol:
    if protocol.name in _PROTOCOLS:
        raise ValueError(f"protocol {protocol.name!r} is registered twice")
    _PROTOCOLS[protocol.name] = protocol
    return protocol


def names() -> Tuple[str, ...]:
    """The registered names, in the order they were registered."""
    return tuple(_PROTOCOLS)


def get(name: str) -> Protocol:
    """The protocol registered as ``name`` (KeyError if none is)."""
    return _PROTOCOLS[name]


def check_settings(name: str, settings: dict, error: ErrorFactory) -> None:
    """Refuses (with ``error(key, value, allowed)``) a setting ``name``'s protocol
    does not have or a value of the wrong kind."""
    protocol = get(name)
    if protocol.settings is not None:
        _check_kinds(name, protocol.settings, settings, error)
    if protocol.check is not None:
        protocol.check(settings, error)


def _check_kinds(name: str, cls: type, settings: dict, error: ErrorFactory) -> None:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    defaults = cls()
    for key, value in settings.items():
        where = f"protocol.settings.{key}"
        if key not in fields:
            raise error(where, value, f"unknown setting of '{name}'; allowed: " + ", ".join(fields))
        default = getattr(defaults, key)
        if isinstance(default, str):
            ok = isinstance(value, str)
        elif isinstance(default, list):
            ok = (isinstance(value, list) and value and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in value))
        elif isinstance(default, dict):
            ok = isinstance(value, dict) and value
        elif isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = isinstance(value, int) and not isinstance(value, bool) and value >= 0
        else:  # float or optional float
            ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
                  and math.isfinite(value) and value >= 0)
        if not ok:
            kind = type(default).__name__ if default is not None else "float"
            raise error(where, value, f"a {'non-empty ' if kind in ('list', 'dict') else ''}"
                                      f"{'non-negative ' if kind in ('int', 'float') else ''}{kind}")
