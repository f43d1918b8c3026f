"""Make a body from a URI: sim://[?time_scale=X], none://, serial:///dev/ttyACM0, serial://auto, firmware-sim://.

The Pi, the simulator and the tests differ only in this string (Wyoming's
from_uri idea). Serial and firmware-sim bodies are imported lazily.
"""

from __future__ import annotations

from urllib.parse import parse_qs, urlsplit

from botson.body.base import Body
from botson.body.none import NoBody
from botson.body.sim import SimBody
from botson.errors import ConfigError
from botson.events import EventBus

SCHEMES = ("sim", "none", "serial", "firmware-sim")
"""URI schemes make_body understands."""

ALLOWED = "sim://, none://, serial:///dev/PORT, serial://auto, firmware-sim://"


def _scheme(uri: str) -> str:
    """The URI's scheme, or ConfigError naming the allowed ones."""
    scheme = uri.split("://", 1)[0] if "://" in uri else uri.rstrip(":/")
    if scheme not in SCHEMES:
        raise ConfigError(f"body.uri = {uri!r}: allowed values are {ALLOWED}")
    return scheme


def serial_port(uri: str) -> str:
    """The port a serial:// URI names ('auto' to search by USB id)."""
    parts = urlsplit(uri)
    port = parts.path if parts.path not in ("", "/") else parts.netloc
    if not port:
        raise ConfigError(f"body.uri = {uri!r}: name a port, e.g. serial:///dev/ttyACM0 or serial://auto")
    return port


def _baud(uri: str) -> int:
    """Baud rate from ?baud=N (default 115200, the protocol's)."""
    values = parse_qs(urlsplit(uri).query).get("baud", ["115200"])
    try:
        return int(values[0])
    except ValueError:
        raise ConfigError(f"body.uri = {uri!r}: baud must be a number") from None


GESTURE_SOURCES = ("firmware", "host")


def _streams_host_gestures(uri: str) -> bool:
    """?gestures=host streams the host's gesture files (as the sim body plays them); default: the firmware's tables."""
    value = parse_qs(urlsplit(uri).query).get("gestures", ["firmware"])[0]
    if value not in GESTURE_SOURCES:
        raise ConfigError(f"body.uri = {uri!r}: gestures= allowed values are {', '.join(GESTURE_SOURCES)}")
    return value == "host"


def _time_scale(uri: str) -> float:
    """sim://?time_scale=X: wall seconds per body second (default 1; below 1 plays faster, for tests and scripted runs)."""
    value = parse_qs(urlsplit(uri).query).get("time_scale", ["1"])[0]
    try:
        scale = float(value)
    except ValueError:
        scale = 0.0
    if not 0 < scale <= 10:
        raise ConfigError(f"body.uri = {uri!r}: time_scale must be a number above 0 and at most 10, got {value!r}")
    return scale


def check_uri(uri: str) -> str:
    """The URI's scheme if make_body would accept the URI (nothing is opened), else ConfigError naming it."""
    scheme = _scheme(uri.strip())
    if scheme == "serial":
        serial_port(uri)
        _baud(uri)
    if scheme in ("serial", "firmware-sim"):
        _streams_host_gestures(uri)
    if scheme == "sim":
        _time_scale(uri)
    return scheme


def make_body(uri: str, bus: EventBus, seed: int | None = None) -> Body:
    """The body a URI names, not yet started (call start()); seed None or -1: random plays."""
    scheme = _scheme(uri.strip())
    seed = None if seed is None or seed < 0 else seed
    if scheme == "sim":
        return SimBody(bus, seed=seed, time_scale=_time_scale(uri))
    if scheme == "none":
        return NoBody()
    if scheme == "serial":
        from botson.body.serial_body import SerialBody

        return SerialBody(bus, port=serial_port(uri), baud=_baud(uri), seed=seed,
                          stream_builtins=_streams_host_gestures(uri))
    from botson.body.firmware_sim_body import FirmwareSimBody

    return FirmwareSimBody(bus, seed=seed, stream_builtins=_streams_host_gestures(uri))
