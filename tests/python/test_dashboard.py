"""The browser view against a real server: headless Chromium (selenium) on the
page `python -m gouge dashboard` serves."""
import asyncio
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import pytest

from dashboard_fixtures import ROOT, browser_available, chromium, dashboard_process, url, wet_server  # noqa: F401 (fixtures)
from dashboard_fixtures import receive_updates
from gouge import Client, Server
from gouge.dashboard.bridge import FRAMES_PER_UPDATE, UPDATES_PER_SECOND, thin

pytestmark = pytest.mark.skipif(not browser_available(), reason="needs chromium and chromium-driver")


@pytest.fixture(scope="module")
def browser(url):
    driver = chromium()
    driver.get(url)
    yield driver
    driver.quit()


@pytest.fixture
def control(wet_server):
    with wet_server.client() as c:
        yield c


def wait(browser, predicate, timeout=20.0, message=""):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(browser, timeout, poll_frequency=0.1).until(lambda d: predicate(d), message)


def text_of(browser, element_id):
    return browser.find_element("id", element_id).text


def type_into(browser, element_id, value):
    """Types `value` over the field as a person does. Its first keystrokes
    mark it edited (a load field then no longer follows the server): a
    WebDriver clear() fires no input event, and a load update that arrived
    between it and the typing put the server's value back in front of the
    typed one ("2" + "3" sent 23 MPa)."""
    from selenium.webdriver.common.keys import Keys

    box = browser.find_element("id", element_id)
    box.send_keys(Keys.END, "0", Keys.BACKSPACE)
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(value)


def ws_url_of(url, token=True):
    """The page's WebSocket address (with its token, or none)."""
    base = url.split("/?")[0].replace("http://", "ws://")
    return base + "/ws" + ("?" + url.split("?", 1)[1] if token else "")


def origin_of(url):
    return url.split("/?")[0]


async def ws_attempt(ws_url, origin):
    """The hello's type if the upgrade is accepted, else the HTTP status of the refusal."""
    import aiohttp

    async with aiohttp.ClientSession() as session:
        try:
            async with session.ws_connect(ws_url, headers={"Origin": origin}) as ws:
                hello = await ws.receive_json(timeout=10)
                return hello["type"]
        except aiohttp.WSServerHandshakeError as e:
            return e.status


def process_state(pid):
    """The state letter of process `pid` (R, S, Z, ...), or None once it is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


def children_named(parent, name):
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        comm, rest = stat[stat.index("(") + 1:stat.rindex(")")], stat.rsplit(")", 1)[1].split()
        if comm == name[:15] and int(rest[1]) == parent:
            found.append(int(entry.name))
    return found


def until(predicate, timeout, message):
    """Polls predicate() until true (the server-side twin of wait())."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, message
        time.sleep(0.05)


def test_page_needs_the_token(url, browser):
    base = url.split("?")[0]
    for bad in (base, base + "?token=wrong", base + "static/dashboard.js"):
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(bad, timeout=10)
        assert e.value.code == 403
    assert browser.title == "Gouge dashboard"
    wait(browser, lambda d: text_of(d, "connection") == "connected", message="page never connected")
    assert "pytest-wet" in text_of(browser, "scene")


def test_the_page_runs_under_its_content_security_policy(url, browser):
    """The page connects and draws with no policy violation in the console,
    and the policy is in force: an inline script added to it does not run."""
    wait(browser, lambda d: text_of(d, "connection") == "connected", message="page never connected")
    violations = [e["message"] for e in browser.get_log("browser") if "Content Security Policy" in e["message"]]
    assert violations == []
    browser.execute_script("const s = document.createElement('script');"
                           "s.textContent = 'window.inlineRan = true;'; document.body.appendChild(s);")
    assert browser.execute_script("return window.inlineRan === true") is False
    wait(browser, lambda d: any("Content Security Policy" in e["message"] for e in d.get_log("browser")),
         timeout=5, message="the inline script ran or was refused without a word")


def test_websocket_from_another_origin_is_refused(url):
    ws_url = url.replace("http://", "ws://").replace("/?token", "/ws?token")
    assert asyncio.run(ws_attempt(ws_url, "http://evil.example")) == 403
    assert asyncio.run(ws_attempt(ws_url, origin_of(url))) == "hello"


def test_websocket_without_the_token_is_refused(url):
    """The WebSocket, from the page's own Origin, needs the token as the page does."""
    own = origin_of(url)
    no_token = ws_url_of(url, token=False)
    assert asyncio.run(ws_attempt(no_token, own)) == 403
    assert asyncio.run(ws_attempt(no_token + "?token=", own)) == 403
    assert asyncio.run(ws_attempt(no_token + "?token=wrong", own)) == 403
    assert asyncio.run(ws_attempt(ws_url_of(url), own)) == "hello"


