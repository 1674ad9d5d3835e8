"""The studio's server: the open session, one WebSocket per page, operations applied in order.

Every page gets the whole session when it connects, then an ``update`` after each change
with the tracks that changed (so two pages stay alike). Operations that may take seconds
(compression, correction, files) run in a worker thread on an immutable snapshot; previews
run there too without holding up the edits, and the newest preview of a page is the one
its Apply applies. A request the server cannot apply gets ``studio/error`` back.
"""

import asyncio
import itertools
import sys
import time
import traceback
from importlib.resources import files
from pathlib import Path

from aiohttp import WSMsgType, web

from trackcore import plugins
from trackcore.bus import messages
from trackcore.errors import TrackError
from trackcore.nodes.studio import operations, protocol
from trackcore.nodes.studio.operations import OperationError
from trackcore.nodes.studio.session import Session, motion_path
from trackcore.nodes.viewer import web as pages
from trackcore.nodes.viewer.outbox import Outbox

STATIC = Path(str(files("trackcore.nodes.studio") / "static"))
MAX_FILES = 500


class Page:
    """One connected page: its socket's outbox, its pending preview, its drags."""

    def __init__(self, number, websocket):
        self.number = number
        self.websocket = websocket
        self.outbox = Outbox()
        self.sent = itertools.count()
        self.pending = None  # (message, Edit, step it was computed from)
        self.previews = 0
        self.pointer = None

    def send(self, kind, fields):
        """Queue a studio message; each gets a slot of its own, so none is ever replaced."""
        self.outbox.put(f"studio#{next(self.sent)}", protocol.frame(kind, fields))


