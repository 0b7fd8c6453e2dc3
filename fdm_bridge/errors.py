"""Exceptions raised by the JSBSim bridge; every message is one line."""

from nav.errors import InputError


class BridgeError(InputError):
    """Base class of every error raised by ``fdm_bridge``."""


class ProfileError(BridgeError):
    """An aircraft profile file is missing, malformed or out of range."""


class TrimError(BridgeError):
    """JSBSim could not trim the aircraft at the requested condition."""


class FlightModelError(BridgeError):
    """JSBSim failed: missing property, failed step or non-finite state."""
