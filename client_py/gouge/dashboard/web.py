"""The HTTP side of the dashboard: the page, its files and the WebSocket.

Anyone who can reach 127.0.0.1 (every local user, and any web page open in
the browser) could otherwise steer the simulation, so, as Jupyter does:
every request must carry the random token printed with the URL (query
parameter ``token``), and a WebSocket upgrade whose Origin is not this
server's own address is refused, so a page from another site cannot ride a
token it stole from a link.
"""
from __future__ import annotations

import hmac
import json
import secrets
from pathlib import Path
from typing import Optional

from aiohttp import WSMsgType, web

from gouge.dashboard.bridge import Bridge

STATIC = Path(__file__).resolve().parent / "static"
_FILES = {"dashboard.js": "application/javascript", "dashboard.css": "text/css",
          "plots.js": "application/javascript"}


def new_token() -> str:
    return secrets.token_hex(24)


def _token_ok(request: web.Request, token: str) -> bool:
    given = request.query.get("token", "")
    return hmac.compare_digest(given.encode(), token.encode())


def _own_origins(request: web.Request):
    """The Origin a page served by us sends: http:// + the Host it asked for."""
    host = request.host
    port = request.url.port
    names = {host}
    if port:  # the same port under the other loopback spelling
        names |= {f"127.0.0.1:{port}", f"localhost:{port}"}
    return {f"http://{n}" for n in names}


def make_app(bridge: Bridge, token: str) -> web.Application:
    @web.middleware
    async def require_token(request, handler):
        if not _token_ok(request, token):
            raise web.HTTPForbidden(text="gouge dashboard: a valid token is needed "
                                         "(open the URL printed by `python -m gouge dashboard`)")
        return await handler(request)

    app = web.Application(middlewares=[require_token])

    async def page(request):
        html = (STATIC / "index.html").read_text().replace("{{token}}", token)
        return web.Response(text=html, content_type="text/html",
                            headers={"Cache-Control": "no-store", "Referrer-Policy": "no-referrer"})

    async def static(request):
        name = request.match_info["name"]
        if name not in _FILES:
            raise web.HTTPNotFound()
        return web.Response(body=(STATIC / name).read_bytes(), content_type=_FILES[name])

    async def websocket(request):
        origin = request.headers.get("Origin")
        if origin is not None and origin not in _own_origins(request):
            raise web.HTTPForbidden(text=f"gouge dashboard: WebSocket from Origin {origin!r} refused; "
                                         f"allowed {sorted(_own_origins(request))}")
        ws = web.WebSocketResponse(heartbeat=20.0)
        await ws.prepare(request)
        bridge.pages.add(ws)
        await ws.send_json(await bridge.hello())
        try:
            async for message in ws:
                if message.type != WSMsgType.TEXT:
                    continue
                reply = await _handle(bridge, message.data)
                await ws.send_json(reply)
        finally:
            bridge.pages.discard(ws)
        return ws

    app.router.add_get("/", page)
    app.router.add_get("/static/{name}", static)
    app.router.add_get("/ws", websocket)

    async def on_startup(app):
        await bridge.start()

    async def on_cleanup(app):
        for ws in list(bridge.pages):
            await ws.close()
        await bridge.stop()

    app.on_startup.append(on_startup)
    app.on_cleanup.append(on_cleanup)
    bridge.send = lambda ws, message: ws.send_json(message)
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


async def serve(bridge: Bridge, token: str, port: int = 0, host: str = "127.0.0.1",
                ready: Optional[callable] = None):
    """Runs until cancelled; calls ready(url) once listening."""
    import asyncio

    runner = web.AppRunner(make_app(bridge, token))
    await runner.setup()
    site = web.TCPSite(runner, host, port)
    await site.start()
    bound = site._server.sockets[0].getsockname()[1]
    if ready:
        ready(f"http://{host}:{bound}/?token={token}")
    try:
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()
