"""The dashboard never does what the person did not ask: its load fields show
the server's loads now (and follow other clients), "Set loads" sends only
what was edited, and a key that may only observe gets a page without
controls."""
import asyncio
import json

import pytest

from dashboard_fixtures import browser_available, chromium, dashboard_process, url, wet_server  # noqa: F401 (fixtures)
from gouge import Server
from gouge import keys as gouge_keys
from test_dashboard import text_of, type_into, wait, ws_url_of, origin_of

pytestmark = pytest.mark.skipif(not browser_available(), reason="needs chromium and chromium-driver")


@pytest.fixture(scope="module")
def browser():
    driver = chromium()
    yield driver
    driver.quit()


@pytest.fixture
def control(wet_server):
    with wet_server.client() as c:
        c.set_load(tau=2e-4, p_inj=0.0)
        yield c


def field(browser, element_id):
    return float(browser.find_element("id", element_id).get_attribute("value"))


def open_page(browser, url):
    browser.get(url)
    wait(browser, lambda d: text_of(d, "connection") == "connected", message="page did not connect")


def load_events(browser):
    return [e.text for e in browser.find_elements("css selector", "#events li.load_changed")]


def test_a_fresh_page_shows_the_servers_loads_now(browser, url, control):
    control.set_load(p_inj=1e-4, tau=2.5e-4)  # 1 MPa, 2.5 MPa: not the scene's starting loads
    open_page(browser, url)
    wait(browser, lambda d: field(d, "p_inj") == pytest.approx(1.0), message="P_inj not the server's")
    assert field(browser, "tau") == pytest.approx(2.5)
    assert "P_inj = 1.000 MPa" in text_of(browser, "now")


def test_changing_tau_alone_leaves_p_inj_alone(browser, url, control):
    control.set_load(p_inj=1e-4)
    open_page(browser, url)
    wait(browser, lambda d: field(d, "p_inj") == pytest.approx(1.0))
    type_into(browser, "tau", "3")  # MPa
    browser.find_element("id", "set_load").click()
    wait(browser, lambda d: control.query().tau == pytest.approx(3e-4), message="tau not set")
    assert control.query().p_inj == pytest.approx(1e-4), "the page changed P_inj it was not asked to"
    # The page's own request, found by its text: the test's set_load above may
    # reach the page's log after it connected, so "the newest" is not it.
    wait(browser, lambda d: any("tau 0.0002 → 0.0003 E" in e for e in load_events(d)),
         message="no load_changed event of the page's request")
    ours = [e for e in load_events(browser) if "tau 0.0002 → 0.0003 E" in e]
    assert len(ours) == 1 and "p_inj" not in ours[0], ours


def test_fields_and_header_follow_another_clients_change_while_idle(browser, url, control):
    open_page(browser, url)
    control.set_load(p_inj=2.5e-4)  # a shut-in or a step by someone else, no run going on
    wait(browser, lambda d: field(d, "p_inj") == pytest.approx(2.5), message="P_inj field stale")
    wait(browser, lambda d: "P_inj = 2.500 MPa" in text_of(d, "now"), message="header stale")
    assert field(browser, "tau") == pytest.approx(2.0)


def test_an_edited_field_is_not_overwritten_while_the_person_types(browser, url, control):
    open_page(browser, url)
    type_into(browser, "p_inj", "4")
    control.set_load(tau=2.2e-4)  # another client; the page follows tau, keeps the typed P_inj
    wait(browser, lambda d: field(d, "tau") == pytest.approx(2.2), message="tau field stale")
    assert field(browser, "p_inj") == pytest.approx(4.0)


def current_event_count(browser, control, p_inj):
    """The page's count of load events once its log holds every event sent so
    far. The fixture's own set_load may still be on its way to the page when
    the page connects; events come in order, so once a change of our own
    (p_inj [E], shown newest first as "p_inj WAS → NOW E") is in the log,
    everything before it is too."""
    control.set_load(p_inj=p_inj)
    marker = f"→ {p_inj:g} E"
    wait(browser, lambda d: any(marker in e for e in load_events(d)), message="marker event not shown")
    return len(load_events(browser))


