"""The ZeroMQ bus: wire format, settings, CURVE keys, publisher and subscriber helpers, broker.

See docs/wire-format.md for the exact bytes; :class:`Publisher` and :class:`Subscriber`
are what nodes use.
"""

from trackcore.bus.config import BusConfig, load
from trackcore.bus.errors import BusError
from trackcore.bus.publisher import Publisher
from trackcore.bus.subscriber import Subscriber
from trackcore.bus.wire import Message, WireError

__all__ = ["BusConfig", "BusError", "Message", "Publisher", "Subscriber", "WireError", "load"]
