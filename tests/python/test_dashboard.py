"""The browser view against a real server: headless Chromium (selenium) on the
page `python -m gouge dashboard` serves."""
import asyncio
import time
import urllib.error
import urllib.request

import pytest

from dashboard_fixtures import browser_available, chromium, dashboard_process
from gouge import Server

pytestmark = pytest.mark.skipif(not browser_available(), reason="needs chromium and chromium-driver")


@pytest.fixture(scope="module")
def wet_server(wet_scene_file, cache_dir):
    with Server(scene=wet_scene_file, cache=cache_dir) as s:
        yield s


@pytest.fixture(scope="module")
def url(wet_server):
    with dashboard_process(wet_server.endpoint) as u:
        yield u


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
    box = browser.find_element("id", element_id)
    box.clear()
    box.send_keys(value)


def test_page_needs_the_token(url, browser):
    base = url.split("?")[0]
    for bad in (base, base + "?token=wrong", base + "static/dashboard.js"):
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(bad, timeout=10)
        assert e.value.code == 403
    assert browser.title == "Gouge dashboard"
    wait(browser, lambda d: text_of(d, "connection") == "connected", message="page never connected")
    assert "pytest-wet" in text_of(browser, "scene")


def test_websocket_from_another_origin_is_refused(url):
    import aiohttp

    ws_url = url.replace("http://", "ws://").replace("/?token", "/ws?token")

    async def attempt(origin):
        async with aiohttp.ClientSession() as session:
            try:
                async with session.ws_connect(ws_url, headers={"Origin": origin}) as ws:
                    hello = await ws.receive_json(timeout=10)
                    return hello["type"]
            except aiohttp.WSServerHandshakeError as e:
                return e.status

    assert asyncio.run(attempt("http://evil.example")) == 403
    assert asyncio.run(attempt(url.split("/?")[0])) == "hello"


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
