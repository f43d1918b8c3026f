"""Typed, timestamped events: the one record of what happened in a turn.

Every stage emits these; the benchmark, the log, the web view and the study kit
all read them, so nothing measures time on its own.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar


def now_ms() -> float:
    """Monotonic clock in milliseconds, shared by every event."""
    return time.monotonic_ns() / 1e6


@dataclass(kw_only=True)
class Event:
    """Base of all events."""

    kind: ClassVar[str] = "event"
    at_ms: float = field(default_factory=now_ms)
    """Monotonic time of the event, milliseconds (see now_ms)."""
    turn: int = 0
    """Turn number within the conversation, from 1; 0 outside a turn."""

    def to_dict(self) -> dict[str, Any]:
        """The event as plain JSON-ready data, with its kind."""
        return {"kind": self.kind, **asdict(self)}


@dataclass(kw_only=True)
class ConversationStarted(Event):
    """The trigger fired: a new conversation starts from the pre-prompt."""

    kind: ClassVar[str] = "conversation_started"
    conversation_id: str = ""


@dataclass(kw_only=True)
class ListeningStarted(Event):
    """The ears opened for the person's utterance."""

    kind: ClassVar[str] = "listening_started"


@dataclass(kw_only=True)
class SpeechStarted(Event):
    """The VAD heard the person start speaking."""

    kind: ClassVar[str] = "speech_started"
    audio_ms: float = 0.0
    """Position in the input audio where speech starts, milliseconds."""


@dataclass(kw_only=True)
class SpeechEnded(Event):
    """The VAD decided the person finished speaking (after the end silence)."""

    kind: ClassVar[str] = "speech_ended"
    audio_ms: float = 0.0
    """Position in the input audio of the last voiced frame, milliseconds."""
    speech_end_at_ms: float = 0.0
    """Monotonic time at which the last voiced audio arrived: the turn's zero."""


@dataclass(kw_only=True)
class PauseHeld(Event):
    """The ears are waiting through a pause in the person's speech: the turn is not over yet."""

    kind: ClassVar[str] = "pause_held"
    silence_ms: float = 0.0
    """Silence after the last voiced frame so far, milliseconds."""
    wait_ms: float = 0.0
    """Silence the end-of-turn decision wants before it ends this turn, milliseconds."""


@dataclass(kw_only=True)
class SpeechResumed(Event):
    """The person spoke again after a held pause (PauseHeld)."""

    kind: ClassVar[str] = "speech_resumed"


@dataclass(kw_only=True)
class EndTakenBack(Event):
    """The person went on after the end of their turn, before the robot's voice started: the end is taken back,
    the reply in flight dropped, and the words join the same utterance."""

    kind: ClassVar[str] = "end_taken_back"
    audio_ms: float = 0.0
    """Position in the input audio where the person went on, milliseconds."""
    after_end_ms: float = 0.0
    """How long after the end was decided the person went on, milliseconds."""


@dataclass(kw_only=True)
class TurnRejoined(Event):
    """Full duplex: the person went on just after the robot's voice started (they had only paused): the reply is
    cut and forgotten, and their words are answered joined with what they say next."""

    kind: ClassVar[str] = "turn_rejoined"
    after_end_ms: float = 0.0
    """From the person's last word to their going on, milliseconds."""
    heard_ms: float = 0.0
    """How much of the reply's audio went out before it stopped, milliseconds."""


@dataclass(kw_only=True)
class ThinkingGlance(Event):
    """The body glanced aside (waiting through a pause, or thinking after the turn) or back to the person."""

    kind: ClassVar[str] = "thinking_glance"
    neck_deg: float = 90.0
    reason: str = ""
    """'pause' (waiting through one), 'thinking' (the turn is over, the reply is coming) or 'back'."""


@dataclass(kw_only=True)
class BargeIn(Event):
    """While the robot spoke, the person started talking (not a noise, not the robot's echo)."""

    kind: ClassVar[str] = "barge_in"
    audio_ms: float = 0.0
    """Position in the input audio where the person's speech starts, milliseconds."""
    detected_audio_ms: float = 0.0
    """Position in the input audio at which the ears were sure, milliseconds."""
    speech_ms: float = 0.0
    """Voiced, pitched speech heard by then, milliseconds."""


@dataclass(kw_only=True)
class NoSpeech(Event):
    """The ears timed out, or heard nothing worth transcribing."""

    kind: ClassVar[str] = "no_speech"
    reason: str = ""


@dataclass(kw_only=True)
class Transcript(Event):
    """Speech-to-text finished."""

    kind: ClassVar[str] = "transcript"
    text: str = ""
    recognition_ms: float = 0.0
    """How long recognition took after the end of speech, milliseconds."""


@dataclass(kw_only=True)
class FirstToken(Event):
    """The LLM produced its first token."""

    kind: ClassVar[str] = "first_token"


@dataclass(kw_only=True)
class SentimentKnown(Event):
    """The reply's sentiment is known: the gesture can start."""

    kind: ClassVar[str] = "sentiment_known"
    sentiment: str = ""
    gesture: str = ""
    """The gesture the model chose, when the profile asks for one: a library name or composed keyframes as JSON."""


@dataclass(kw_only=True)
class ReplySentence(Event):
    """One sentence of the reply is ready to speak."""

    kind: ClassVar[str] = "reply_sentence"
    text: str = ""


