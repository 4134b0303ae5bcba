"""The headers every dashboard response carries, so the browser itself holds
the page to what it is: scripts, styles and sockets from its own origin only
(the page has no inline script or style, and needs none), never inside
another site's frame (clickjacking of the controls), no sniffing of types,
and no token leaking through a Referer."""
from __future__ import annotations

CONTENT_SECURITY_POLICY = "; ".join((
    "default-src 'none'",
    "script-src 'self'",
    "style-src 'self'",
    "img-src 'self'",
    "connect-src 'self'",  # the WebSocket: CSP level 3 counts ws:// of the same host and port as self
    "base-uri 'none'",
    "form-action 'none'",
    "frame-ancestors 'none'",
))

SECURITY_HEADERS = {
    "Content-Security-Policy": CONTENT_SECURITY_POLICY,
    "X-Frame-Options": "DENY",  # for browsers older than frame-ancestors
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}


async def add_security_headers(request, response) -> None:
    """An aiohttp on_response_prepare hook: refusals and the WebSocket's
    upgrade included."""
    for name, value in SECURITY_HEADERS.items():
        response.headers.setdefault(name, value)