def test_thin_keeps_the_newest_and_spaces_the_rest_evenly():
    frames = [{"seq": i} for i in range(100)]
    kept = [f["seq"] for f in thin(frames, 40)]
    assert len(kept) <= 40 and kept[-1] == 99
    assert set(b - a for a, b in zip(kept, kept[1:])) == {3}  # ceil(100 / 40)
    assert kept[0] == 0
    assert [f["seq"] for f in thin(frames[:41], 40)] == list(range(0, 41, 2))
    assert thin(frames[:40], 40) == frames[:40]  # few enough: all of them
    assert thin(frames[:1], 1) == frames[:1] and thin([], 40) == []
    assert [f["seq"] for f in thin(frames, 1)] == [99]
    assert [f["seq"] for f in thin(frames[:10], 3)] == [1, 5, 9]


def test_websocket_updates_are_limited_to_ten_a_second(server):
    """A server publishing frames far faster than ten a second: a page gets
    about UPDATES_PER_SECOND updates a second, each with at most
    FRAMES_PER_UPDATE frames in order, far fewer than the server sent."""
    seconds = 3.0

    with dashboard_process(server.endpoint) as url, server.client() as c:
        every = c.set_stream()["every"]
        c.start_run(duration=1e6)
        try:
            until(lambda: c.query().step > 20 * every, 20, "the run did not start")
            before = c.query().step
            hello, updates = asyncio.run(receive_updates(ws_url_of(url), origin_of(url), seconds))
            published = (c.query().step - before) // every
        finally:
            c.stop()
    assert hello["type"] == "hello" and hello["updates_per_second"] == UPDATES_PER_SECOND == 10
    assert published > 20 * seconds, f"the server published only {published} frames: too slow to test"
    assert 0.5 * UPDATES_PER_SECOND * seconds <= len(updates) <= UPDATES_PER_SECOND * seconds + 2, \
        f"{len(updates)} updates in {seconds} s"
    assert len(updates) < published / 3
    forwarded = updates[-1]["frames_in"] - updates[0]["frames_in"]
    assert forwarded > 3 * len(updates)  # the bridge itself saw the server's cadence
    sizes = [len(u["frames"]) for u in updates]
    assert max(sizes) <= FRAMES_PER_UPDATE and min(sizes) >= 1
    seqs = [f["seq"] for u in updates for f in u["frames"]]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    assert sum(sizes) < forwarded  # thinned: not every frame was passed on


def test_plots_receive_frames(browser, control):
    control.start_run(duration=1e6)
    try:
        wait(browser, lambda d: int(text_of(d, "frames_count")) > 5, message="no frames reached the page")
        first = int(text_of(browser, "frames_count"))
        wait(browser, lambda d: int(text_of(d, "frames_count")) > first + 5, message="frame count stuck")
        wait(browser, lambda d: text_of(d, "status") == "running")
    finally:
        control.stop()


def test_setting_p_inj_in_the_page_reaches_the_server(browser, control):
    type_into(browser, "p_inj", "3")  # MPa
    assert "0.0003 E" in text_of(browser, "nd_p_inj")  # the nondimensional value beside it
    browser.find_element("id", "set_load").click()
    wait(browser, lambda d: control.query().p_inj == pytest.approx(3e-4), message="P_inj not set")
    assert "set at step" in text_of(browser, "ok_set_load")


def test_a_refused_value_shows_the_servers_message_next_to_it(browser, control):
    before = control.query().p_inj
    type_into(browser, "p_inj", "20")  # above sigma_n = 10 MPa
    browser.find_element("id", "set_load").click()
    wait(browser, lambda d: "p_inj < sigma_n" in text_of(d, "err_p_inj"),
         message="the server's refusal was not shown next to P_inj")
    assert "set_load.p_inj" in text_of(browser, "err_p_inj")
    assert control.query().p_inj == before


def test_shut_in_button_returns_p_inj_to_the_background(browser, control):
    control.set_load(p_inj=4e-4)
    type_into(browser, "background", "1.5")  # MPa
    browser.find_element("id", "shut_in").click()
    wait(browser, lambda d: control.query().p_inj == pytest.approx(1.5e-4), message="not shut in")
    assert text_of(browser, "err_shut_in") == ""


def test_traffic_light_switches_on_and_refuses_bad_thresholds(browser, control):
    type_into(browser, "tl_amber", "5")
    type_into(browser, "tl_red", "1")  # red below amber
    browser.find_element("id", "tl_on").click()
    wait(browser, lambda d: "amber < red" in text_of(d, "err_traffic_light"))
    type_into(browser, "tl_red", "50")
    browser.find_element("id", "tl_on").click()
    wait(browser, lambda d: text_of(d, "light") in ("green", "amber", "red"))
    browser.find_element("id", "tl_off").click()
    wait(browser, lambda d: text_of(d, "light") == "off")


