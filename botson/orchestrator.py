"""The turn loop of the paper (section III), streamed: hear → transcribe → think → speak + gesture.

The Robot knows only the organ interfaces. Every stage emits timestamped events
on one bus; timings are read back from those events, never measured aside.
The gesture starts the moment the sentiment is known, and each sentence is
spoken while the next one is synthesised.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
import random
import uuid
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from botson.audio import Audio, write_wav
from botson.body.base import Body
from botson.brain.brain import Brain
from botson.config import Config
from botson.ears.base import AudioSource, SpeechToText, Utterance
from botson.events import (
    AudioEnded,
    AudioStarted,
    ConversationStarted,
    Event,
    EventBus,
    ListeningStarted,
    ReplyDone,
    ReplySentence,
    SentimentKnown,
    StageError,
    Transcript,
    TurnDone,
    now_ms,
)
from botson.profile import Profile
from botson.record.sqlite import Recorder
from botson.voice.base import Speaker, TextToSpeech

GestureMode = Literal["sentiment", "off", "random"]
GESTURE_MODES = ("sentiment", "off", "random")
NOTHING_HEARD_TEXT = "I didn't hear anything. Press the button when you want to talk."
NOT_UNDERSTOOD_TEXT = "Sorry, I didn't catch that. Could you say it again?"
WARM_UP_TEXT = "Hello."
WARM_UP_AUDIO_MS = 500
"""Audio run through the recogniser at start (first inferences allocate and are slow)."""
REMOTE_KINDS = ("openai", "azure")
"""Backends that talk through the openai SDK, whose import is warmed at start."""
OPENAI_WARM_MODULES = ("openai", "openai.resources.chat.completions", "openai.types.chat", "openai._streaming")
"""The SDK imports these lazily on the first request: import them before the first turn."""
WARM_UP_LLM_S = 30.0
"""Longest wait for an in-process model's warm-up token, seconds."""
GESTURE_WAIT_S = 12.0
"""Longest wait for a gesture to finish at the end of a turn, seconds."""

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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the demo's and chat's --json output)."""
        return {"turn": self.turn, "transcript": self.transcript, "reply": self.reply,
                "sentiment": self.sentiment, "gesture": self.gesture, "repaired": self.repaired,
                "audio_path": self.audio_path, "timings_ms": self.timings_ms}


@dataclass
class Ears:
    """The hearing half: a source of frames, an endpointer and a recogniser."""

    source: AudioSource
    endpointer: Any
    stt: SpeechToText


class TurnClock:
    """Collects one turn's events and turns them into the timing table."""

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


