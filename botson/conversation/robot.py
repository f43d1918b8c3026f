"""One Botson: its organs wired to one bus, the reply path, and a turn-taking strategy over them.

The Robot knows only the organ interfaces. Every stage emits timestamped events
on one bus; timings are read back from those events, never measured aside.
The gesture starts the moment the sentiment is known, and each sentence is
spoken while the next one is synthesised (botson.conversation.reply).
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import uuid
from collections.abc import AsyncGenerator, Callable, Coroutine
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from botson.audio import Audio, write_wav
from botson.body.base import Body
from botson.brain.brain import Brain
from botson.brain.memory_store import start_conversation
from botson.config import Config
from botson.conversation.reply import ReplyOutput
from botson.conversation.result import TurnClock, TurnResult
from botson.conversation.turns.base import TurnTaking
from botson.conversation.voice_out import Mutable
from botson.conversation.warm_up import warm_local_models, warm_up_engines
from botson.ears.base import AudioSource, SpeechToText
from botson.errors import DeviceError
from botson.events import (
    ConversationStarted,
    Event,
    EventBus,
    ReplyDone,
    ReplySentence,
    SentimentKnown,
    StageError,
    Transcript,
    now_ms,
)

if TYPE_CHECKING:
    from botson.body.check import Verdict
from botson.process_memory import TrimAfterTurn
from botson.profile import Profile
from botson.record.sqlite import Recorder
from botson.voice.base import Speaker, TextToSpeech

GestureMode = Literal["sentiment", "off", "random"]
GESTURE_MODES = ("sentiment", "off", "random")
HANDS_FREE_FIRST_WAIT_MS = 24 * 3600 * 1000
"""Hands-free, between conversations: wait this long for someone to speak, milliseconds."""

MIC_LOST_TEXT = "I can't hear you: my microphone stopped working. I'll listen again as soon as it's back."
"""Said when the mic goes away mid-turn (the turn ends with it)."""
MIC_POLL_S = 0.5
"""While the mic is away, look for it this often, seconds."""

TurnTakingFactory = Callable[["Robot"], TurnTaking]


@dataclass
class Ears:
    """The hearing half: a source of frames, an endpointer and a recogniser."""

    source: AudioSource
    endpointer: Any
    stt: SpeechToText


class Robot:
    """One Botson: organs wired to one bus, the reply path, and the turn-taking strategy that uses them."""

    def __init__(self, config: Config, profile: Profile, brain: Brain, tts: TextToSpeech,
                 speaker: Speaker, body: Body, bus: EventBus, recorder: Recorder | None = None,
                 ears: Ears | None = None, gesture_mode: GestureMode = "sentiment",
                 out_dir: Path | None = None, turn_taking: TurnTakingFactory | None = None) -> None:
        self.config, self.profile, self.brain, self.tts = config, profile, brain, tts
        self.speaker, self.body, self.bus, self.recorder, self.ears = speaker, body, bus, recorder, ears
        self.gesture_mode = gesture_mode
        self._fitted_plays = 0
        """Gestures played timed to speech so far (each play's seed is the body seed plus this)."""
        self.face: Any = None
        """The face organ (botson.face), started and closed with the robot; None for face.kind none/web."""
        self.out_dir = out_dir
        self.conversation_id = ""
        self.turn = 0
        self._turn_lock = asyncio.Lock()
        """One turn at a time: a typed message waits while the robot listens or speaks."""
        self.trigger: Any = None
        """The trigger run() waits on (the web page's push-to-talk presses it)."""
        self.clock: TurnClock | None = None
        """The current turn's clock (its timing table)."""
        self.current_output: ReplyOutput | None = None
        """The reply being shown right now (a barge-in cuts it)."""
        self.eyes: Any = None
        """botson.eyes.eyes.Eyes when eyes.camera is set (camera, face tracking, the frame for the model)."""
        self.glance: Any = None
        """botson.conversation.glance.Glance when the profile glances while waiting and thinking."""
        self._random = random.Random()
        if turn_taking is None:
            from botson.conversation.turns.half_duplex import HalfDuplex

            turn_taking = HalfDuplex
        self.turn_taking: TurnTaking = turn_taking(self)
        self.malloc_trim = TrimAfterTurn()
        """Gives the engines' freed memory back to the OS after each turn (else the process grows)."""
        bus.listen(self._see)
        bus.listen(self.malloc_trim.see)

    @property
    def speculative(self) -> bool:
        """Spoken turns start the reply on the pause transcript during the end silence."""
        return self.turn_taking.speculative

    def _see(self, event: Event) -> None:
        """Feed the current turn's clock."""
        if self.clock:
            self.clock.see(event)

    def mic_to_mute(self) -> Mutable | None:
        """The mic the voice mutes while speaking, or None when the strategy keeps listening."""
        return self.ears.source if self.ears is not None and self.turn_taking.mutes_mic else None

    async def start(self) -> None:
        """Connect the body and warm the engines (models are loaded when the Robot is built)."""
        await self.body.start()
        if self.face:
            await self.face.start()
        if self.eyes is not None:
            await self.eyes.start()
        await asyncio.to_thread(warm_up_engines, self.tts, self.ears.stt if self.ears else None,
                                self.brain.backends)
        await warm_local_models(self.brain, self.profile)

    async def new_conversation(self, tags: dict[str, str] | None = None) -> str:
        """A new conversation from the pre-prompt (the paper's button press)."""
        if self.recorder and self.conversation_id:
            self.recorder.end_conversation()
        start_conversation(self.brain, self.recorder.path if self.recorder else None, tags)
        self.conversation_id = uuid.uuid4().hex[:12]
        self.turn = 0
        if self.recorder:
            self.recorder.start_conversation(self.conversation_id, self.profile.name,
                                             self.brain.backends[0].name if self.brain.backends else "",
                                             self.body.name, tags)
        self.bus.emit(ConversationStarted(conversation_id=self.conversation_id))
        return self.conversation_id

    async def begin_turn(self) -> int:
        """The next turn's number, with its clock started (and a conversation, if none is open)."""
        if not self.conversation_id:
            await self.new_conversation()
        self.turn += 1
        self.clock = TurnClock(self.turn, now_ms())
        return self.turn

    async def hear_and_reply(self, no_speech_ms: int | None = None) -> TurnResult | None:
        """Listen for one utterance on the mic and answer it; None when nobody spoke.

        With no_speech_ms (hands-free) the wait for speech lasts that long and ends silently;
        without, the ears' timeout applies and the robot says it heard nothing."""
        if self.ears is None:
            raise RuntimeError("this robot has no ears (built for text only)")
        async with self._turn_lock:
            try:
                return await self.turn_taking.hear_and_reply(no_speech_ms)
            except DeviceError as exc:  # the mic went away: end the turn clearly, go on when it is back
                said = await self._mic_lost(str(exc))
        await wait_for_mic(self.ears.source)
        return said

    async def _mic_lost(self, problem: str) -> TurnResult:
        """The turn in progress ends with a line saying the robot cannot hear; the error is on the page and the record."""
        turn = self.turn
        self.bus.emit(StageError(turn=turn, stage="ears", message=problem))
        self.clock = TurnClock(turn, now_ms())
        return await self.reply(None, turn, MIC_LOST_TEXT)

    async def reply_to_text(self, text: str) -> TurnResult:
        """Answer typed text (the mic replaced by a keyboard, the web page or a script)."""
        async with self._turn_lock:
            turn = await self.begin_turn()
            self.bus.emit(Transcript(turn=turn, text=text))
            return await self.reply(text, turn)

    async def speak_only(self, text: str, turn: int) -> None:
        """Say a fixed line with no LLM (nothing heard)."""
        self.clock = TurnClock(turn, now_ms())
        await self.reply(None, turn, text)

    async def reply(self, text: str | None, turn: int, fixed_reply: str = "") -> TurnResult:
        """Think, speak and gesture, overlapped; then log the turn."""
        out = ReplyOutput(self, turn, text or "")
        events = self._think(text, turn, fixed_reply)
        try:
            async for event in events:
                out.take(event)
        finally:
            await events.aclose()  # a cut reply closes the brain's stream, which stops the backend
        return await out.finish()

    async def _think(self, text: str | None, turn: int, fixed_reply: str) -> AsyncGenerator[Event, None]:
        """The brain's events, or a fixed reply with the fallback sentiment."""
        if text is None:
            sentiment = self.profile.fallback_sentiment
            fixed: list[Event] = [SentimentKnown(turn=turn, sentiment=sentiment),
                                  ReplySentence(turn=turn, text=fixed_reply),
                                  ReplyDone(turn=turn, text=fixed_reply, sentiment=sentiment)]
            for event in fixed:
                yield event
            return
        async with contextlib.aclosing(self.brain.respond(text, turn)) as events:  # type: ignore[type-var]
            async for event in events:
                yield event

    def gesture_for(self, sentiment: str) -> str:
        """The gesture to play for a sentiment under this robot's gesture mode ('' for none)."""
        if self.gesture_mode == "off":
            return ""
        if self.gesture_mode == "random":
            return self._random.choice([s.gesture for s in self.profile.sentiments])
        return self.profile.gesture_for(sentiment)

    async def play_gesture(self, gesture: str, turn: int) -> bool:
        """Start a gesture; an unplugged or failing body never ends the turn."""
        if not gesture:
            return False
        seed = self.config.body.seed if self.config.body.seed >= 0 else None
        try:
            return await self.body.play(gesture, seed=seed, turn=turn)
        except Exception as exc:  # noqa: BLE001 - voice-only is better than no answer
            self.bus.emit(StageError(turn=turn, stage="body", message=str(exc)))
            return False

    async def play_rest(self, turn: int) -> None:
        """Ease the body back to rest (its speed limit keeps it smooth); a failing body is reported."""
        try:
            await self.body.rest()
        except Exception as exc:  # noqa: BLE001 - voice-only is better than no answer
            self.bus.emit(StageError(turn=turn, stage="body", message=str(exc)))

    def chosen_gesture(self, chosen: str, fallback: str, turn: int) -> tuple[str, Coroutine[Any, Any, bool]]:
        """The model's gesture, checked, and the coroutine that plays it; refused: reported, fallback instead."""
        from botson.body.check import check_chosen

        verdict = check_chosen(chosen)
        if not verdict.playable:
            self.bus.emit(StageError(turn=turn, stage="body", message=f"gesture refused ({verdict.problem}); "
                                                                      f"playing {fallback or 'none'}"))
        return (verdict.name if verdict.playable else fallback), self._perform(verdict, fallback, turn)

    async def replay_chosen(self, chosen: str, fallback: str, turn: int) -> bool:
        """Play the model's gesture again (a gesture timed to speech loops); checked again, refusals not re-reported."""
        from botson.body.check import check_chosen

        return await self._perform(check_chosen(chosen), fallback, turn)

    async def play_fitted(self, chosen: str, fallback: str, turn: int, target_ms: float) -> bool:
        """Play the model's gesture (checked; else `fallback`) retimed to last target_ms (body.timed_to_speech)."""
        from botson.body.fit import fit_frames, gesture_frames

        base = self.config.body.seed
        self._fitted_plays += 1
        seed = (base + self._fitted_plays - 1) % 65536 if base >= 0 else None
        play_keyframes = getattr(self.body, "play_keyframes", None)
        try:
            name, frames = gesture_frames(chosen, fallback, getattr(self.body, "library", {}), seed)
            if play_keyframes is None or not frames:  # a body without a keyframe stream plays it as it is
                return await (self.replay_chosen(chosen, fallback, turn) if chosen else self.play_gesture(fallback, turn))
            return bool(await play_keyframes(name, fit_frames(frames, target_ms), turn))
        except Exception as exc:  # noqa: BLE001 - voice-only is better than no answer
            self.bus.emit(StageError(turn=turn, stage="body", message=str(exc)))
            return False

    async def _perform(self, verdict: Verdict, fallback: str, turn: int) -> bool:
        """Play a checked gesture; an unplugged or failing body never ends the turn."""
        from botson.body.perform import perform

        seed = self.config.body.seed if self.config.body.seed >= 0 else None
        try:
            return bool(await perform(self.body, verdict, fallback, seed=seed, turn=turn))
        except Exception as exc:  # noqa: BLE001 - voice-only is better than no answer
            self.bus.emit(StageError(turn=turn, stage="body", message=str(exc)))
            return False

    def save_reply_audio(self, audio: Audio | None, turn: int) -> str:
        """Write the turn's spoken reply as WAV when an output folder is set."""
        if audio is None or self.out_dir is None:
            return ""
        name = f"{self.conversation_id}-turn{turn:02d}.wav"
        return str(write_wav(self.out_dir / name, audio))

    async def run(self, trigger: Any) -> None:
        """The live loop: a press starts a conversation; it lasts until nobody speaks.

        A hands-free trigger (one with quiet_s) starts each conversation at the first words
        heard and ends it, silently, after quiet_s with nobody speaking."""
        self.trigger = trigger
        quiet_s = getattr(trigger, "quiet_s", None)
        while await trigger.wait():
            await self.new_conversation()
            await self.converse(quiet_s)

    async def converse(self, quiet_s: float | None = None) -> int:
        """Turns until nobody speaks (hands-free: wait for the first words, then quiet_s of quiet); turns taken.

        Started by a presence trigger (one with listen_ms), it listens hands-free for as long as the person
        is there: no button, nothing said when they are silent, and it ends once the trigger sees them go."""
        listen_ms = getattr(self.trigger, "listen_ms", None)
        if listen_ms:
            return await self._converse_while_present(listen_ms)
        turns = 0
        while True:
            wait_ms = None if quiet_s is None else HANDS_FREE_FIRST_WAIT_MS if not turns else int(quiet_s * 1000)
            if _person_left(self.trigger) or await self.hear_and_reply(wait_ms) is None:
                return turns
            turns += 1

    async def _converse_while_present(self, listen_ms: int) -> int:
        """Hands-free turns in windows of listen_ms (silent ones take no turn) until the person has left."""
        turns = 0
        while not _person_left(self.trigger):
            if await self.hear_and_reply(listen_ms) is not None:
                turns += 1
        return turns

    async def close(self) -> None:
        """Stop everything and release devices."""
        await self.turn_taking.close()
        if self.recorder:
            self.recorder.end_conversation()
        if self.eyes is not None:
            await self.eyes.close()
        with contextlib.suppress(Exception):
            await self.body.close()
        if self.face:
            await self.face.close()
        self.speaker.close()
        if self.ears:
            self.ears.source.close()
        for backend in self.brain.backends:
            backend.close()


async def wait_for_mic(source: AudioSource) -> None:
    """Until a mic that went away can be opened again (polled every MIC_POLL_S); at once for sources that cannot vanish."""
    available = getattr(source, "available", None)
    while available is not None:
        if await asyncio.to_thread(available):
            return
        await asyncio.sleep(MIC_POLL_S)


def _person_left(trigger: Any) -> bool:
    """A presence trigger saw the person go (nobody in front for trigger.absent_ms): end the conversation."""
    gone = getattr(trigger, "gone", None)
    return bool(gone is not None and gone.is_set())
