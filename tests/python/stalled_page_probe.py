"""A dashboard page that stops reading, and what it does to the others.

A stalled page is a raw socket that completes the WebSocket handshake and
never reads again (with a small receive buffer, so its TCP window closes
within a second or two); a healthy page is an aiohttp client counting the
updates it receives. Used by tests/python/test_dashboard_slow_page.py;

    GOUGE_BUILD_DIR=build build/venv/bin/python tests/python/stalled_page_probe.py [--scene dry-1k] [--seconds 10]

prints the figures of docs/deploy.md: the healthy page's updates a second
alone and with a stalled page open beside it.
"""
import argparse
import asyncio
import base64
import os
import socket
import time
from urllib.parse import urlsplit

from dashboard_fixtures import dashboard_process, receive_updates
from gouge import Server

SMALL_SEGMENT = 536  # bytes
STALLED_RECEIVE_BUFFER = 4096  # bytes: the kernel doubles it; the window closes after a few updates


def raw_upgrade(url, origin=None, host_header=None, receive_buffer=None):
    """Sends a WebSocket upgrade for `url` (ws://HOST:PORT/PATH?QUERY) on a
    plain socket and reads the response's head. Returns (socket, status,
    head text); the body, and any frames, are left unread."""
    parts = urlsplit(url)
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if receive_buffer is not None:  # before connecting, so the window is small from the start
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_MAXSEG, SMALL_SEGMENT)
    sock.settimeout(10)
    sock.connect((parts.hostname, parts.port))
    headers = {"Host": host_header or parts.netloc, "Upgrade": "websocket", "Connection": "Upgrade",
               "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode(),
               "Sec-WebSocket-Version": "13"}
    if origin is not None:
        headers["Origin"] = origin
    target = parts.path + ("?" + parts.query if parts.query else "")
    request = f"GET {target} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in headers.items())
    sock.sendall((request + "\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = sock.recv(1)  # a byte at a time: nothing past the head is taken off the socket
        if not chunk:
            break
        head += chunk
    text = head.decode("latin-1")
    status = int(text.split(" ", 2)[1]) if text.startswith("HTTP/") else 0
    return sock, status, text


def open_stalled_page(ws_url, origin):
    """A page that has connected and will never read: its socket (close it to end the stall)."""
    sock, status, head = raw_upgrade(ws_url, origin, receive_buffer=STALLED_RECEIVE_BUFFER)
    if status != 101:
        sock.close()
        raise RuntimeError(f"the stalled page's upgrade was refused: {head.splitlines()[:1]}")
    return sock


async def count_updates(ws_url, origin, seconds):
    """Updates a healthy page receives in `seconds` after its hello."""
    hello, updates = await receive_updates(ws_url, origin, seconds)
    assert hello["type"] == "hello", hello
    return len(updates)


def ws_address(url):
    """(WebSocket URL with the token, Origin) of a dashboard URL http://HOST:PORT/?token=T."""
    base, query = url.split("/?", 1)
    return base.replace("http://", "ws://") + "/ws?" + query, base


async def healthy_rates(ws_url, origin, seconds, soak, open_stalled):
    """The healthy page's updates a second alone, then with a stalled page
    open (after `soak` seconds for the stalled page's buffers to fill).
    `open_stalled()` opens it, blocking (it runs on a thread, so it may be
    served by this very event loop); returns (alone, with, the stalled socket)."""
    alone = await count_updates(ws_url, origin, seconds) / seconds
    stalled = await asyncio.get_running_loop().run_in_executor(None, open_stalled)
    await asyncio.sleep(soak)
    beside = await count_updates(ws_url, origin, seconds) / seconds
    return alone, beside, stalled


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default="dry-1k")
    p.add_argument("--seconds", type=float, default=10.0, help="each measurement's length")
    p.add_argument("--soak", type=float, default=5.0, help="the stalled page's time to fill its buffers")
    a = p.parse_args()
    with Server(scene=a.scene) as s, s.client() as c, dashboard_process(s.endpoint) as url:
        ws_url, origin = ws_address(url)
        c.start_run(duration=1e6)
        try:
            time.sleep(1.0)
            alone, beside, stalled = asyncio.run(healthy_rates(
                ws_url, origin, a.seconds, a.soak, lambda: open_stalled_page(ws_url, origin)))
            stalled.close()
        finally:
            c.stop()
    print(f"{a.scene}: healthy page {alone:.1f} updates/s alone, {beside:.1f} updates/s with a "
          f"stalled page open ({a.seconds:g} s each, the stalled page open {a.soak:g} s before)")


if __name__ == "__main__":
    main()