class Studio:
    """The session shared by every page, and the bus side (``live``) when the studio is a bus node."""

    def __init__(self, session, figure, live=None):
        self.session = session
        self.figure = figure
        self.live = live
        self.pages = set()
        self.lock = asyncio.Lock()
        self.numbers = itertools.count(1)
        self.handled = 0
        self.errors = 0
        self.computing = set()  # previews being computed (tasks)

    # -- what the pages are told --------------------------------------------------------------
    def state(self):
        history = self.session.history
        return {"file": None if self.session.path is None else str(self.session.path),
                "history": history.labels(), "position": history.position, "saved": history.saved,
                "dirty": history.dirty, "dropped": history.dropped, "rate": self.session.sequence.rate}

    def opening(self):
        """The ``session`` message: the figure, every track, the history."""
        session = self.session
        sequence = session.sequence
        return {**self.state(), "figure": self.figure,
                "skeleton": messages.skeleton(self.figure, session.hierarchy, sequence.rate or 0.0),
                "pose": [float(x) for x in session.hierarchy.rest_pose], "modes": list(operations.MODES),
                "tracks": protocol.tracks(sequence, sequence.names, session.history.current.originals),
                "order": sequence.names, "live": None if self.live is None else self.live.describe()}

    def _updated(self, before, page, reply, ms, label):
        history = self.session.history
        after = history.current
        tracks, removed = protocol.changes(before.sequence, after.sequence, before.originals, after.originals)
        fields = {**self.state(), "tracks": tracks, "removed": removed, "order": after.sequence.names,
                  "label": label, "ms": ms}
        for other in self.pages:
            other.send("update", {**fields, "reply": reply if other is page else None})
        if self.live is not None:
            self.live.sequence_changed()

    def _answer(self, before, page, reply, ms, result):
        """The update to every page; a tool's figures (``studio/result``) answer the request when it has them."""
        self._updated(before, page, None if result.summary else reply, ms, result.label)
        if result.summary:
            page.send("result", {"reply": reply, "applied": True, "label": result.label, **result.summary})

    # -- pages ------------------------------------------------------------------------------------
    async def page(self, request):
        websocket = web.WebSocketResponse(heartbeat=10.0, max_msg_size=protocol.MAX_REQUEST, compress=False)
        await websocket.prepare(request)
        page = Page(next(self.numbers), websocket)
        page.send("session", self.opening())
        if self.live is not None:
            self.live.joined(page)
        self.pages.add(page)
        sender = asyncio.get_running_loop().create_task(pages.send_all(websocket, page.outbox))
        try:
            async for message in websocket:
                if message.type == WSMsgType.TEXT:
                    await self.handle(page, message.data)
        finally:
            self.pages.discard(page)
            sender.cancel()
        return websocket

    async def handle(self, page, text):
        """Apply one request; anything wrong with it goes back to the page as ``studio/error``.

        A preview runs as a task of its own, so the page's edits go on while it computes.
        """
        self.handled += 1
        try:
            message = protocol.request(text)
        except TrackError as error:
            return self._refused(page, None, error)
        if message.get("op") in operations.PREVIEW and message.get("preview") is True:
            task = asyncio.get_running_loop().create_task(self._guarded(page, message, self._preview))
            self.computing.add(task)
            task.add_done_callback(self.computing.discard)
            return
        await self._guarded(page, message, self._dispatch)

    async def _guarded(self, page, message, run):
        try:
            await run(page, message)
        except TrackError as error:
            self._refused(page, message.get("id"), error)
        except Exception as error:  # a bug must not take the studio down with the user's work
            traceback.print_exc(file=sys.stderr)
            self._refused(page, message.get("id"), f"internal error: {type(error).__name__}: {error}")

    def _refused(self, page, reply, error):
        self.errors += 1
        page.send("error", {"reply": reply, "message": str(error)})

    async def _dispatch(self, page, message):
        if message.get("type") == "pointer":
            if self.live is not None:
                self.live.pointer(page, message)
            return
        op = message["op"]
        if op in operations.EDITS:
            await self._edit(page, message)
        elif op in _REQUESTS:
            await _REQUESTS[op](self, page, message)
        elif self.live is not None and op in self.live.requests:
            await self.live.requests[op](page, message)
        else:
            raise OperationError(f"unknown op {op[:40]!r}")

    async def _edit(self, page, message):
        op = message["op"]
        drag = message.get("drag")
        merge = None if drag is None else (page.number, str(drag)[:64])
        async with self.lock:
            history = self.session.history
            base = history.before(merge)
            started = time.perf_counter()
            result = await self._run(op, base.sequence, message)
            before = history.current
            history.push(result.label, result.sequence, result.originals, merge)
            ms = 1000 * (time.perf_counter() - started)
            self._answer(before, page, message.get("id"), ms, result)

    async def _run(self, op, sequence, message):
        function = operations.EDITS[op]
        if op in operations.SLOW:
            return await asyncio.get_running_loop().run_in_executor(None, function, self.session, sequence, message)
        return function(self.session, sequence, message)

    async def _preview(self, page, message):
        page.previews += 1
        mine = page.previews
        step = self.session.history.current
        result = await self._run(message["op"], step.sequence, message)
        if mine != page.previews:
            return  # a newer preview was asked for meanwhile
        page.pending = (message, result, step)
        page.send("result", {"reply": message.get("id"), "applied": False, "label": result.label,
                             **result.summary})

    async def apply(self, page, message):
        """Apply this page's last preview (computed again if the sequence changed since)."""
        if page.pending is None:
            raise OperationError("nothing to apply: preview a tool first")
        asked, result, step = page.pending
        page.pending = None
        if step is not self.session.history.current:
            return await self._edit(page, {**asked, "preview": False, "id": message.get("id")})
        async with self.lock:
            before = self.session.history.current
            self.session.history.push(result.label, result.sequence, result.originals)
            self._answer(before, page, message.get("id"), 0.0, result)

    async def commit(self, page, reply, label, make):
        """Make ``make(current sequence)`` the next step of the history (a take, a pose from the bus)."""
        async with self.lock:
            history = self.session.history
            before = history.current
            history.push(label, make(before.sequence))
            self._updated(before, page, reply, 0.0, label)

    async def step(self, page, message):
        """``undo``, ``redo``, or ``go`` to a ``position`` of the history."""
        async with self.lock:
            history = self.session.history
            before = history.current
            if message["op"] == "undo":
                moved = history.undo()
            elif message["op"] == "redo":
                moved = history.redo()
            else:
                position = message.get("position")
                moved = isinstance(position, int) and not isinstance(position, bool) and history.go(position)
            if not moved:
                raise OperationError(f"nothing to {message['op']}")
            self._updated(before, page, message.get("id"), 0.0, message["op"])

    async def save(self, page, message):
        """Save onto the open file, or (``save_as``) to ``path``, through the core writers."""
        async with self.lock:
            path = message.get("path") if message["op"] == "save_as" else None
            if message["op"] == "save_as" and path is None:
                raise OperationError("save_as: give a path")
            overwrite = message.get("overwrite") is True
            loop = asyncio.get_running_loop()
            written = await loop.run_in_executor(None, self.session.save, path, overwrite)
            self._updated(self.session.history.current, page, None, 0.0, "save")
            page.send("saved", {"reply": message.get("id"), "path": str(written)})

    async def open(self, page, message):
        """Open another motion file (refused while there are unsaved changes, unless ``discard``)."""
        path = motion_path(message.get("path"))
        if self.session.dirty and message.get("discard") is not True:
            raise OperationError("there are unsaved changes: save them or discard them first")
        async with self.lock:
            budget = self.session.history.budget
            self.session = await asyncio.get_running_loop().run_in_executor(None, Session.open, path, budget)
            opening = self.opening()
            for other in self.pages:
                other.send("session", {**opening, "reply": message.get("id") if other is page else None})
            if self.live is not None:
                self.live.session_changed()

    async def list_files(self, page, message):
        """Motion files in the studio's working directory, for the Open and Save As fields."""
        readable = {ext for fmt in plugins.formats().values() if hasattr(fmt, "read") for ext in fmt.extensions}
        found = sorted(str(p) for p in Path(".").iterdir() if p.is_file() and p.suffix.lower() in readable)
        page.send("files", {"reply": message.get("id"), "files": found[:MAX_FILES], "cwd": str(Path.cwd())})

    def status(self):
        return {"figure": self.figure, **self.state(), "pages": len(self.pages), "handled": self.handled,
                "errors": self.errors, "bus": self.live is not None}


