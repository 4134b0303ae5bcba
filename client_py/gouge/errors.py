"""Exceptions raised by the Gouge client."""
from __future__ import annotations


class GougeError(Exception):
    """Base class of every error raised by the client."""


class ServerTimeout(GougeError):
    """The server did not answer in time (dead, stopped or too busy)."""


class ServerPreparing(ServerTimeout):
    """The server was still making its layer ready (loading or preparing it)
    when the client's timeout ran out; ``state`` is how far it was, as it
    said ("preparing the layer: growing, step 396, 6 s of about 452 s
    estimated (1 %)")."""

    def __init__(self, message: str, state: str):
        super().__init__(message)
        self.state = state

    def __reduce__(self):
        return ServerPreparing, (str(self), self.state)


class ServerError(GougeError):
    """The server refused a command; nothing was changed.

    Attributes: ``code`` (bad_message, wrong_protocol, unknown_command,
    invalid_value, io_error, state, forbidden; preparing: the server is still
    making its layer ready; busy: too many Queries waiting), ``field`` (e.g. ``set_load.sigma_n``),
    ``value`` (as received, text), ``allowed`` (what would be accepted) and
    ``step`` (the server's step count when it refused).
    """

    def __init__(self, code: str, field: str, value: str, allowed: str, message: str, step: int = 0):
        super().__init__(message or f"{code}: {field} = {value}; allowed: {allowed}")
        self.code = code
        self.field = field
        self.value = value
        self.allowed = allowed
        self.step = step

    def __reduce__(self):  # picklable (a sweep's journal records refusals as replies)
        return ServerError, (self.code, self.field, self.value, self.allowed, str(self), self.step)


class ServerExited(GougeError):
    """The server process ended (or never started); ``log`` holds its last output."""

    def __init__(self, message: str, log: str = ""):
        super().__init__(message + ("\n--- server log ---\n" + log if log else ""))
        self.log = log


class HandshakeRefused(GougeError):
    """A server answers at the endpoint but refused the connection's handshake:
    it needs keys this client did not give, does not list the key given, runs
    without keys while this client brought some, or serves as many clients
    as it takes at once. ``reason`` is one of "keys_needed", "key_not_listed",
    "no_keys_on_server", "key_mismatch", "too_many_peers"."""

    def __init__(self, message: str, reason: str):
        super().__init__(message)
        self.reason = reason

    def __reduce__(self):
        return HandshakeRefused, (str(self), self.reason)
