"""The HTTP side of the dashboard: the page, its files and the WebSocket.

Anyone who can reach 127.0.0.1 (every local user, and any web page open in
the browser) could otherwise steer the simulation, so, as Jupyter does:
a request whose Origin is not one the dashboard serves (gouge.dashboard.
origins) is refused first, so a page from another site — by DNS rebinding
too — cannot ride a token it stole from a link; then every request must
carry the random token printed with the URL (query parameter ``token``).
Every response carries the headers of gouge.dashboard.headers.
"""
from __future__ import annotations

import asyncio
import hmac
import json
import secrets
import socket
from pathlib import Path
from typing import Callable, FrozenSet, Iterable, Optional

from aiohttp import WSMsgType, web

from gouge.dashboard.bridge import Bridge
from gouge.dashboard.headers import add_security_headers
from gouge.dashboard.origins import served_origins
from gouge.dashboard.outbox import PageOutbox

CLOSE_TIMEOUT = 2.0  # seconds a page has to answer the closing handshake when the dashboard ends
STATIC = Path(__file__).resolve().parent / "static"
_FILES = {"dashboard.js": "application/javascript", "dashboard.css": "text/css",
          "plots.js": "application/javascript"}


def new_token() -> str:
    return secrets.token_hex(24)


def _token_ok(request: web.Request, token: str) -> bool:
    given = request.query.get("token", "")
    return hmac.compare_digest(given.encode(), token.encode())


def make_app(bridge: Bridge, token: str, origins: FrozenSet[str]) -> web.Application:
    """`origins`: the Origins a request may carry (one without an Origin, from
    no browser, passes)."""
    @web.middleware
    async def require_served_origin(request, handler):
        origin = request.headers.get("Origin")
        if origin is not None and origin not in origins:
            raise web.HTTPForbidden(text=f"gouge dashboard: a request from Origin {origin!r} refused; "
                                         f"allowed {sorted(origins)} (--allowed-origin adds one)")
        return await handler(request)

    @web.middleware
    async def require_token(request, handler):
        if not _token_ok(request, token):
            raise web.HTTPForbidden(text="gouge dashboard: a valid token is needed "
                                         "(open the URL printed by `python -m gouge dashboard`)")
        return await handler(request)

    app = web.Application(middlewares=[require_served_origin, require_token])
    app.on_response_prepare.append(add_security_headers)
    sockets = {}  # open WebSocket -> how to cut its connection

    async def page(request):
        html = (STATIC / "index.html").read_text().replace("{{token}}", token)
        return web.Response(text=html, content_type="text/html", headers={"Cache-Control": "no-store"})

    async def static(request):
        name = request.match_info["name"]
        if name not in _FILES:
            raise web.HTTPNotFound()
        return web.Response(body=(STATIC / name).read_bytes(), content_type=_FILES[name])

    async def websocket(request):
        ws = web.WebSocketResponse(heartbeat=20.0)
        await ws.prepare(request)
        sockets[ws] = request.transport.abort
        outbox = PageOutbox(ws.send_json, cut=sockets[ws])
        bridge.pages.add(outbox)  # updates queue up from here, behind the hello
        try:
            outbox.start(first=await bridge.hello())
            async for message in ws:
                if message.type != WSMsgType.TEXT:
                    continue
                # A reply goes straight out: a page that sends controls but
                # does not read waits on its own replies, and sends no more.
                await ws.send_json(await _handle(bridge, message.data))
        finally:
            bridge.pages.discard(outbox)
            sockets.pop(ws, None)
            await outbox.stop()
        return ws

    app.router.add_get("/", page)
    app.router.add_get("/static/{name}", static)
    app.router.add_get("/ws", websocket)

    async def on_startup(app):
        await bridge.start()

    async def on_cleanup(app):
        for ws, cut in list(sockets.items()):
            try:  # the closing handshake waits on the page: a stalled one would hold up the exit
                await asyncio.wait_for(ws.close(), CLOSE_TIMEOUT)
            except asyncio.TimeoutError:
                cut()
        await bridge.stop()

    app.on_startup.append(on_startup)
    app.on_cleanup.append(on_cleanup)
    return app


async def _handle(bridge: Bridge, text: str):
    try:
        request = json.loads(text)
        op, args, request_id = request["op"], request.get("args") or {}, request.get("id")
    except (ValueError, KeyError, TypeError):
        return {"type": "reply", "id": None, "ok": False,
                "error": {"field": "", "value": text[:100], "allowed": '{"op": ..., "args": {...}}',
                          "message": "not a control message"}}
    reply = await bridge.command(op, args)
    return {"type": "reply", "id": request_id, "op": op, **reply}


def _listening_socket(host: str, port: int) -> socket.socket:
    """Bound before the app is made, so its Origins can name the port it got."""
    family, kind, proto, _, address = socket.getaddrinfo(host or None, port, type=socket.SOCK_STREAM,
                                                         flags=socket.AI_PASSIVE)[0]
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(address)
    return sock


async def serve(bridge: Bridge, token: str, port: int = 0, host: str = "127.0.0.1",
                allowed_origins: Iterable[str] = (), ready: Optional[Callable[[str], None]] = None):
    """Runs until cancelled; calls ready(url) once listening. Pages may come
    from http://host:port (and localhost, for a loopback host) and from
    `allowed_origins`."""
    sock = _listening_socket(host, port)
    try:
        bound = sock.getsockname()[1]
        origins = served_origins(host, bound, allowed_origins)
    except BaseException:
        sock.close()
        raise
    runner = web.AppRunner(make_app(bridge, token, origins))
    await runner.setup()
    site = web.SockSite(runner, sock)
    await site.start()
    if ready:
        ready(f"http://{host}:{bound}/?token={token}")
    try:
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()
