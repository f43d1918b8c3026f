"""The turn loop of the paper (section III), streamed: hear → transcribe → think → speak + gesture.

The Robot knows only the organ interfaces. Every stage emits timestamped events
on one bus; timings are read back from those events, never measured aside.
The gesture starts the moment the sentiment is known, and each sentence is
spoken while the next one is synthesised.

Speculative reply (ears.speculative_reply): when the eager pause transcript is
ready during the end silence, the brain starts replying to it at once and the
first sentences are synthesised, but nothing reaches the bus, the body or the
speaker. When the end of speech is confirmed on the same audio with the same
text, what was held is released (gesture, then voice) and the reply goes on
live; if the person spoke again, it is dropped and leaves the brain unchanged.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import importlib
import random
import uuid
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from botson.audio import Audio, write_wav
from botson.body.base import Body
from botson.brain.brain import Brain, PendingReply
from botson.config import Config
from botson.ears.base import AudioSource, SpeechToText, Utterance
from botson.ears.eager import EagerTranscriber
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
SEQUENTIAL_PROFILES = frozenset({"paper"})
"""Profiles that reproduce the paper's sequential loop: never a speculative reply."""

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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the demo's and chat's --json output)."""
        return {"turn": self.turn, "transcript": self.transcript, "reply": self.reply,
                "sentiment": self.sentiment, "gesture": self.gesture, "repaired": self.repaired,
                "audio_path": self.audio_path, "timings_ms": self.timings_ms, "speculation": self.speculation}


@dataclass
class Ears:
    """The hearing half: a source of frames, an endpointer and a recogniser."""

    source: AudioSource
    endpointer: Any
    stt: SpeechToText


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
        self.speculative = self._can_speculate()
        """Spoken turns start the reply on the pause transcript during the end silence."""
        if self.speculative and ears is not None:
            ears.endpointer.hook_pauses_early()  # the pause transcript must be ready before the end
        bus.listen(self._see)

    def _can_speculate(self) -> bool:
        """True when ears.speculative_reply is on, eager transcription runs, and the profile is not sequential."""
        return (self.config.ears.speculative_reply and self.ears is not None
                and isinstance(self.ears.stt, EagerTranscriber)
                and hasattr(self.ears.endpointer, "hook_pauses_early")
                and self.profile.name not in SEQUENTIAL_PROFILES)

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
        speculator = Speculator(self, turn) if self.speculative else None
        try:
            utterance = await self._listen(turn, speculator)
            if utterance is None:
                await self._speak_only(NOTHING_HEARD_TEXT, turn)
                return None
            return await self._answer_utterance(utterance, turn, speculator)
        finally:
            if speculator:
                await speculator.discard()

    async def _listen(self, turn: int, speculator: Speculator | None) -> Utterance | None:
        """The endpointer's next utterance; a speculator watches the eager pause transcripts meanwhile."""
        assert self.ears is not None
        eager = self.ears.stt if isinstance(self.ears.stt, EagerTranscriber) else None
        if eager and speculator:
            eager.watcher = speculator
        try:
            return await self.ears.endpointer.listen(self.ears.source, self.bus.emit, turn)
        finally:
            if eager and speculator:
                eager.watcher = None
                speculator.stop_listening()

    async def _answer_utterance(self, utterance: Utterance, turn: int,
                                speculator: Speculator | None = None) -> TurnResult:
        """Transcribe the utterance, then reply (with the speculative reply when it was made for this audio)."""
        if self._clock:
            self._clock.zero_ms = utterance.speech_end_at_ms
        text = await self._transcribe(utterance.audio, turn)
        speculation = await speculator.take(utterance.audio, text) if speculator else None
        ready_ms = speculation.text_ready_at_ms if speculation else now_ms()
        self.bus.emit(Transcript(turn=turn, text=text, at_ms=ready_ms,
                                 recognition_ms=round(max(0.0, ready_ms - utterance.detected_at_ms), 1)))
        if speculation:
            return await speculation.use()
        if not text:
            result = await self._reply(None, turn, NOT_UNDERSTOOD_TEXT)
        else:
            result = await self._reply(text, turn)
        result.speculation = "dropped" if speculator and speculator.dropped else ""
        return result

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
        out = ReplyOutput(self, turn, text or "")
        async for event in self._think(text, turn, fixed_reply):
            out.take(event)
        return await out.finish()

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


