"""What the dashboard's HTTP side enforces, against `python -m gouge dashboard`:
the headers on every response, and Origins checked against the address it
serves before the token is looked at."""
import base64
import http.client
import os
import re
from urllib.parse import urlsplit

import pytest

from dashboard_fixtures import ROOT, dashboard_process, url, wet_server  # noqa: F401 (fixtures)
from gouge.dashboard.origins import parse_origin, served_origins

STATIC = ROOT / "client_py" / "gouge" / "dashboard" / "static"
UPGRADE = {"Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13"}


def request(url, path, headers=None):
    """(status, headers, body) of GET `path` on the dashboard at `url`;
    `headers` may set Host and Origin as any client could."""
    parts = urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    try:
        conn.request("GET", path, headers=headers or {})
        r = conn.getresponse()
        body = b"" if r.status == 101 else r.read()  # after a 101 the socket speaks WebSocket
        return r.status, r.headers, body.decode()
    finally:
        conn.close()


def upgrade(url, origin, host=None, token=True):
    """(status, body) of a WebSocket upgrade from `origin`, with Host `host`."""
    parts = urlsplit(url)
    headers = dict(UPGRADE, Origin=origin, Host=host or parts.netloc,
                   **{"Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode()})
    status, _, body = request(url, "/ws" + ("?" + parts.query if token else ""), headers)
    return status, body


def token_query(url):
    return "?" + urlsplit(url).query


def test_every_response_carries_the_security_headers(url):
    query = token_query(url)
    for path in ("/" + query, "/static/dashboard.js" + query, "/static/plots.js" + query,
                 "/static/dashboard.css" + query, "/", "/static/nothing.js" + query):
        status, headers, _ = request(url, path)
        csp = headers.get("Content-Security-Policy", "")
        directives = dict(d.strip().split(" ", 1) for d in csp.split(";") if d.strip())
        assert directives.get("default-src") == "'none'", (path, status, csp)
        assert directives.get("script-src") == "'self'", (path, csp)
        assert directives.get("connect-src") == "'self'", (path, csp)
        assert directives.get("frame-ancestors") == "'none'", (path, csp)
        assert "unsafe" not in csp, (path, csp)
        assert headers.get("X-Frame-Options") == "DENY", (path, status)
        assert headers.get("X-Content-Type-Options") == "nosniff", (path, status)
    status, headers, _ = request(url, "/ws" + query, dict(UPGRADE, **{
        "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode(), "Origin": url.split("/?")[0]}))
    assert status == 101 and headers.get("X-Frame-Options") == "DENY"


def test_the_page_needs_nothing_its_policy_forbids():
    """No inline script, handler attribute or style: what 'self' alone allows
    (the browser tests run the page under the policy)."""
    html = (STATIC / "index.html").read_text()
    for tag in re.findall(r"<script\b[^>]*>(.*?)</script>", html, re.S):
        assert tag.strip() == "", "inline script"
    assert all(" src=" in t for t in re.findall(r"<script\b[^>]*>", html))
    assert not re.search(r"\son[a-z]+\s*=", html, re.I), "an inline event handler"
    assert not re.search(r"<style\b|\sstyle\s*=", html, re.I), "an inline style"
    for script in ("dashboard.js", "plots.js"):
        text = (STATIC / script).read_text()
        assert not re.search(r"\beval\s*\(|new Function\s*\(", text), script


def test_a_rebinding_origin_is_refused_before_the_token(url):
    """DNS rebinding: a page of evil.example whose name now resolves to
    127.0.0.1 sends Host and Origin evil.example alike. Refused for its
    Origin, whether it has the token or not (so the token is not what stops
    it), while the page's own Origins still get the socket."""
    port = urlsplit(url).port
    spoofed = f"evil.example:{port}"
    for token in (True, False):
        status, body = upgrade(url, f"http://{spoofed}", host=spoofed, token=token)
        assert status == 403 and "Origin 'http://evil.example:" in body and "token" not in body, body
    status, body = upgrade(url, "http://evil.example", token=True)
    assert status == 403 and "Origin" in body
    for own in (f"http://127.0.0.1:{port}", f"http://localhost:{port}"):
        assert upgrade(url, own)[0] == 101, own
        assert upgrade(url, own, host=spoofed)[0] == 101, own  # Host plays no part
    assert upgrade(url, f"http://127.0.0.1:{port + 1}")[0] == 403  # another port is another site


def test_an_allowed_origin_is_accepted_and_no_other(wet_server):
    with dashboard_process(wet_server.endpoint, options=["--allowed-origin", "HTTP://LocalHost:9000/"]) as u:
        assert upgrade(u, "http://localhost:9000", host="localhost:9000")[0] == 101
        assert upgrade(u, "http://localhost:9001", host="localhost:9001")[0] == 403
        assert upgrade(u, u.split("/?")[0])[0] == 101


def test_served_origins_follow_the_configured_address():
    assert served_origins("127.0.0.1", 8765) == {"http://127.0.0.1:8765", "http://localhost:8765"}
    assert served_origins("::1", 80) == {"http://[::1]", "http://localhost"}
    assert served_origins("node42", 8765) == {"http://node42:8765"}
    assert served_origins("0.0.0.0", 8765, ["http://node42.example:8765"]) == {"http://node42.example:8765"}
    with pytest.raises(ValueError, match="wildcard address; name the addresses .* --allowed-origin"):
        served_origins("0.0.0.0", 8765)


def test_named_origins_are_written_as_browsers_send_them():
    assert parse_origin("HTTP://LocalHost:9000/") == "http://localhost:9000"
    assert parse_origin("https://dash.example:443") == "https://dash.example"
    for bad in ("localhost:9000", "ftp://x", "http://x/page", "http://x:99999", "http://"):
        with pytest.raises(ValueError, match="allowed scheme://host"):
            parse_origin(bad)
