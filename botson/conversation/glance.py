"""The thinking glance: the neck turns a little aside while Botson waits through a pause or thinks.

People look away while they think and when they take the turn; they look back
when they start to answer. Botson does the same with its neck alone (the body's
`look`, the firmware's NECK): aside when the ears hold a pause open (PauseHeld),
back when the person goes on (SpeechResumed, or EndTakenBack after the end); aside again the moment the end of
the turn is decided (SpeechEnded), so the person sees a reaction before the
sentiment's gesture and the voice; back to the person at the first audio unless a
gesture took the neck (it ends at rest). It only listens to the bus and calls the
body's existing verb; a body without a neck, or one busy with a gesture, just
does not glance. The eyes' head tracking, when on, owns the neck: no glance then.
"""

from __future__ import annotations

import asyncio
from typing import Any

from botson.body.base import REST_DEG
from botson.events import (
    AudioStarted,
    EndTakenBack,
    Event,
    EventBus,
    GestureStarted,
    PauseHeld,
    SpeechEnded,
    SpeechResumed,
    ThinkingGlance,
)

GLANCE_MS = 150
"""How long the neck takes to glance aside or back (the firmware's NECK duration), milliseconds."""
NECK_REST_DEG = REST_DEG["neck"]


class Glance:
    """Listens to the turn's events and turns the neck aside and back."""

    def __init__(self, body: Any, bus: EventBus, aside_deg: float, move_ms: int = GLANCE_MS) -> None:
        self.body = body
        self.bus = bus
        self.aside_deg = aside_deg
        """Degrees from rest the glance turns the neck (the profile's thinking_glance_deg)."""
        self.move_ms = move_ms
        self.aside = False
        """The neck is (or is being) turned aside by a glance."""
        self._tasks: set[asyncio.Task[None]] = set()
        bus.listen(self._on_event)

    def _on_event(self, event: Event) -> None:
        """Aside at a held pause or at the end of the turn; back when the person goes on or the robot speaks."""
        if isinstance(event, PauseHeld):
            self._turn(NECK_REST_DEG + self.aside_deg, "pause", event.turn)
        elif isinstance(event, SpeechEnded):
            self._turn(NECK_REST_DEG + self.aside_deg, "thinking", event.turn)
        elif isinstance(event, GestureStarted):
            self.aside = False  # the gesture owns the neck and ends at rest
        elif isinstance(event, (SpeechResumed, EndTakenBack, AudioStarted)) and self.aside:
            self._turn(NECK_REST_DEG, "back", event.turn)

    def _turn(self, neck_deg: float, reason: str, turn: int) -> None:
        """Start the neck move in the background (the bus listener must not wait on the body)."""
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:  # an event from outside the loop: no glance
            return
        self.aside = reason != "back"
        task = loop.create_task(self._look(neck_deg, reason, turn))
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def _look(self, neck_deg: float, reason: str, turn: int) -> None:
        """Turn the neck; ThinkingGlance when the body took it (a busy or missing neck refuses: no event)."""
        try:
            accepted = await self.body.look(neck_deg, self.move_ms)
        except Exception:  # noqa: BLE001 - a failing body never stops the turn; the gesture will report it
            accepted = False
        if accepted:
            self.bus.emit(ThinkingGlance(turn=turn, neck_deg=neck_deg, reason=reason))
        elif reason != "back":
            self.aside = False

    async def settle(self) -> None:
        """Wait for the neck moves started so far (tests, and closing)."""
        if self._tasks:
            await asyncio.gather(*self._tasks, return_exceptions=True)


def make_glance(robot: Any) -> Glance | None:
    """The glance for this robot: its profile asks for one, its body has a neck, and the eyes don't track."""
    aside_deg = robot.profile.thinking_glance_deg
    if not aside_deg or not callable(getattr(robot.body, "look", None)):
        return None
    if robot.config.eyes.camera and robot.config.eyes.track:
        return None
    return Glance(robot.body, robot.bus, aside_deg)