class ReplyOutput:
    """One reply's way out: the bus, the voice and the body. A held one shows nothing until release()."""

    def __init__(self, robot: Robot, turn: int, transcript: str, held: bool = False) -> None:
        self.robot, self.turn = robot, turn
        self.result = TurnResult(turn=turn, transcript=transcript)
        self._held: list[Event] | None = [] if held else None
        self._sentiment: str | None = None
        self._gesture_task: asyncio.Task[bool] | None = None
        self.voice = VoicePipeline(robot.tts, robot.speaker, self.emit, turn, robot.ears, held=held)
        self.voice.start()

    @property
    def held(self) -> bool:
        """True until release(): events wait in a buffer, the voice synthesises but does not play."""
        return self._held is not None

    def emit(self, event: Event) -> None:
        """To the bus, or into the buffer while held."""
        if self._held is None:
            self.robot.bus.emit(event)
        else:
            self._held.append(event)

    def take(self, event: Event) -> None:
        """One brain event: emitted; the sentiment starts the gesture, a sentence goes to the voice."""
        self.emit(event)
        if isinstance(event, SentimentKnown) and self._sentiment is None:
            self._sentiment = event.sentiment
            if not self.held:
                self._start_gesture()
        elif isinstance(event, ReplySentence):
            self.voice.say(event.text)
        elif isinstance(event, ReplyDone):
            self.result.reply, self.result.sentiment = event.text, event.sentiment
            self.result.repaired = event.repaired

    def release(self) -> None:
        """Show what was held: its events on the bus (in order, at their real times), the gesture, the voice."""
        held, self._held = self._held or [], None
        for event in held:
            self.robot.bus.emit(event)
        if self._sentiment is not None:
            self._start_gesture()
        self.voice.release()

    def _start_gesture(self) -> None:
        """The gesture for the reply's sentiment, in a task of its own."""
        self.result.gesture = self.robot._gesture_for(self._sentiment or "")
        self._gesture_task = asyncio.create_task(self.robot._play_gesture(self.result.gesture, self.turn))

    async def finish(self) -> TurnResult:
        """Wait for the voice and the gesture, save the audio, time the turn and announce TurnDone."""
        robot = self.robot
        audio = await self.voice.finish()
        if self._gesture_task:
            await self._gesture_task
            await robot.body.wait_idle(GESTURE_WAIT_S)
        self.result.audio_path = robot._save_reply_audio(audio, self.turn)
        done_at = now_ms()
        self.result.timings_ms = robot._clock.timings_ms(done_at) if robot._clock else {}
        robot.bus.emit(TurnDone(turn=self.turn, at_ms=done_at, timings_ms=self.result.timings_ms,
                                audio_path=self.result.audio_path))
        return self.result

    async def cancel(self) -> None:
        """Throw a held reply away: its voice stops, its buffer is never shown."""
        self._held = []
        await self.voice.cancel()


class Speculation:
    """A reply started on a pause transcript during the end silence, held back until the end is confirmed."""

    def __init__(self, robot: Robot, audio: Audio, text: str, turn: int) -> None:
        self.audio, self.text = audio, text
        self.text_ready_at_ms = now_ms()
        """When the pause transcript this reply answers was ready (the turn's transcript time if used)."""
        self.failed = False
        """A backend failed before the end: the turn replies afresh rather than use this."""
        self.pending: PendingReply = robot.brain.speculate(text, turn)
        self.out = ReplyOutput(robot, turn, text, held=True)
        self._task = asyncio.create_task(self._run())

    async def _run(self) -> None:
        """Feed the brain's events to the held output (live once released); stop at a failure while held."""
        async for event in self.pending.events:
            if isinstance(event, StageError) and self.out.held:
                self.failed = True
                return
            self.out.take(event)

    def fits(self, audio: Audio, text: str) -> bool:
        """True when the utterance is exactly the snapshot's audio, with the same transcript, and nothing failed."""
        return (not self.failed and bool(text) and text == self.text
                and len(audio.samples) == len(self.audio.samples)
                and bool(np.array_equal(audio.samples, self.audio.samples)))

    async def use(self) -> TurnResult:
        """Release what was held, finish the reply live, commit it to the brain, end the turn."""
        self.out.release()
        await self._task
        self.pending.commit()
        self.out.result.speculation = "used"
        return await self.out.finish()

    async def drop(self) -> None:
        """Stop the reply (its stream closed, which stops the backend) and show nothing of it."""
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await self._task
        await self.pending.abort()
        await self.out.cancel()