@dataclass(kw_only=True)
class ReplyDone(Event):
    """The whole reply is parsed: text, sentiment and what was repaired."""

    kind: ClassVar[str] = "reply_done"
    text: str = ""
    sentiment: str = ""
    repaired: list[str] = field(default_factory=list)
    raw: str = ""
    model: str = ""


@dataclass(kw_only=True)
class GestureStarted(Event):
    """The body accepted a gesture."""

    kind: ClassVar[str] = "gesture_started"
    gesture: str = ""
    body: str = ""


@dataclass(kw_only=True)
class GestureDone(Event):
    """The body finished a gesture and is back at rest."""

    kind: ClassVar[str] = "gesture_done"
    gesture: str = ""


@dataclass(kw_only=True)
class PoseSent(Event):
    """Joint angles the body was told to reach (for the web view)."""

    kind: ClassVar[str] = "pose"
    angles_deg: dict[str, float] = field(default_factory=dict)


LOUDNESS_FRAME_MS = 50
"""Audio per loudness value in AudioStarted, milliseconds."""


@dataclass(kw_only=True)
class AudioStarted(Event):
    """The first sample of a reply sentence went out to the speaker."""

    kind: ClassVar[str] = "audio_started"
    text: str = ""
    audio_ms: float = 0.0
    """How long this sentence's audio lasts, milliseconds (0 when not known)."""
    loudness: list[float] = field(default_factory=list)
    """The sentence's loudness, 0..1 per LOUDNESS_FRAME_MS of audio (the face's mouth follows it)."""


@dataclass(kw_only=True)
class ReplyAudioArrived(Event):
    """A realtime model's first audio delta of the reply arrived (Botson's own overhead runs from here)."""

    kind: ClassVar[str] = "reply_audio_arrived"


@dataclass(kw_only=True)
class AudioEnded(Event):
    """The speaker finished (or was stopped on) a reply sentence."""

    kind: ClassVar[str] = "audio_ended"
    stopped: bool = False


@dataclass(kw_only=True)
class VoicePaused(Event):
    """Someone started talking over the reply: the voice faded out (it resumes if that was only a noise)."""

    kind: ClassVar[str] = "voice_paused"
    onset_at_ms: float = 0.0
    """Monotonic time of the first voiced frame of the overlap, milliseconds."""


@dataclass(kw_only=True)
class VoiceResumed(Event):
    """The overlap was a noise (too short to be speech): the reply goes on where it paused."""

    kind: ClassVar[str] = "voice_resumed"


@dataclass(kw_only=True)
class ReplyInterrupted(Event):
    """The person talked over the reply (barge-in): it was cut, and only what was heard counts as said."""

    kind: ClassVar[str] = "reply_interrupted"
    spoken: str = ""
    """The reply up to the cut: whole sentences played, then the words of the cut one in proportion to its audio."""
    reaction_ms: float = 0.0
    """From the person's first voiced frame to the robot's audio fading to silence, milliseconds."""


@dataclass(kw_only=True)
class TurnDone(Event):
    """The turn is over: reply spoken and gesture done."""

    kind: ClassVar[str] = "turn_done"
    timings_ms: dict[str, float] = field(default_factory=dict)
    audio_path: str = ""


@dataclass(kw_only=True)
class StageError(Event):
    """A stage failed; the turn went on without it where it could."""

    kind: ClassVar[str] = "error"
    stage: str = ""
    message: str = ""


@dataclass(kw_only=True)
class CameraChanged(Event):
    """The camera went on or off (the web page shows it; no frame is ever in an event)."""

    kind: ClassVar[str] = "camera"
    on: bool = False
    source: str = ""
    message: str = ""


@dataclass(kw_only=True)
class FacesSeen(Event):
    """The number of faces in front changed, or the nearest one moved (emitted on change only, not every frame)."""

    kind: ClassVar[str] = "faces"
    count: int = 0
    x: float = 0.5
    """Centre of the nearest face, fraction of the frame's width from the left."""


Listener = Callable[[Event], None]


class EventBus:
    """Fan-out of events to sync listeners and async subscribers."""

    def __init__(self) -> None:
        self._listeners: list[Listener] = []
        self._queues: list[asyncio.Queue[Event]] = []

    def listen(self, listener: Listener) -> None:
        """Call listener(event) for every event, synchronously."""
        self._listeners.append(listener)

    def subscribe(self, maxsize: int = 1000) -> asyncio.Queue[Event]:
        """A queue that receives every event from now on (drops when full)."""
        queue: asyncio.Queue[Event] = asyncio.Queue(maxsize)
        self._queues.append(queue)
        return queue

    def unsubscribe(self, queue: asyncio.Queue[Event]) -> None:
        """Stop feeding a queue from subscribe()."""
        with contextlib.suppress(ValueError):
            self._queues.remove(queue)

    def emit(self, event: Event) -> Event:
        """Send an event to everyone; a failing listener never breaks the turn."""
        for listener in list(self._listeners):
            try:
                listener(event)
            except Exception as exc:  # noqa: BLE001 - a broken observer must not stop the robot
                print(f"botson: event listener failed: {exc}")
        for queue in list(self._queues):
            with contextlib.suppress(asyncio.QueueFull):
                queue.put_nowait(event)
        return event
