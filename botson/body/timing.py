"""Measure how long gestures take on a body, against their keyframe tables.

Wall time runs from GestureStarted to GestureDone on the bus. On the firmware
simulator the simulated time is also read off the servo pulses (the span of
frames away from rest), since the simulator may run slower than real time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from botson.body.base import Body
from botson.body.gesture import duration_ms
from botson.body.library import resolve
from botson.events import Event, EventBus, GestureDone, GestureStarted

REST_PULSE_US = 1500.0
"""Pulse width of a centred servo with no trim (docs/protocol.md)."""


@dataclass(frozen=True)
class Timing:
    """One play: its table duration and what was measured."""

    gesture: str
    seed: int
    table_ms: float | None
    """Duration by the host's keyframes; None when the board plays its own table (PLAY)."""
    wall_ms: float | None
    """GestureStarted to GestureDone, wall clock; None if it didn't finish."""
    simulated_ms: float | None = None
    """Motion span in simulated time from the pulses (firmware-sim only)."""


def motion_span_ms(frames: list[Any], since_ms: float) -> float | None:
    """Simulated time from the first to the last pulse frame away from rest, after since_ms."""
    moving = [
        f.t_ms for f in frames
        if f.t_ms >= since_ms and any(u is not None and abs(u - REST_PULSE_US) > 2 for u in f.us)
    ]
    return moving[-1] - moving[0] if len(moving) > 1 else None


async def time_play(body: Body, bus: EventBus, gesture: str, seed: int, timeout_s: float = 60.0) -> Timing:
    """Play one gesture and time it."""
    queue = bus.subscribe(maxsize=100_000)
    pulses = getattr(body, "pulses", None)
    since_ms = _last_frame_ms(pulses() if pulses else [])
    found = resolve(gesture, getattr(body, "library", None))
    own_table = getattr(body, "plays_builtin", lambda name: False)(found.name)
    table_ms = None if own_table else float(duration_ms(found.keyframes(seed)))
    finished = await body.play(gesture, seed=seed) and await body.wait_idle(timeout_s)
    bus.unsubscribe(queue)
    events: list[Event] = []
    while not queue.empty():
        events.append(queue.get_nowait())
    started = next((e for e in events if isinstance(e, GestureStarted)), None)
    done = next((e for e in events if isinstance(e, GestureDone)), None)
    wall_ms = done.at_ms - started.at_ms if finished and started and done else None
    simulated = motion_span_ms(pulses(), since_ms) if pulses else None
    return Timing(found.name, seed, table_ms, wall_ms, simulated)


def _last_frame_ms(frames: list[Any]) -> float:
    """Simulated time of the newest pulse frame (0 if none)."""
    return float(frames[-1].t_ms) if frames else 0.0