class Speculator:
    """Watches one turn's pause transcripts (an eager PauseWatcher) and keeps the speculation for the newest."""

    def __init__(self, robot: Robot, turn: int) -> None:
        self.robot, self.turn = robot, turn
        self.current: Speculation | None = None
        self._generation = 0
        """Bumped by every pause, resumption and the end: a transcript of an older one is stale."""
        self._listening = True
        self._waiters: set[asyncio.Task[None]] = set()
        """Tasks waiting for a pause transcript."""
        self._drops: set[asyncio.Task[None]] = set()
        """Speculations being stopped in the background."""
        self.dropped = 0
        """Speculations started this turn and thrown away."""

    def pause_transcribing(self, audio: Audio, text: concurrent.futures.Future[str]) -> None:
        """A pause snapshot is being transcribed: speculate on it when its text is ready, if still current."""
        self._generation += 1
        _keep(self._waiters, asyncio.create_task(self._when_ready(audio, text, self._generation)))

    def speech_resumed(self) -> None:
        """The person spoke again: the pending transcripts and the current speculation are stale."""
        self._generation += 1
        self._drop_current()

    def stop_listening(self) -> None:
        """The endpointer returned: no new speculation from here on."""
        self._listening = False
        self._generation += 1

    async def _when_ready(self, audio: Audio, future: concurrent.futures.Future[str], generation: int) -> None:
        """Wait for the pause transcript (in the loop); start the speculation if nothing happened since."""
        try:
            text = (await asyncio.shield(asyncio.wrap_future(future))).strip()
        except (Exception, asyncio.CancelledError):  # noqa: BLE001 - no speculation; the turn goes on as usual
            return
        if generation != self._generation or not self._listening or not text:
            return
        self._drop_current()
        self.current = Speculation(self.robot, audio, text, self.turn)

    def _drop_current(self) -> None:
        """Drop the current speculation in the background."""
        stale, self.current = self.current, None
        if stale is not None:
            self.dropped += 1
            _keep(self._drops, asyncio.create_task(stale.drop()))

    async def take(self, audio: Audio, text: str) -> Speculation | None:
        """The speculation made for this utterance and transcript, or None (any other is dropped)."""
        speculation, self.current = self.current, None
        if speculation is not None and speculation.fits(audio, text):
            return speculation
        if speculation is not None:
            self.dropped += 1
            await speculation.drop()
        return None

    async def discard(self) -> None:
        """End of the turn: drop anything left and wait for the background work to stop."""
        self._listening = False
        self._drop_current()
        for waiter in self._waiters:
            waiter.cancel()  # shielded: the eager transcriber's own future is not cancelled
        tasks = [*self._waiters, *self._drops]
        if tasks:
            await asyncio.gather(*tasks, return_exceptions=True)


def _keep(tasks: set[asyncio.Task[None]], task: asyncio.Task[None]) -> None:
    """Hold a reference to a background task until it is done (the loop keeps only weak ones)."""
    tasks.add(task)
    task.add_done_callback(tasks.discard)


async def _first_delta(stream: Any) -> None:
    """Read one delta of a backend stream, then close it."""
    try:
        async for _delta in stream:
            break
    finally:
        await stream.aclose()


class VoicePipeline:
    """Synthesises sentence N+1 while sentence N plays; mutes the ears while speaking.

    A held pipeline synthesises but plays nothing until release() (a speculative reply)."""

    def __init__(self, tts: TextToSpeech, speaker: Speaker, emit: Callable[[Event], object], turn: int,
                 ears: Ears | None, held: bool = False) -> None:
        self.tts, self.speaker, self.emit, self.turn, self.ears = tts, speaker, emit, turn, ears
        self._texts: asyncio.Queue[str | None] = asyncio.Queue()
        self._audio: asyncio.Queue[tuple[str, Audio] | None] = asyncio.Queue(maxsize=2)
        self._spoken: list[Audio] = []
        self._tasks: list[asyncio.Task[None]] = []
        self._released = asyncio.Event()
        if not held:
            self._released.set()

    def start(self) -> None:
        """Start the synthesis and playback workers."""
        self._tasks = [asyncio.create_task(self._synthesise()), asyncio.create_task(self._play())]

    def say(self, text: str) -> None:
        """Queue a sentence."""
        if text.strip():
            self._texts.put_nowait(text)

    def release(self) -> None:
        """Let a held pipeline play what it synthesised, and the rest as it comes."""
        self._released.set()

    async def cancel(self) -> None:
        """Stop both workers; nothing more is synthesised or played (a dropped speculative reply)."""
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)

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
                self.emit(StageError(turn=self.turn, stage="voice", message=str(exc)))
                continue
            if len(audio.samples):
                await self._audio.put((text, audio))
        await self._audio.put(None)

    async def _play(self) -> None:
        """Audio queue → speaker (once released), muting the mic meanwhile."""
        await self._released.wait()
        while (item := await self._audio.get()) is not None:
            text, audio = item
            self._mute(True)

            def started(sentence: str = text) -> None:
                self.emit(AudioStarted(turn=self.turn, text=sentence))

            try:
                completed = await self.speaker.play(audio, on_start=started)
            except Exception as exc:  # noqa: BLE001 - a vanished speaker must not end the conversation
                self.emit(StageError(turn=self.turn, stage="speaker", message=str(exc)))
                completed = False
            finally:
                self._mute(False)
            self._spoken.append(audio)
            self.emit(AudioEnded(turn=self.turn, stopped=not completed))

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