_REQUESTS = {"apply": Studio.apply, "undo": Studio.step, "redo": Studio.step, "go": Studio.step,
             "save": Studio.save, "save_as": Studio.save, "open": Studio.open, "files": Studio.list_files}


def application(studio):
    """The page at ``/``, the studio's files at ``/studio/``, the shared viewer code at ``/static/``."""
    app = pages.application("studio", STATIC / "index.html")
    app.router.add_static("/studio/", STATIC)
    app.router.add_get("/ws", studio.page)
    app.router.add_get("/status", lambda request: web.json_response(studio.status()))
    return app


async def serve(session, port, stopping, ready=lambda url: None, figure="studio", live=None):
    """Serve ``session`` on 127.0.0.1:``port`` until ``stopping`` is set; ``live`` makes it a bus node."""
    listener = pages.listen(port)
    studio = Studio(session, figure)
    runner = await pages.start(application(studio), listener)
    tasks = []
    try:
        if live is not None:
            studio.live = live(studio, listener.getsockname()[1])
            tasks = [asyncio.get_running_loop().create_task(job) for job in studio.live.jobs()]
        ready(f"http://{pages.HOST}:{listener.getsockname()[1]}/")
        await stopping.wait()
    finally:
        for page in list(studio.pages):
            await page.websocket.close(code=1001, message=b"studio stopping")
        for task in [*tasks, *studio.computing]:
            task.cancel()
        await asyncio.gather(*tasks, *studio.computing, return_exceptions=True)
        if studio.live is not None:
            studio.live.close()
        await runner.cleanup()
    return studio
