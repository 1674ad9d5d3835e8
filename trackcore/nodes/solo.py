"""A bus of one's own: a broker and a player in threads of this process, for `track view FILE`.

The broker binds IPC endpoints in a fresh private folder (mode 0700), so nothing else on
the machine shares that bus and nothing has to be started by hand. The player plays the
file once when the first page connects (a page that opens later still gets the last pose),
or from the start and for ever with ``loop``.
"""

import contextlib
import json
import shutil
import tempfile
import threading
import urllib.request
from dataclasses import replace
from pathlib import Path

from trackcore.bus import Publisher, wire
from trackcore.bus import config as bus_config
from trackcore.bus.broker import Broker
from trackcore.nodes.player import play, skeleton_of

PAGE_POLL = 0.1


class SoloBus:
    """A broker on private IPC endpoints; ``config`` is what publishers and subscribers use."""

    def __init__(self):
        self.folder = Path(tempfile.mkdtemp(prefix="track-view-"))
        base = bus_config.load()
        self.config = replace(base, pub=f"ipc://{self.folder / 'pub'}", sub=f"ipc://{self.folder / 'sub'}",
                              keys=bus_config.Keys())
        self.broker = Broker(self.config)
        self.thread = threading.Thread(target=self.broker.run, name="solo-bus", daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.broker.stop()
        self.thread.join(5)
        shutil.rmtree(self.folder, ignore_errors=True)


class FilePlayer:
    """Plays a motion on a bus in a thread: at once and for ever (``loop``) or once a page is open."""

    def __init__(self, motion, figure, config, loop=False, speed=1.0):
        self.motion, self.figure, self.config = motion, figure, config
        self.loop, self.speed = loop, speed
        self.url = None
        self.sent = 0
        self._ready = threading.Event()
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name="solo-player", daemon=True)

    def start(self, url):
        """Start with the viewer's page address (its /status tells when a page is open)."""
        self.url = url
        self.thread.start()

    def _run(self):
        with Publisher(wire.safe_name(f"play-{self.figure}"), self.config, linger=0) as publisher:
            publisher.send(f"skeleton/{self.figure}", skeleton_of(self.motion, self.figure), retain=True)
            while not self.loop and not self._stop.is_set() and not self._page_open():
                publisher.beat("waiting")  # sends the skeleton again once connected to the broker
                self._stop.wait(PAGE_POLL)
            if not self._stop.is_set():
                self.sent = play(self.motion, publisher, self.figure, loop=self.loop, speed=self.speed,
                                 stopped=self._stop.is_set)

    def _page_open(self):
        with contextlib.suppress(OSError, ValueError):
            with urllib.request.urlopen(f"{self.url}status", timeout=2) as response:
                return json.load(response).get("pages", 0) > 0
        return False

    def stop(self):
        self._stop.set()
        if self.thread.is_alive():
            self.thread.join(5)

