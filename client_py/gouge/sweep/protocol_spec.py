"""What a sweep runs on each case: the spec's ``protocol`` object, naming a
registered protocol (gouge.protocols.registry) and its settings, or
``function`` with "module:function", called as f(client, **settings).

The engine knows no protocol by itself: it checks the settings and runs the
case through the registry, so a new protocol needs no change here.
"""
from __future__ import annotations

import dataclasses
import importlib
from typing import Any, Callable, Dict, Optional, Tuple

from gouge.protocols import registry

#: The protocol name that calls a function of the caller's own.
FUNCTION = "function"


@dataclasses.dataclass(frozen=True)
class ProtocolSpec:
    name: str
    settings: Dict[str, Any]
    function: Optional[str] = None  # "module:function" for name == "function"

    def to_json(self) -> dict:
        out = {"name": self.name, "settings": self.settings}
        if self.function:
            out["function"] = self.function
        return out


def names() -> Tuple[str, ...]:
    """Every name a spec may give: the registered protocols and "function"."""
    return (*registry.names(), FUNCTION)


def resolve_function(path: str) -> Callable:
    """The callable named by "module:function" (ValueError if there is none)."""
    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise ValueError("give it as 'module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"module '{module_name}' cannot be imported ({e})") from None
    function = getattr(module, attribute, None)
    if not callable(function):
        raise ValueError(f"module '{module_name}' has no function '{attribute}'")
    return function


def parse_protocol(document: Any, error: Callable) -> ProtocolSpec:
    """A ProtocolSpec from the spec's "protocol" object; ``error(key, value,
    allowed)`` builds the exception raised for a mistake."""
    if not isinstance(document, dict):
        raise error("protocol", document, "an object with 'name' and 'settings'")
    for key in document:
        if key not in ("name", "settings", "function"):
            raise error(f"protocol.{key}", document[key], "unknown key; allowed here: name, settings, function")
    name = document.get("name")
    if name not in names():
        raise error("protocol.name", name, "one of " + ", ".join(names()))
    settings = document.get("settings", {})
    if not isinstance(settings, dict):
        raise error("protocol.settings", settings, "an object of settings")
    function = document.get("function")
    if name == FUNCTION:
        if not isinstance(function, str):
            raise error("protocol.function", function, "'module:function', a function taking a live client")
        try:
            resolve_function(function)
        except ValueError as e:
            raise error("protocol.function", function, str(e)) from None
    elif function is not None:
        raise error("protocol.function", function, "only with protocol.name 'function'")
    else:
        registry.check_settings(name, settings, error)
    return ProtocolSpec(name, dict(settings), function)


def _run_function(client: Any, spec: ProtocolSpec) -> dict:
    out = resolve_function(spec.function)(client, **spec.settings)
    if not isinstance(out, dict):
        raise TypeError(f"{spec.function} returned {type(out).__name__}, not a dict of results")
    if "scalars" not in out:
        out = dict(out, scalars={k: v for k, v in out.items()
                                 if isinstance(v, (int, float)) and not isinstance(v, bool)})
    return out


def run_protocol(client: Any, spec: ProtocolSpec, log: Callable[[str], None]) -> dict:
    """Runs ``spec`` on a live client; returns the results dict (with "scalars")."""
    if spec.name == FUNCTION:
        return _run_function(client, spec)
    return registry.get(spec.name).run(client, spec.settings, log)
