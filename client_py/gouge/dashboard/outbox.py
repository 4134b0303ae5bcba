"""One page's messages on their way out: a bounded queue and its own writer.

The bridge hands every message to every page's outbox and never waits: a
page that reads slowly (a frozen tab, a congested link) fills only its own
queue, and once that holds CAPACITY messages the oldest is dropped for the
newest, so the page catches up on the present rather than the past and
what it holds stays bounded. A page that accepts nothing at all for
SEND_TIMEOUT seconds is given up on (its connection cut), so it does not
hold its buffers for ever. The other pages are not affected either way.
"""
from __future__ import annotations

import asyncio
import logging
from typing import Any, Awaitable, Callable, Dict, Optional

CAPACITY = 8          # messages waiting for one page: under a second of updates plus a snapshot
SEND_TIMEOUT = 30.0   # seconds one message may take to be accepted before the page is cut off

log = logging.getLogger(__name__)

Message = Dict[str, Any]


class PageOutbox:
    """`send(message)` writes to the page (waiting while its connection is
    full); `cut()` ends the connection at once, without a goodbye (a closing
    handshake would wait on the same full connection)."""

    def __init__(self, send: Callable[[Message], Awaitable[None]], cut: Callable[[], None],
                 capacity: int = CAPACITY, send_timeout: float = SEND_TIMEOUT):
        if capacity < 1:
            raise ValueError(f"outbox capacity = {capacity}: allowed 1 or more")
        self._send, self._cut = send, cut
        self.capacity, self.send_timeout = capacity, send_timeout
        self._queue: asyncio.Queue = asyncio.Queue()
        self._writer: Optional[asyncio.Task] = None
        self.offered = self.sent = self.dropped = 0
        self.most_queued = 0      # the longest the queue has been
        self.cut_off = False      # given up on: it accepted nothing for send_timeout

    @property
    def queued(self) -> int:
        return self._queue.qsize()

    def offer(self, message: Message) -> None:
        """Queues a message for the page; never waits."""
        self.offered += 1
        if self._queue.qsize() >= self.capacity:
            self._queue.get_nowait()
            self.dropped += 1
        self._queue.put_nowait(message)
        self.most_queued = max(self.most_queued, self._queue.qsize())

    def start(self, first: Optional[Message] = None) -> None:
        """Starts writing, `first` before anything queued."""
        self._writer = asyncio.create_task(self._write(first))

    async def stop(self) -> None:
        if self._writer is not None:
            self._writer.cancel()
            await asyncio.gather(self._writer, return_exceptions=True)
        if self.dropped:
            log.warning("gouge dashboard: a page read too slowly: %d of %d messages dropped%s",
                        self.dropped, self.offered,
                        f"; cut off after {self.send_timeout:g} s without reading"
                        if self.cut_off else "")

    async def _write(self, first: Optional[Message]) -> None:
        try:
            if first is not None:
                await self._deliver(first)
            while True:
                await self._deliver(await self._queue.get())
        except asyncio.TimeoutError:
            self.cut_off = True
            self._cut()
        except (ConnectionError, RuntimeError):
            pass  # the page has gone; the web layer forgets it

    async def _deliver(self, message: Message) -> None:
        await asyncio.wait_for(self._send(message), self.send_timeout)
        self.sent += 1
