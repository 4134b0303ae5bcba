"""Python client of Gouge, a 2D DEM simulation of a sheared granular fault gouge.

    from gouge import Server
    with Server(scene="dry-1k") as server, server.client() as c:
        c.set_load(tau=0.35e-3)          # [E]
        c.run(until="failure", timeout=60)
        print(c.query().velocity)        # [d̄/t0]

Units: nondimensional (length d̄, stress E, time t0); Client.info().units has
their SI size.
"""
from gouge.client import Client, Frame, condition
from gouge.errors import (GougeError, HandshakeRefused, ServerError, ServerExited, ServerPreparing,
                          ServerTimeout)
from gouge.server import Server, find_server_binary
from gouge.types import Event, Info, RunResult, RunStatus, State, Units

__all__ = ["Client", "Server", "Frame", "condition", "GougeError", "HandshakeRefused", "ServerError",
           "ServerExited", "ServerPreparing", "ServerTimeout", "Event", "Info", "RunResult",
           "RunStatus", "State", "Units", "find_server_binary"]
__version__ = "0.1.0"
