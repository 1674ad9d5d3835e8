"""The relay: serves the page (``static/``) and ``/ws``, fans the bus out to every page, publishes their drags.

Binary WebSocket messages to the page are bus frames exactly as on the wire
(docs/wire-format.md), already checked by the feed; text messages are the relay's own
JSON (``{"type": "status", ...}``). The page sends JSON pointer events back.
"""

import asyncio
import json
import socket
import time
from importlib.resources import files
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSMsgType, web

from trackcore.bus import Publisher
from trackcore.errors import TrackError
from trackcore.nodes.viewer import pointer
from trackcore.nodes.viewer.feed import Feed
from trackcore.nodes.viewer.outbox import Outbox

STATIC = Path(str(files("trackcore.nodes.viewer") / "static"))
HOST = "127.0.0.1"
STATUS_PERIOD = 0.5
_ORDER = ("skeleton", "meshdef", "frame", "mesh", "heartbeat")


class ViewerError(TrackError):
    """The viewer cannot serve (port taken, static files missing)."""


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
        sender = asyncio.get_running_loop().create_task(_send(websocket, outbox))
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


async def _send(websocket, outbox):
    try:
        while not websocket.closed:
            for payload in await outbox.take():
                if isinstance(payload, bytes):
                    await websocket.send_bytes(payload)
                else:
                    await websocket.send_str(payload)
    except ConnectionError:
        pass


async def _index(request):
    return web.FileResponse(STATIC / "index.html")


async def _no_cache(request, response):
    response.headers["Cache-Control"] = "no-store"


def _loopback(authority):
    """True for ``127.0.0.1[:port]``, ``localhost[:port]`` or ``[::1][:port]``."""
    try:
        host = urlsplit(f"//{authority}").hostname
    except ValueError:
        return False
    return host in ("127.0.0.1", "localhost", "::1")


@web.middleware
async def _same_machine(request, handler):
    """Refuse what a web page from elsewhere could ask: another Host (DNS rebinding), or a
    WebSocket opened from another origin (browsers let any site open one to 127.0.0.1)."""
    origin = request.headers.get("Origin")
    if not _loopback(request.host) or (origin is not None and not _loopback(origin.partition("://")[2])):
        raise web.HTTPForbidden(text="the viewer answers pages of 127.0.0.1 only")
    return await handler(request)


def application(relay):
    """The aiohttp app: the page at ``/``, its files under ``/static/``, ``/ws`` and ``/status``."""
    app = web.Application(middlewares=[_same_machine])
    app.router.add_get("/", _index)
    app.router.add_get("/ws", relay.page)
    app.router.add_get("/status", lambda request: web.json_response(relay.status()))
    app.router.add_static("/static/", STATIC)
    app.on_response_prepare.append(_no_cache)
    return app


def _listen(port):
    listener = socket.socket()
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # a restarted viewer gets its port back at once
    try:
        listener.bind((HOST, port))
    except OSError as error:
        listener.close()
        raise ViewerError(f"cannot serve on {HOST}:{port}: {error.strerror or error}") from None
    return listener


async def serve(config, port, stopping, ready=lambda url: None, daemon=None):
    """Serve on 127.0.0.1:``port`` (0: any free port) until ``stopping`` (an asyncio.Event) is set.

    ``daemon``: the node name of a device daemon to send Ctrl-drags to (None: publish them here).
    """
    if not (STATIC / "index.html").is_file():
        raise ViewerError(f"the page is missing: {STATIC / 'index.html'}")
    listener = _listen(port)
    bound = listener.getsockname()[1]
    with Publisher(f"view-{bound}", config, linger=0.5) as publisher:
        relay = Relay(config, publisher, daemon)
        runner = web.AppRunner(application(relay), handle_signals=False, access_log=None)
        await runner.setup()
        await web.SockSite(runner, listener).start()
        tasks = [asyncio.get_running_loop().create_task(job) for job in (relay.feed.run(), relay.tick())]
        ready(f"http://{HOST}:{bound}/")
        try:
            await stopping.wait()
        finally:
            await relay.close_pages()
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            await runner.cleanup()
    return relay