class Robot:
    """One Botson: organs wired to one bus, and the turn loop over them."""

    def __init__(self, config: Config, profile: Profile, brain: Brain, tts: TextToSpeech,
                 speaker: Speaker, body: Body, bus: EventBus, recorder: Recorder | None = None,
                 ears: Ears | None = None, gesture_mode: GestureMode = "sentiment",
                 out_dir: Path | None = None) -> None:
        self.config, self.profile, self.brain, self.tts = config, profile, brain, tts
        self.speaker, self.body, self.bus, self.recorder, self.ears = speaker, body, bus, recorder, ears
        self.gesture_mode = gesture_mode
        self.out_dir = out_dir
        self.conversation_id = ""
        self.turn = 0
        self._turn_lock = asyncio.Lock()
        """One turn at a time: a typed message waits while the robot listens or speaks."""
        self.trigger: Any = None
        """The trigger run() waits on (the web page's push-to-talk presses it)."""
        self._clock: TurnClock | None = None
        self._random = random.Random()
        bus.listen(self._see)

    def _see(self, event: Event) -> None:
        """Feed the current turn's clock."""
        if self._clock:
            self._clock.see(event)

    async def start(self) -> None:
        """Connect the body and warm the engines (models are loaded when the Robot is built)."""
        await self.body.start()
        await asyncio.to_thread(self._warm_up)
        await self._warm_local_models()

    async def _warm_local_models(self) -> None:
        """One constrained token from each in-process model, so its pre-prompt is already in the KV cache."""
        from botson.brain.brain import reply_schema

        for backend in self.brain.backends:
            if backend.name.startswith("embedded"):
                hello = self.brain.messages_for(WARM_UP_TEXT, backend.context_tokens)  # caches the pre-prompt
                with contextlib.suppress(Exception):
                    await asyncio.wait_for(_first_delta(backend.stream(hello, reply_schema(self.profile), 1)),
                                           timeout=WARM_UP_LLM_S)

    def _warm_up(self) -> None:
        """Run the recogniser and the voice once, so the first turn is not the slow, cold one."""
        with contextlib.suppress(Exception):  # a warm-up failure shows up again in the turn
            self.tts.synthesize(WARM_UP_TEXT)
        if self.ears is not None:
            with contextlib.suppress(Exception):
                self.ears.stt.transcribe(Audio.silence(WARM_UP_AUDIO_MS))
        if any(backend.name.split(":")[0] in REMOTE_KINDS for backend in self.brain.backends):
            with contextlib.suppress(ImportError):  # 1-2 s, then 0.4 s more on the first request
                for module in OPENAI_WARM_MODULES:
                    importlib.import_module(module)

    async def new_conversation(self, tags: dict[str, str] | None = None) -> str:
        """A new conversation from the pre-prompt (the paper's button press)."""
        if self.recorder and self.conversation_id:
            self.recorder.end_conversation()
        self.brain.new_conversation()
        self.conversation_id = uuid.uuid4().hex[:12]
        self.turn = 0
        if self.recorder:
            self.recorder.start_conversation(self.conversation_id, self.profile.name,
                                             self.brain.backends[0].name if self.brain.backends else "",
                                             self.body.name, tags)
        self.bus.emit(ConversationStarted(conversation_id=self.conversation_id))
        return self.conversation_id

    async def hear_and_reply(self) -> TurnResult | None:
        """Listen for one utterance on the mic and answer it; None when nobody spoke."""
        if self.ears is None:
            raise RuntimeError("this robot has no ears (built for text only)")
        async with self._turn_lock:
            return await self._hear_and_reply()

    async def _hear_and_reply(self) -> TurnResult | None:
        """One spoken turn (the turn lock held)."""
        assert self.ears is not None
        if not self.conversation_id:
            await self.new_conversation()
        self.turn += 1
        turn = self.turn
        self._clock = TurnClock(turn, now_ms())
        self.bus.emit(ListeningStarted(turn=turn))
        utterance = await self.ears.endpointer.listen(self.ears.source, self.bus.emit, turn)
        if utterance is None:
            await self._speak_only(NOTHING_HEARD_TEXT, turn)
            return None
        return await self._answer_utterance(utterance, turn)

    async def _answer_utterance(self, utterance: Utterance, turn: int) -> TurnResult:
        """Transcribe the utterance, then reply."""
        if self._clock:
            self._clock.zero_ms = utterance.speech_end_at_ms
        text = await self._transcribe(utterance.audio, turn)
        self.bus.emit(Transcript(turn=turn, text=text,
                                 recognition_ms=round(now_ms() - utterance.detected_at_ms, 1)))
        if not text:
            return await self._reply(None, turn, NOT_UNDERSTOOD_TEXT)
        return await self._reply(text, turn)

    async def _transcribe(self, audio: Audio, turn: int) -> str:
        """Speech-to-text in a thread; a failing recogniser yields '' and an error event."""
        assert self.ears is not None
        try:
            return (await asyncio.to_thread(self.ears.stt.transcribe, audio)).strip()
        except Exception as exc:  # noqa: BLE001 - the conversation goes on
            self.bus.emit(StageError(turn=turn, stage="ears", message=str(exc)))
            return ""

    async def reply_to_text(self, text: str) -> TurnResult:
        """Answer typed text (the mic replaced by a keyboard, the web page or a script)."""
        async with self._turn_lock:
            return await self._reply_to_text(text)

    async def _reply_to_text(self, text: str) -> TurnResult:
        """One typed turn (the turn lock held)."""
        if not self.conversation_id:
            await self.new_conversation()
        self.turn += 1
        turn = self.turn
        self._clock = TurnClock(turn, now_ms())
        self.bus.emit(Transcript(turn=turn, text=text))
        return await self._reply(text, turn)

    async def _speak_only(self, text: str, turn: int) -> None:
        """Say a fixed line with no LLM (nothing heard)."""
        self._clock = TurnClock(turn, now_ms())
        await self._reply(None, turn, text)

    async def _reply(self, text: str | None, turn: int, fixed_reply: str = "") -> TurnResult:
        """Think, speak and gesture, overlapped; then log the turn."""
        voice = VoicePipeline(self.tts, self.speaker, self.bus, turn, self.ears)
        voice.start()
        result = TurnResult(turn=turn, transcript=text or "")
        gesture_task: asyncio.Task[bool] | None = None
        async for event in self._think(text, turn, fixed_reply):
            self.bus.emit(event)
            if isinstance(event, SentimentKnown) and gesture_task is None:
                result.gesture = self._gesture_for(event.sentiment)
                gesture_task = asyncio.create_task(self._play_gesture(result.gesture, turn))
            elif isinstance(event, ReplySentence):
                voice.say(event.text)
            elif isinstance(event, ReplyDone):
                result.reply, result.sentiment, result.repaired = event.text, event.sentiment, event.repaired
        audio = await voice.finish()
        if gesture_task:
            await gesture_task
            await self.body.wait_idle(GESTURE_WAIT_S)
        result.audio_path = self._save_reply_audio(audio, turn)
        done_at = now_ms()
        result.timings_ms = self._clock.timings_ms(done_at) if self._clock else {}
        self.bus.emit(TurnDone(turn=turn, at_ms=done_at, timings_ms=result.timings_ms,
                               audio_path=result.audio_path))
        return result

    async def _think(self, text: str | None, turn: int, fixed_reply: str) -> AsyncIterator[Event]:
        """The brain's events, or a fixed reply with the fallback sentiment."""
        if text is None:
            sentiment = self.profile.fallback_sentiment
            fixed: list[Event] = [SentimentKnown(turn=turn, sentiment=sentiment),
                                  ReplySentence(turn=turn, text=fixed_reply),
                                  ReplyDone(turn=turn, text=fixed_reply, sentiment=sentiment)]
            for event in fixed:
                yield event
            return
        async for event in self.brain.respond(text, turn):
            yield event

    def _gesture_for(self, sentiment: str) -> str:
        """The gesture to play for a sentiment under this robot's gesture mode ('' for none)."""
        if self.gesture_mode == "off":
            return ""
        if self.gesture_mode == "random":
            return self._random.choice([s.gesture for s in self.profile.sentiments])
        return self.profile.gesture_for(sentiment)

    async def _play_gesture(self, gesture: str, turn: int) -> bool:
        """Start a gesture; an unplugged or failing body never ends the turn."""
        if not gesture:
            return False
        seed = self.config.body.seed if self.config.body.seed >= 0 else None
        try:
            return await self.body.play(gesture, seed=seed, turn=turn)
        except Exception as exc:  # noqa: BLE001 - voice-only is better than no answer
            self.bus.emit(StageError(turn=turn, stage="body", message=str(exc)))
            return False

    def _save_reply_audio(self, audio: Audio | None, turn: int) -> str:
        """Write the turn's spoken reply as WAV when an output folder is set."""
        if audio is None or self.out_dir is None:
            return ""
        name = f"{self.conversation_id}-turn{turn:02d}.wav"
        return str(write_wav(self.out_dir / name, audio))

    async def run(self, trigger: Any) -> None:
        """The live loop: a press starts a conversation; it lasts until nobody speaks."""
        self.trigger = trigger
        while await trigger.wait():
            await self.new_conversation()
            while await self.hear_and_reply() is not None:
                pass

    async def close(self) -> None:
        """Stop everything and release devices."""
        if self.recorder:
            self.recorder.end_conversation()
        with contextlib.suppress(Exception):
            await self.body.close()
        self.speaker.close()
        if self.ears:
            self.ears.source.close()
        for backend in self.brain.backends:
            backend.close()


