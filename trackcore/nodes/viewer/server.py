"""The relay: serves the page (``static/``) and ``/ws``, fans the bus out to every page, publishes their drags.

Binary WebSocket messages to the page are bus frames exactly as on the wire
(docs/wire-format.md), already checked by the feed; text messages are the relay's own
JSON (``{"type": "status", ...}``). The page sends JSON pointer events back.
"""

import asyncio
import json
import time

from aiohttp import WSMsgType, web

from trackcore.bus import Publisher
from trackcore.errors import TrackError
from trackcore.nodes.viewer import pointer, web as pages
from trackcore.nodes.viewer.feed import Feed
from trackcore.nodes.viewer.outbox import Outbox

STATUS_PERIOD = 0.5
_ORDER = ("skeleton", "meshdef", "frame", "mesh", "heartbeat")


class Relay:
    """The bus feed, the pages connected now, and what a newly connected page must be sent first."""

    def __init__(self, config, publisher, daemon=None):
        self.config = config
        self.publisher = publisher
        self.daemon = daemon
        self.feed = Feed(config, self._deliver)
        self.latest = {}
        self.outboxes = set()
        self.websockets = set()
        self.pages = 0
        self.input_sent = 0
        self.trackball = daemon is not None or pointer.available()

    def _deliver(self, topic, frame):
        self.latest[topic] = frame
        for outbox in self.outboxes:
            outbox.put(topic, frame)

    def status(self):
        """What the page's status line shows about the relay and the bus, as plain data."""
        now = time.monotonic()
        return {"type": "status", "node": self.publisher.src,
                "bus": {"endpoint": self.config.sub, "alive": self.feed.bus_alive()},
                "nodes": {name: {"state": beat.get("state"), "age": round(now - at, 2)}
                          for name, (beat, at) in self.feed.nodes.items()},
                "received": dict(self.feed.received), "dropped": dict(self.feed.dropped),
                "skipped": dict(self.feed.skipped),
                "pages": len(self.outboxes), "input_sent": self.input_sent, "trackball": self.trackball}

    def _snapshot(self):
        """The newest message of every topic, definitions first, for a page that just connected."""
        return sorted(self.latest.items(), key=lambda item: _ORDER.index(item[0].partition("/")[0]))

    async def page(self, request):
        """One page's WebSocket: a snapshot, then every new message (latest only); pointer events back."""
        websocket = web.WebSocketResponse(heartbeat=10.0, timeout=2.0, max_msg_size=64 * 1024)
        await websocket.prepare(request)
        outbox = Outbox()
        outbox.put("status", json.dumps(self.status()))
        for topic, frame in self._snapshot():
            outbox.put(topic, frame)
        self.outboxes.add(outbox)
        self.websockets.add(websocket)
        self.pages += 1
        drags = self._drags()
        sender = asyncio.get_running_loop().create_task(pages.send_all(websocket, outbox))
        try:
            async for message in websocket:
                if message.type == WSMsgType.TEXT:
                    self._from_page(message.data, drags)
        finally:
            self.outboxes.discard(outbox)
            self.websockets.discard(websocket)
            sender.cancel()
        return websocket

    def _drags(self):
        """Where this page's Ctrl-drags go: a device daemon, the trackball plugin here, or nowhere."""
        if self.daemon is not None:
            return pointer.DaemonPointer(self.publisher, self.daemon)
        return pointer.PointerInput(self.publisher) if self.trackball else None

    def _from_page(self, text, drags):
        try:
            data = json.loads(text)
            if data.get("type") == "pointer" and drags is not None and drags.event(data):
                self.input_sent += 1
        except (ValueError, AttributeError, TrackError):
            self.feed.dropped["bad_page_message"] += 1

    async def tick(self):
        """Every half second: the status to every page, and this node's heartbeat on the bus."""
        while True:
            text = json.dumps(self.status())
            for outbox in self.outboxes:
                outbox.put("status", text)
            self.publisher.beat("running", pages=len(self.outboxes), input_sent=self.input_sent)
            await asyncio.sleep(STATUS_PERIOD)

    async def close_pages(self):
        for websocket in list(self.websockets):
            await websocket.close(code=1001, message=b"viewer stopping")


def application(relay):
    """The aiohttp app: the page at ``/``, its files under ``/static/``, ``/ws`` and ``/status``."""
    app = pages.application("viewer", pages.STATIC / "index.html")
    app.router.add_get("/ws", relay.page)
    app.router.add_get("/status", lambda request: web.json_response(relay.status()))
    return app


async def serve(config, port, stopping, ready=lambda url: None, daemon=None):
    """Serve on 127.0.0.1:``port`` (0: any free port) until ``stopping`` (an asyncio.Event) is set.

    ``daemon``: the node name of a device daemon to send Ctrl-drags to (None: publish them here).
    """
    listener = pages.listen(port)
    bound = listener.getsockname()[1]
    with Publisher(f"view-{bound}", config, linger=0.5) as publisher:
        relay = Relay(config, publisher, daemon)
        runner = await pages.start(application(relay), listener)
        tasks = [asyncio.get_running_loop().create_task(job) for job in (relay.feed.run(), relay.tick())]
        ready(f"http://{pages.HOST}:{bound}/")
        try:
            await stopping.wait()
        finally:
            await relay.close_pages()
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            await runner.cleanup()
    return relay