def test_unchanged_loads_are_not_sent(browser, url, control):
    open_page(browser, url)
    wait(browser, lambda d: field(d, "tau") == pytest.approx(2.0))
    before = current_event_count(browser, control, 0.25e-4)
    type_into(browser, "tau", "2")  # the value it already has
    browser.find_element("id", "set_load").click()
    wait(browser, lambda d: "nothing to change" in text_of(d, "err_set_load"),
         message="an unchanged load was sent, or silently dropped")
    control.set_load(p_inj=0.5e-4)  # a change of its own, to know the page's event log is current
    wait(browser, lambda d: len(load_events(d)) > before)
    assert len(load_events(browser)) == before + 1, "a request with no change reached the server"


def test_shut_in_while_idle_updates_the_field(browser, url, control):
    control.set_load(p_inj=4e-4)
    open_page(browser, url)
    type_into(browser, "background", "1.5")
    browser.find_element("id", "shut_in").click()
    wait(browser, lambda d: field(d, "p_inj") == pytest.approx(1.5), message="field kept the old P_inj")
    assert control.query().tau == pytest.approx(2e-4)


def test_an_open_page_leaves_the_servers_stream_settings_alone(browser, url, control):
    """The page thins what it draws on its own side (the bridge): the frame
    cadence and the run file's, shared by every client, stay as they were."""
    before = control.set_stream()
    open_page(browser, url)
    control.start_run(duration=1e6)
    try:
        wait(browser, lambda d: int(text_of(d, "frames_count")) > 5, message="no frames reached the page")
    finally:
        control.stop()
    assert control.set_stream() == before


# ---------------------------------------------------------------- keys and roles
@pytest.fixture(scope="module")
def keyed(wet_scene_file, cache_dir, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dashboard-keys")
    server_keys = tmp / "keys"
    gouge_keys.keygen("server", server_keys)
    folders = {}
    for name, role in (("admin", "admin"), ("viewer", "observe"), ("pilot", "steer")):
        folder = tmp / name
        public, _ = gouge_keys.keygen(name, folder)
        (folder / "server.key").write_bytes((server_keys / "server.key").read_bytes())
        gouge_keys.authorize(public, server_keys, role)
        folders[name] = folder
    with Server(scene=wet_scene_file, cache=cache_dir, keys=server_keys,
                client_keys=folders["admin"]) as s:
        yield s, folders


def test_an_observe_key_gets_a_page_without_controls(browser, keyed):
    server, folders = keyed
    with dashboard_process(server.endpoint, options=("--keys", str(folders["viewer"]))) as u:
        open_page(browser, u)
        wait(browser, lambda d: d.find_element("id", "observing").is_displayed(),
             message="no note that this key only observes")
        assert not browser.find_element("id", "set_load").is_displayed()
        assert not browser.find_element("id", "shut_in").is_displayed()
        reply = asyncio.run(send_control(u, {"op": "set_load", "args": {"p_inj": 1e-4}}))
    assert reply["ok"] is False and "may only observe" in reply["error"]["message"]
    with server.client(keys=folders["viewer"]) as viewer:
        assert viewer.query().p_inj == 0.0


def test_a_steer_key_gets_the_controls_and_they_work(browser, keyed):
    server, folders = keyed
    with dashboard_process(server.endpoint, options=("--keys", str(folders["pilot"]))) as u:
        open_page(browser, u)
        assert browser.find_element("id", "set_load").is_displayed()
        assert not browser.find_element("id", "observing").is_displayed()
        type_into(browser, "p_inj", "0.5")
        browser.find_element("id", "set_load").click()
        with server.client(keys=folders["pilot"]) as pilot:
            wait(browser, lambda d: pilot.query().p_inj == pytest.approx(5e-5), message="not set")
            assert pilot.query().tau == pytest.approx(2e-4)


async def send_control(url, message):
    """One control message over the page's WebSocket; returns its reply."""
    import aiohttp

    async with aiohttp.ClientSession() as session:
        async with session.ws_connect(ws_url_of(url), headers={"Origin": origin_of(url)}) as ws:
            await ws.send_str(json.dumps({"id": 1, **message}))
            while True:
                m = await ws.receive_json(timeout=10)
                if m["type"] == "reply":
                    return m