def test_traffic_light_shuts_in_on_red(browser, control):
    control.set_load(tau=0.35e-3, p_inj=3e-4)  # mu = 0.5: the layer slides
    type_into(browser, "tl_amber", "1e-4")  # m/s
    type_into(browser, "tl_red", "2e-4")
    type_into(browser, "tl_background", "1")  # MPa
    type_into(browser, "tl_pmax", "5")
    browser.find_element("id", "tl_on").click()
    control.start_run(duration=1e6)
    try:
        wait(browser, lambda d: text_of(d, "light") == "red", message="the light never turned red")
        wait(browser, lambda d: control.query().p_inj == pytest.approx(1e-4), message="not shut in")
    finally:
        browser.find_element("id", "tl_off").click()
        control.stop()
        control.set_load(tau=0.2e-3)
    wait(browser, lambda d: text_of(d, "light") == "off")


def test_layer_can_be_coloured_by_pore_pressure(browser):
    browser.find_element("css selector", "input[name='colour'][value='pressure']").click()
    wait(browser, lambda d: "MPa (red)" in text_of(d, "layer_scale"), timeout=10,
         message="no pressure scale: the snapshot carried no pressure grid")
    browser.find_element("css selector", "input[name='colour'][value='vx']").click()
    assert "m/s (red)" in text_of(browser, "layer_scale")


def test_run_pause_resume_stop_buttons(browser, control):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait

    def click(button):
        WebDriverWait(browser, 10).until(EC.element_to_be_clickable((By.ID, button))).click()

    def page_status(text):
        WebDriverWait(browser, 20, poll_frequency=0.1).until(
            EC.text_to_be_present_in_element((By.ID, "status"), text),
            f"the page's run status never showed {text!r} (shows {text_of(browser, 'status')!r})")

    wait(browser, lambda d: text_of(d, "connection") == "connected")
    assert control.status().state == "idle"
    finished_before = len(browser.find_elements(By.CSS_SELECTOR, "#events li.run_finished"))
    started_before = len(browser.find_elements(By.CSS_SELECTOR, "#events li.run_started"))
    # 1e6 t0 in seconds: the run goes on until Stop.
    type_into(browser, "duration", f"{1e6 * control.info().units.time_s:.6g}")
    assert text_of(browser, "nd_duration") == "= 1000000 t0"
    page_status("idle")
    try:
        click("run")
        wait(browser, lambda d: control.status().state == "running", message="Run did not start a run")
        first = control.query().step
        wait(browser, lambda d: control.query().step > first + 100, message="the step is not rising")
        page_status("running")
        WebDriverWait(browser, 20).until(lambda d: len(d.find_elements(
            By.CSS_SELECTOR, "#events li.run_started")) > started_before, "no run_started in the log")
        run_id = control.status().run_id

        click("pause")
        wait(browser, lambda d: control.status().state == "paused", message="Pause did not pause")
        held = control.query()
        assert held.state_hash != 0  # only given while the layer stands still
        page_status("paused")
        # The layer view's next snapshot, taken while paused, is of the held step.
        WebDriverWait(browser, 20, poll_frequency=0.1).until(
            EC.text_to_be_present_in_element((By.ID, "layer_step"), f"step {held.step};"),
            f"no snapshot at the held step {held.step}")
        again = control.query()
        assert (again.step, again.state_hash, again.status.run_id) == (held.step, held.state_hash, run_id)

        click("resume")
        wait(browser, lambda d: control.query().step > held.step + 100, message="Resume did not resume")
        assert control.status().state == "running" and control.status().run_id == run_id
        page_status("running")

        click("stop")
        wait(browser, lambda d: control.status().state == "idle", message="Stop did not stop the run")
        status = control.status()
        assert (status.last_finished, status.last_reason) == (run_id, "stopped")
        WebDriverWait(browser, 20).until(lambda d: len(d.find_elements(
            By.CSS_SELECTOR, "#events li.run_finished")) > finished_before, "no run_finished in the log")
        newest = browser.find_element(By.CSS_SELECTOR, "#events li.run_finished")
        assert "run_finished — stopped" in newest.text
        page_status("idle")
        assert text_of(browser, "err_run") == ""
    finally:
        control.stop()


def test_closing_the_page_leaves_the_simulation_running(url, control):
    driver = chromium()
    driver.get(url)
    wait(driver, lambda d: text_of(d, "connection") == "connected")
    control.start_run(duration=1e6)
    driver.quit()
    time.sleep(1.0)
    s1 = control.query()
    time.sleep(0.5)
    s2 = control.query()
    control.stop()
    assert s1.status.state == "running" and s2.step > s1.step


