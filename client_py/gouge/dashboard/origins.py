"""Which Origins may talk to the dashboard: those of the address it serves.

A browser names the page that makes a request in its Origin header
(scheme://host[:port]). The Host header is no guide: under DNS rebinding a
page of evil.example reaches 127.0.0.1 by a name that now resolves there,
and its requests carry Host and Origin evil.example alike. So the allowed
Origins come from what the dashboard was configured to serve — the host it
binds and the port it got — and from the ones its user names (a tunnel or
proxy that shows the page under another address). A wildcard bind
(0.0.0.0, ::) says nothing about the names people will use, so it needs
named Origins.
"""
from __future__ import annotations

import ipaddress
from typing import FrozenSet, Iterable
from urllib.parse import urlsplit

WILDCARD_HOSTS = ("", "0.0.0.0", "::")
DEFAULT_PORTS = {"http": 80, "https": 443}


def _origin(scheme: str, host: str, port: int) -> str:
    """As a browser writes it: lower case, IPv6 in brackets, the default port left out."""
    host = host.lower()
    if ":" in host and not host.startswith("["):
        host = f"[{host}]"
    return f"{scheme}://{host}" + ("" if port == DEFAULT_PORTS[scheme] else f":{port}")


def parse_origin(text: str) -> str:
    """An Origin named by the user, checked and written as a browser would send it."""
    allowed = "allowed scheme://host[:port] with scheme http or https, e.g. http://localhost:9000"
    try:
        parts = urlsplit(text.strip())
        port = parts.port
    except ValueError as e:
        raise ValueError(f"allowed origin {text!r}: {e}; {allowed}") from None
    if parts.scheme not in DEFAULT_PORTS or not parts.hostname or parts.path not in ("", "/") \
            or parts.query or parts.fragment or parts.username or parts.password:
        raise ValueError(f"allowed origin {text!r}: not an origin; {allowed}")
    return _origin(parts.scheme, parts.hostname, port or DEFAULT_PORTS[parts.scheme])


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _names_of(host: str) -> Iterable[str]:
    """The names a browser on this machine reaches `host` by. A loopback
    address is also reached as localhost, a name no other site can claim."""
    if host == "localhost":
        return ("localhost", "127.0.0.1", "::1")
    if _is_loopback(host):
        return (host, "localhost")
    return (host,)


def served_origins(host: str, port: int, named: Iterable[str] = ()) -> FrozenSet[str]:
    """The Origins of pages served from http://host:port, and the named ones."""
    extra = {parse_origin(o) for o in named}
    if host in WILDCARD_HOSTS:
        if not extra:
            raise ValueError(f"dashboard on {host or 'every address'}: no Origin follows from a "
                             "wildcard address; name the addresses people open the page by with "
                             "--allowed-origin http://HOST:PORT")
        return frozenset(extra)
    return frozenset({_origin("http", name, port) for name in _names_of(host)} | extra)