async def _first_delta(stream: Any) -> None:
    """Read one delta of a backend stream, then close it."""
    try:
        async for _delta in stream:
            break
    finally:
        await stream.aclose()


class VoicePipeline:
    """Synthesises sentence N+1 while sentence N plays; mutes the ears while speaking."""

    def __init__(self, tts: TextToSpeech, speaker: Speaker, bus: EventBus, turn: int,
                 ears: Ears | None) -> None:
        self.tts, self.speaker, self.bus, self.turn, self.ears = tts, speaker, bus, turn, ears
        self._texts: asyncio.Queue[str | None] = asyncio.Queue()
        self._audio: asyncio.Queue[tuple[str, Audio] | None] = asyncio.Queue(maxsize=2)
        self._spoken: list[Audio] = []
        self._tasks: list[asyncio.Task[None]] = []

    def start(self) -> None:
        """Start the synthesis and playback workers."""
        self._tasks = [asyncio.create_task(self._synthesise()), asyncio.create_task(self._play())]

    def say(self, text: str) -> None:
        """Queue a sentence."""
        if text.strip():
            self._texts.put_nowait(text)

    async def finish(self) -> Audio | None:
        """Wait until everything queued was spoken; the whole reply's audio."""
        self._texts.put_nowait(None)
        await asyncio.gather(*self._tasks)
        return Audio.concat(self._spoken) if self._spoken else None

    async def _synthesise(self) -> None:
        """Text queue → audio queue, in a thread per sentence."""
        while (text := await self._texts.get()) is not None:
            try:
                audio = await asyncio.to_thread(self.tts.synthesize, text)
            except Exception as exc:  # noqa: BLE001 - skip the sentence, keep talking
                self.bus.emit(StageError(turn=self.turn, stage="voice", message=str(exc)))
                continue
            if len(audio.samples):
                await self._audio.put((text, audio))
        await self._audio.put(None)

    async def _play(self) -> None:
        """Audio queue → speaker, muting the mic meanwhile."""
        while (item := await self._audio.get()) is not None:
            text, audio = item
            self._mute(True)

            def started(sentence: str = text) -> None:
                self.bus.emit(AudioStarted(turn=self.turn, text=sentence))

            try:
                completed = await self.speaker.play(audio, on_start=started)
            except Exception as exc:  # noqa: BLE001 - a vanished speaker must not end the conversation
                self.bus.emit(StageError(turn=self.turn, stage="speaker", message=str(exc)))
                completed = False
            finally:
                self._mute(False)
            self._spoken.append(audio)
            self.bus.emit(AudioEnded(turn=self.turn, stopped=not completed))

    def _mute(self, muted: bool) -> None:
        """The robot must not hear itself."""
        if self.ears:
            self.ears.source.mute(muted)


