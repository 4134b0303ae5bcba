"""What a client's connection handshake tells about a refusal: the codes
libzmq and the server's ZAP handler give, and a probe without keys that
tells a server without keys from one that refused ours (gouge.client reads
them when a handshake fails)."""
from __future__ import annotations

import os
import time as _time

import zmq

# libzmq's code for "the peer speaks another security mechanism" (NULL
# against CURVE): zmq.h's ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH.
MECHANISM_MISMATCH = 0x11000002
# The ZAP status a server gives a connection past its --max-peers (a key it
# does not list gets 400).
PEERS_FULL = 500
HANDSHAKE_FAILURES = zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL | zmq.EVENT_HANDSHAKE_FAILED_AUTH
# A keyed server that refuses a client without keys may close the connection
# before its greeting reaches the client (then no failure event names the
# mismatch, and ZeroMQ retries for ever): a connection closed before any
# handshake, twice in a row, is that refusal, not a server that went away.
HANDSHAKE_EVENTS = HANDSHAKE_FAILURES | zmq.EVENT_HANDSHAKE_SUCCEEDED | zmq.EVENT_DISCONNECTED
CLOSED_BEFORE_HANDSHAKE_LIMIT = 2
# How long a keyed client's probe without keys waits for its handshake (a
# served one takes milliseconds).
PROBE_SECONDS = 2.0


def plain_handshake_succeeds(context: zmq.Context, endpoint: str, seconds: float) -> bool:
    """True if a connection without keys to ``endpoint`` completes its
    handshake within ``seconds``; it sends nothing and is closed at once."""
    from zmq.utils.monitor import recv_monitor_message

    probe = context.socket(zmq.DEALER)
    probe.setsockopt(zmq.LINGER, 0)
    address = f"inproc://gouge-probe-{id(probe):x}-{os.urandom(4).hex()}"
    probe.monitor(address, HANDSHAKE_EVENTS)
    events = context.socket(zmq.PAIR)
    events.setsockopt(zmq.LINGER, 0)
    events.connect(address)
    try:
        probe.connect(endpoint)
        deadline = _time.monotonic() + seconds
        closed = 0
        while (left := deadline - _time.monotonic()) > 0:
            if not events.poll(int(left * 1000) + 1):
                break
            event = recv_monitor_message(events)["event"]
            if event == zmq.EVENT_HANDSHAKE_SUCCEEDED:
                return True
            closed += event == zmq.EVENT_DISCONNECTED
            if event & HANDSHAKE_FAILURES or closed == CLOSED_BEFORE_HANDSHAKE_LIMIT:
                return False
        return False
    finally:
        probe.disable_monitor()
        probe.close(linger=0)
        events.close(linger=0)
