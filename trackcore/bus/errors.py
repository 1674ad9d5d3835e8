"""The bus's own error: an endpoint that cannot be bound or connected to."""

from trackcore.errors import TrackError


class BusError(TrackError):
    """A socket that cannot bind or connect (address in use, malformed endpoint)."""