def build_robot(config: Config, profile: Profile, *, source: AudioSource | None = None,
                speaker: Speaker | None = None, body: Body | None = None, bus: EventBus | None = None,
                recorder: Recorder | None = None, gesture_mode: str = "sentiment",
                out_dir: Path | None = None, with_ears: bool = True, brain: Brain | None = None) -> Robot:
    """Build every organ from config (models load here, once); pass an organ to override it."""
    from botson.body.factory import make_body
    from botson.voice.speakers import make_speaker
    from botson.voice.tts import make_tts

    if gesture_mode not in GESTURE_MODES:
        raise ValueError(f"gesture_mode {gesture_mode!r}: allowed values are {', '.join(GESTURE_MODES)}")
    bus = bus or EventBus()
    if recorder:
        recorder.attach(bus)
    ears = _build_ears(config, profile, source) if with_ears else None
    if brain is None:
        from botson.brain.factory import make_brain

        brain = make_brain(config, profile)
    return Robot(
        config=config, profile=profile, brain=brain, tts=make_tts(config.voice, profile),
        speaker=speaker or make_speaker(config.voice), body=body or make_body(config.body.uri, bus),
        bus=bus, recorder=recorder, ears=ears, gesture_mode=gesture_mode,  # type: ignore[arg-type]
        out_dir=out_dir,
    )


def _build_ears(config: Config, profile: Profile, source: AudioSource | None) -> Ears:
    """Mic (or the given source), endpointer with the profile's end silence, and recogniser.

    The ears' own factory links eager transcription in (ears.eager_transcribe): the
    utterance is transcribed during the end silence, so the text is ready when it ends;
    with the profile's short_end_silence_ms a turn that reads as finished ends sooner.
    """
    from botson.ears import make_hearing

    hearing = make_hearing(config.ears, profile.end_silence_ms, source=source,
                           short_end_silence_ms=profile.short_end_silence_ms)
    return Ears(source=hearing.source, endpointer=hearing.endpointer, stt=hearing.stt)
