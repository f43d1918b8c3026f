"""What a turn said and did, and the clock that times it from the bus's events."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from botson.events import Event

TIMING_EVENTS = {
    "speech_end_detected": "speech_ended",
    "transcript_ready": "transcript",
    "first_token": "first_token",
    "sentiment_known": "sentiment_known",
    "first_audio": "audio_started",
}
"""Timing key → the event whose first occurrence in a turn marks it."""


@dataclass
class TurnResult:
    """What one turn said and did, and when (ms from the end of the person's speech)."""

    turn: int
    transcript: str
    reply: str = ""
    sentiment: str = ""
    gesture: str = ""
    repaired: list[str] = field(default_factory=list)
    audio_path: str = ""
    timings_ms: dict[str, float] = field(default_factory=dict)
    speculation: str = ""
    """'used': the reply started during the end silence; 'dropped': one was started and thrown away; '' none."""
    interrupted: bool = False
    """The person talked over the reply and it was cut; `reply` is what was said up to the cut."""
    rejoined: bool = False
    """The person cut the reply just after it started, only pausing (turns/rejoin.py): their words are answered
    with the next utterance's, and the history forgot the reply."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the demo's and chat's --json output)."""
        return {"turn": self.turn, "transcript": self.transcript, "reply": self.reply,
                "sentiment": self.sentiment, "gesture": self.gesture, "repaired": self.repaired,
                "audio_path": self.audio_path, "timings_ms": self.timings_ms,
                "speculation": self.speculation, "interrupted": self.interrupted,
                "rejoined": self.rejoined}


class TurnClock:
    """Collects one turn's events and turns them into the timing table.

    Each stage is the first event of its kind, at the time it really happened, in
    ms after the last voiced frame. Work done ahead of the end of speech keeps its
    real time when it is used (a speculative reply's transcript, first token and
    sentiment can come before 'speech_end_detected'); what the person sees or hears
    (gesture, first audio) is held back and can never come before it.
    """

    def __init__(self, turn: int, zero_ms: float) -> None:
        self.turn = turn
        self.zero_ms = zero_ms
        self.first: dict[str, float] = {}

    def see(self, event: Event) -> None:
        """Remember the first time each kind of event happened in this turn."""
        if event.turn == self.turn:
            self.first.setdefault(event.kind, event.at_ms)

    def timings_ms(self, done_at_ms: float) -> dict[str, float]:
        """Each stage in ms from the turn's zero (the end of the person's speech)."""
        table = {key: round(self.first[kind] - self.zero_ms, 1)
                 for key, kind in TIMING_EVENTS.items() if kind in self.first}
        table["turn_done"] = round(done_at_ms - self.zero_ms, 1)
        return table
