"""A page that stops reading costs only itself: the other pages go on at
their rate, and what is held for the slow one stays bounded."""
import asyncio

import pytest

pytest.importorskip("aiohttp")

from gouge.dashboard.bridge import UPDATES_PER_SECOND, Bridge  # noqa: E402
from gouge.dashboard.outbox import PageOutbox  # noqa: E402
from gouge.dashboard.web import new_token, serve  # noqa: E402
from stalled_page_probe import healthy_rates, open_stalled_page, ws_address  # noqa: E402


async def served(bridge, scenario):
    """Runs the dashboard's web side in this loop (as `python -m gouge
    dashboard` does), then scenario(url); returns what scenario returns."""
    ready = asyncio.get_running_loop().create_future()
    serving = asyncio.create_task(serve(bridge, new_token(), ready=ready.set_result))
    try:
        return await scenario(await asyncio.wait_for(ready, 30))
    finally:
        serving.cancel()
        await asyncio.gather(serving, return_exceptions=True)


def test_a_stalled_page_does_not_starve_another(server):
    """The healthy page's rate is measured alone and then with a page open
    that never reads. Before each page had its own outbox, the bridge waited
    on the stalled page's full connection and the healthy page got 0
    updates a second once that connection's buffers were full (a second or
    two with the probe's small TCP segments).

    Tolerance: with the stalled page open, at least 70 % of the rate alone.
    The stalled page costs the bridge one queue operation per update; what
    moves a 5 s count by more than an update or two is the scheduling of a
    loaded, shared machine (the update-rate test allows half the nominal
    rate for the same reason). Starvation is 0 %."""
    seconds, soak = 5.0, 4.0
    bridge = Bridge(server.endpoint)

    async def scenario(url):
        ws_url, origin = ws_address(url)
        alone, beside, stalled = await healthy_rates(ws_url, origin, seconds, soak,
                                                     lambda: open_stalled_page(ws_url, origin))
        try:
            # The healthy page has closed (its handler may take a moment to
            # see it): the one left is the stalled one.
            for _ in range(100):
                if len(bridge.pages) == 1:
                    break
                await asyncio.sleep(0.05)
            (page,) = bridge.pages
            return alone, beside, page
        finally:
            stalled.close()

    with server.client() as c:
        c.start_run(duration=1e6)
        try:
            alone, beside, page = asyncio.run(served(bridge, scenario))
        finally:
            c.stop()
    assert alone >= 0.5 * UPDATES_PER_SECOND, f"{alone:.1f} updates/s with no stalled page: too slow to judge"
    assert beside >= 0.7 * alone, \
        f"the healthy page got {beside:.1f} updates/s beside a stalled page, {alone:.1f} alone"
    assert page.dropped > 0, f"the stalled page was not stalled: {page.sent} of {page.offered} sent"
    assert page.most_queued <= page.capacity and page.queued <= page.capacity
    assert page.sent + page.dropped + page.queued <= page.offered + 1  # + 1: the hello, sent first


async def never_accepting(message):
    await asyncio.Event().wait()


def test_an_outbox_keeps_the_newest_and_at_most_its_capacity():
    delivered, cuts = [], []
    release = None

    async def scenario():
        nonlocal release
        release = asyncio.Event()

        async def send(message):
            await release.wait()
            delivered.append(message["n"])

        box = PageOutbox(send, cut=lambda: cuts.append(1), capacity=3)
        box.start(first={"n": "hello"})
        await asyncio.sleep(0)  # the writer takes the hello and waits on the page
        for n in range(10):
            box.offer({"n": n})
        assert box.queued == 3 and box.most_queued == 3 and box.dropped == 7
        release.set()
        while box.queued or len(delivered) < 4:
            await asyncio.sleep(0.01)
        await box.stop()
        return box

    box = asyncio.run(scenario())
    assert delivered == ["hello", 7, 8, 9]  # the hello first, then the newest the queue held
    assert (box.offered, box.sent, box.dropped, box.cut_off, cuts) == (10, 4, 7, False, [])


def test_an_outbox_cuts_off_a_page_that_accepts_nothing():
    cuts = []

    async def scenario():
        box = PageOutbox(never_accepting, cut=lambda: cuts.append(1), capacity=2, send_timeout=0.2)
        box.start(first={"type": "hello"})
        for n in range(5):
            box.offer({"n": n})
        await asyncio.sleep(0.5)
        await box.stop()
        return box

    box = asyncio.run(scenario())
    assert box.cut_off and cuts == [1] and box.sent == 0
    assert box.queued == 2 and box.dropped == 3


def test_an_outbox_needs_room_for_one_message():
    with pytest.raises(ValueError, match="capacity = 0: allowed 1 or more"):
        PageOutbox(never_accepting, cut=lambda: None, capacity=0)
