"""A dashboard process and a headless Chromium, for the browser tests and the
screenshot script. Debian's chromium and chromium-driver; selenium is given
/usr/bin/chromedriver explicitly (its own driver manager would download one)."""
import asyncio
import os
import re
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from gouge import Server

ROOT = Path(__file__).resolve().parents[2]
CHROMEDRIVER = "/usr/bin/chromedriver"
CHROMIUM = "/usr/bin/chromium"


@contextmanager
def dashboard_process(endpoint, port=0, options=()):
    """`python -m gouge dashboard --connect endpoint [options]`; yields its URL (with token)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"), PYTHONUNBUFFERED="1")
    process = subprocess.Popen([sys.executable, "-m", "gouge", "dashboard", "--connect", endpoint,
                                "--port", str(port), *options], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, env=env)
    try:
        url, seen, deadline = None, [], time.monotonic() + 30
        while url is None and time.monotonic() < deadline:
            line = process.stdout.readline()
            if not line and process.poll() is not None:
                break
            seen.append(line)
            match = re.search(r"(http://127\.0\.0\.1:\d+/\?token=\w+)", line)
            url = match.group(1) if match else None
        assert url, "dashboard did not print its URL:\n" + "".join(seen)
        yield url
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


async def receive_updates(ws_url, origin, seconds):
    """(hello, the updates received in `seconds` after it) of a page's WebSocket."""
    import aiohttp

    loop = asyncio.get_running_loop()
    updates = []
    async with aiohttp.ClientSession() as session:
        async with session.ws_connect(ws_url, headers={"Origin": origin}) as ws:
            hello = await ws.receive_json(timeout=10)
            end = loop.time() + seconds
            while (left := end - loop.time()) > 0:
                try:
                    m = await ws.receive_json(timeout=left)
                except asyncio.TimeoutError:
                    break
                if m["type"] == "update":
                    updates.append(m)
    return hello, updates


def chromium(width=1500, height=1000):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                 f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})  # the console: CSP violations
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)


def browser_available() -> bool:
    return Path(CHROMEDRIVER).exists() and Path(CHROMIUM).exists()


# The page's server and its dashboard, shared by a test module (import both
# names into it: pytest takes fixtures from the module's namespace).
@pytest.fixture(scope="module")
def wet_server(wet_scene_file, cache_dir):
    with Server(scene=wet_scene_file, cache=cache_dir) as s:
        yield s


@pytest.fixture(scope="module")
def url(wet_server):
    with dashboard_process(wet_server.endpoint) as u:
        yield u