@contextmanager
def scene_dashboard(scene_file, cache_dir):
    """`python -m gouge dashboard --scene S`; yields (process, URL, the server's
    endpoint, its pid, its temporary folder). Afterwards kills whatever of the two is still running."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"), PYTHONUNBUFFERED="1")
    process = subprocess.Popen([sys.executable, "-m", "gouge", "dashboard", "--scene", str(scene_file),
                                "--cache", str(cache_dir), "--port", "0"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, env=env)
    server_pid = server_tmp = None
    try:
        url = endpoint = None
        seen, deadline = [], time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            line = process.stdout.readline()
            if not line and process.poll() is not None:
                break
            seen.append(line)
            if m := re.search(r" at (tcp://127\.0\.0\.1:\d+):", line):
                endpoint = m.group(1)
            if m := re.search(r"(http://127\.0\.0\.1:\d+/\?token=\w+)", line):
                url = m.group(1)
        assert url and endpoint, "dashboard did not print its endpoint and URL:\n" + "".join(seen)
        servers = children_named(process.pid, "gouge-server")
        assert len(servers) == 1, f"gouge-server children of the dashboard: {servers}"
        server_pid = servers[0]
        command = Path(f"/proc/{server_pid}/cmdline").read_bytes().split(b"\0")
        server_tmp = Path(command[command.index(b"--port-file") + 1].decode()).parent
        yield process, url, endpoint, server_pid, server_tmp
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        if server_pid is not None and process_state(server_pid) not in (None, "Z"):
            os.kill(server_pid, signal.SIGKILL)  # the stray server this test made
        if server_tmp is not None:
            shutil.rmtree(server_tmp, ignore_errors=True)  # left by a killed dashboard


def listeners_on(port):
    """Command lines of the processes holding a TCP socket that listens on
    `port`. Asked of the kernel rather than by connecting: once a server is
    gone its ephemeral port may be bound again by any other process (the
    suite's own servers, a sweep's), and a connection would then succeed."""
    inodes = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for row in Path(table).read_text().splitlines()[1:]:
            fields = row.split()
            if int(fields[1].rsplit(":", 1)[1], 16) == port and fields[3] == "0A":  # 0A: LISTEN
                inodes.add(fields[9])
    holders = []
    for fd_dir in Path("/proc").glob("[0-9]*/fd"):
        try:
            links = {os.readlink(fd) for fd in fd_dir.iterdir()}
            if any(f"socket:[{inode}]" in links for inode in inodes):
                holders.append((fd_dir.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode())
        except OSError:
            continue  # a process that ended while being read
    return holders


def assert_server_gone(pid, endpoint, server_tmp):
    until(lambda: process_state(pid) in (None, "Z"), 30,
          f"gouge-server {pid} still running after its dashboard ended")
    # Nothing the server left (a child that inherited its socket) still listens.
    ours = [c for c in listeners_on(int(endpoint.rsplit(":", 1)[1])) if str(server_tmp) in c]
    assert ours == [], f"still listening on {endpoint}: {ours}"


def test_dashboard_with_a_scene_starts_its_server_and_stops_it_when_terminated(scene_file, cache_dir):
    """`python -m gouge dashboard --scene S`: the page works against the server
    it started, and terminating the dashboard (SIGTERM) shuts that server down."""
    with scene_dashboard(scene_file, cache_dir) as (process, url, endpoint, server_pid, server_tmp):
        driver = chromium()
        try:
            driver.get(url)
            assert driver.title == "Gouge dashboard"
            wait(driver, lambda d: text_of(d, "connection") == "connected", message="page never connected")
            assert "pytest-small" in text_of(driver, "scene") and endpoint in text_of(driver, "scene")
            with Client(endpoint, timeout=10) as c:
                c.start_run(duration=1e6)
                wait(driver, lambda d: int(text_of(d, "frames_count")) > 5, message="no frames reached the page")
                wait(driver, lambda d: text_of(d, "status") == "running")
        finally:
            driver.quit()
        process.terminate()
        process.wait(timeout=30)
        assert_server_gone(server_pid, endpoint, server_tmp)
        assert process.returncode == 0  # ended as by Ctrl-C, not killed by the signal


def test_a_killed_dashboard_leaves_no_server_behind(scene_file, cache_dir):
    with scene_dashboard(scene_file, cache_dir) as (process, url, endpoint, server_pid, server_tmp):
        assert process_state(server_pid) not in (None, "Z")
        port = int(endpoint.rsplit(":", 1)[1])
        assert any(str(server_tmp) in c for c in listeners_on(port)), "the live server is not seen listening"
        process.kill()
        assert process.wait(timeout=10) == -signal.SIGKILL
        assert_server_gone(server_pid, endpoint, server_tmp)
