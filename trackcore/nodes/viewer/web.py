"""What the web pages' servers share (the viewer and the studio): loopback only, static files, sending.

Both serve on 127.0.0.1 only and refuse what a web page from elsewhere could ask: another
``Host`` (DNS rebinding) and a WebSocket opened from another origin (browsers let any site
open one to 127.0.0.1). The viewer's page code in ``static/`` is served to both at
``/static/``, so the studio draws the figure with the very same modules.
"""

import asyncio
import signal
import socket
from importlib.resources import files
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import web

from trackcore.errors import TrackError

STATIC = Path(str(files("trackcore.nodes.viewer") / "static"))
HOST = "127.0.0.1"


class ServeError(TrackError):
    """A page cannot be served (port taken, static files missing)."""


def loopback(authority):
    """True for ``127.0.0.1[:port]``, ``localhost[:port]`` or ``[::1][:port]``."""
    try:
        host = urlsplit(f"//{authority}").hostname
    except ValueError:
        return False
    return host in ("127.0.0.1", "localhost", "::1")


def same_machine(name):
    """A middleware refusing requests that do not come from a page of this machine (403)."""

    @web.middleware
    async def guard(request, handler):
        origin = request.headers.get("Origin")
        if not loopback(request.host) or (origin is not None and not loopback(origin.partition("://")[2])):
            raise web.HTTPForbidden(text=f"the {name} answers pages of 127.0.0.1 only")
        return await handler(request)

    return guard


async def _no_cache(request, response):
    response.headers["Cache-Control"] = "no-store"


def application(name, index):
    """An app guarded by :func:`same_machine`, ``index`` (a file) at ``/``, the shared page code at ``/static/``."""
    if not Path(index).is_file():
        raise ServeError(f"the page is missing: {index}")

    async def page(request):
        return web.FileResponse(index)

    app = web.Application(middlewares=[same_machine(name)])
    app.router.add_get("/", page)
    app.router.add_static("/static/", STATIC)
    app.on_response_prepare.append(_no_cache)
    return app


def listen(port):
    """A TCP socket bound to 127.0.0.1:``port`` (0: any free port), or a ServeError saying why not."""
    listener = socket.socket()
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # a restarted server gets its port back at once
    try:
        listener.bind((HOST, port))
    except OSError as error:
        listener.close()
        raise ServeError(f"cannot serve on {HOST}:{port}: {error.strerror or error}") from None
    return listener


async def start(app, listener):
    """Serve ``app`` on ``listener``; returns the runner to clean up."""
    runner = web.AppRunner(app, handle_signals=False, access_log=None)
    await runner.setup()
    await web.SockSite(runner, listener).start()
    return runner


async def send_all(websocket, outbox):
    """Send what ``outbox`` holds until the socket closes: bytes as binary, text as text messages."""
    try:
        while not websocket.closed:
            for payload in await outbox.take():
                if isinstance(payload, bytes):
                    await websocket.send_bytes(payload)
                else:
                    await websocket.send_str(payload)
    except ConnectionError:
        pass


def run_until_signalled(serve):
    """``asyncio.run`` of ``serve(stopping)`` (a coroutine function), ``stopping`` set by SIGINT or SIGTERM."""

    async def main():
        stopping = asyncio.Event()
        loop = asyncio.get_running_loop()
        for number in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(number, stopping.set)
        return await serve(stopping)

    return asyncio.run(main())
