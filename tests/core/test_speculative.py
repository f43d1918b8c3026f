"""Speculative reply during the end silence, on the real endpointer, eager transcriber, brain, voice and sim body.

The recogniser is a stand-in (instant, its text set by the audio's length) so the
tests never wait on whisper; the mic runs in real time so the end silence really
lasts. Every timing margin is over a second: the pause transcript is ready at
200 ms of silence and the end comes at END_SILENCE_MS.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Any

from botson.audio import Audio
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.scripted import ScriptedBackend
from botson.config import Config, EarsConfig
from botson.conversation import Ears, Robot
from botson.ears.eager import EagerTranscriber
from botson.ears.endpoint import TAIL_MS, Endpointer, WebrtcVad
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .turn_audio import LengthSTT, espeak_speech

END_SILENCE_MS = 2500
PAUSE_MS = 1400
"""An in-turn pause: well past the pause hook (200 ms), well short of the end silence."""
FIRST = "Hello robot."
WHOLE = "Hello robot. Please play some music."
SPECULATIVE = {"Sentiment": "dance", "Response": "Dancing now! Here we go."}
FINAL = {"Sentiment": "sad", "Response": "I am sorry to hear that. Let me play something calm."}


class RecordingTTS:
    """Wraps a voice and records each sentence it was asked to synthesise."""

    def __init__(self, tts: Any) -> None:
        self.tts, self.name = tts, tts.name
        self.texts: list[str] = []

    def synthesize(self, text: str) -> Audio:
        """Record, then synthesise."""
        self.texts.append(text)
        return self.tts.synthesize(text)


class ByTextBackend:
    """Answers the full request with FINAL and the first phrase with SPECULATIVE, slowly; notes closing."""

    name = "by-text"
    context_tokens = 4096

    def __init__(self, delay_s: float = 0.05) -> None:
        self.delay_s = delay_s
        self.requests: list[list[Any]] = []
        self.closed_early = 0
        """Streams closed before they had sent their whole reply."""

    async def stream(self, messages: list[Any], schema: Any, max_tokens: int) -> AsyncIterator[str]:
        """The reply for the last user message, four characters at a time."""
        self.requests.append(list(messages))
        raw = json.dumps(FINAL if messages[-1]["content"] == WHOLE else SPECULATIVE)
        sent = 0
        try:
            for sent in range(0, len(raw), 4):
                await asyncio.sleep(self.delay_s)
                yield raw[sent:sent + 4]
            sent = len(raw)
        finally:
            if sent < len(raw):
                self.closed_early += 1

    def close(self) -> None:
        """Nothing to free."""


def _robot(backends: list[Any], espeak: Any, split_ms: float, speculative: bool = True) -> tuple[Robot, FakeMic, list]:
    """A robot with real ears (webrtc VAD, endpointer, eager transcriber) on a real-time fake mic."""
    bus = EventBus()
    events: list = []
    bus.listen(events.append)
    mic = FakeMic(realtime=True)
    endpointer = Endpointer(WebrtcVad(2), END_SILENCE_MS, 150, 15000, 8000, 300)
    eager = EagerTranscriber(LengthSTT(split_ms, FIRST, WHOLE)).attach(endpointer)
    profile = load_profile("botson")
    config = Config(ears=EarsConfig(speculative_reply=speculative))
    robot = Robot(config, profile, Brain(profile, backends), RecordingTTS(espeak), RecordingSpeaker(realtime=False),
                  SimBody(bus, seed=1, time_scale=0.05), bus, ears=Ears(mic, endpointer, eager))
    return robot, mic, events


def _first(events: list, kind: str) -> Any:
    """The first event of a kind."""
    return next(e for e in events if e.kind == kind)


def _index(events: list, kind: str) -> int:
    """Where the first event of a kind is on the bus."""
    return next(i for i, e in enumerate(events) if e.kind == kind)


async def test_a_confirmed_end_uses_the_reply_started_in_the_silence(espeak: Any) -> None:
    first = espeak_speech(FIRST)
    backend = ByTextBackend(delay_s=0.002)
    robot, mic, events = _robot([backend], espeak, split_ms=first.duration_ms + 1000)
    mic.silence(300)
    mic.play(first)
    result = await robot.hear_and_reply()
    assert result is not None and result.speculation == "used"
    assert result.reply == SPECULATIVE["Response"] and result.gesture == "dance"
    ended = _first(events, "speech_ended")
    # The model answered and the first sentence was synthesised during the end silence ...
    assert _first(events, "first_token").at_ms < ended.at_ms
    assert robot.tts.texts[0] == "Dancing now!"  # type: ignore[attr-defined]
    # ... but nothing of it reached the bus, the body or the speaker before the end was confirmed.
    assert _index(events, "speech_ended") < _index(events, "transcript") < _index(events, "first_token")
    assert _first(events, "gesture_started").at_ms >= ended.at_ms
    assert _first(events, "audio_started").at_ms >= ended.at_ms
    assert _first(events, "gesture_started").at_ms <= _first(events, "audio_started").at_ms
    timings = result.timings_ms
    assert timings["transcript_ready"] <= timings["first_token"] <= timings["sentiment_known"]
    assert timings["speech_end_detected"] <= timings["first_audio"]
    assert len(backend.requests) == 1
    assert [m["content"] for m in robot.brain.history.exchanges[0]][0] == FIRST
    assert len(robot.brain.history.exchanges) == 1
    await robot.close()


async def test_the_reply_started_as_the_voice_goes_quiet_is_used(espeak: Any) -> None:
    # webrtc calls the first ~100 ms of silence after the speech voiced: the quiet cue's snapshot comes
    # inside that hangover, instead of the VAD's own 100 ms one; its reply is kept through the tail's. Its
    # words read as finished and the speech is clear of the room, so the tail's snapshot is not transcribed.
    first = espeak_speech(FIRST)
    backend = ByTextBackend(delay_s=0.002)
    robot, mic, _events = _robot([backend], espeak, split_ms=first.duration_ms + 1000)
    assert robot.ears is not None and isinstance(robot.ears.stt, EagerTranscriber)
    stt = robot.ears.stt.stt = LengthSTT(first.duration_ms + 1000, FIRST, WHOLE)
    mic.silence(300)
    mic.play(first)
    result = await robot.hear_and_reply()
    assert result is not None and result.speculation == "used" and result.transcript == FIRST
    assert len(backend.requests) == 1, "the reply started on the quiet snapshot was the one used"
    assert len(stt.heard_ms) == 1, "the quiet snapshot's finished words stood for the tail's"
    pre_roll_ms = robot.ears.endpointer.pre_roll_ms
    assert stt.heard_ms[0] < pre_roll_ms + first.duration_ms + TAIL_MS - 50, "it came well before the tail's 200 ms"
    await robot.close()


class UnpunctuatedFirstSTT(LengthSTT):
    """LengthSTT whose first transcript of a pause lacks the final full stop (whisper on a quiet snapshot)."""

    def transcribe(self, audio: Audio) -> str:
        """The words, the first call without its end mark."""
        text = super().transcribe(audio)
        return text.rstrip(".") if len(self.heard_ms) == 1 else text


async def test_a_tail_transcript_differing_only_in_punctuation_keeps_the_reply(espeak: Any) -> None:
    first = espeak_speech(FIRST)
    backend = ByTextBackend(delay_s=0.002)
    robot, mic, _events = _robot([backend], espeak, split_ms=first.duration_ms + 1000)
    assert robot.ears is not None and isinstance(robot.ears.stt, EagerTranscriber)
    stt = robot.ears.stt.stt = UnpunctuatedFirstSTT(first.duration_ms + 1000, FIRST, WHOLE)
    mic.silence(300)
    mic.play(first)
    result = await robot.hear_and_reply()
    assert result is not None and result.speculation == "used"
    assert len(stt.heard_ms) >= 2, "a quiet snapshot and the tail's were transcribed"
    assert len(backend.requests) == 1, "'Hello robot' and 'Hello robot.' are the same words: no second request"
    await robot.close()


async def test_without_the_knob_the_reply_starts_after_the_end(espeak: Any) -> None:
    first = espeak_speech(FIRST)
    robot, mic, events = _robot([ByTextBackend(delay_s=0.002)], espeak, first.duration_ms + 1000, speculative=False)
    mic.silence(300)
    mic.play(first)
    result = await robot.hear_and_reply()
    assert result is not None and result.speculation == ""
    assert _first(events, "first_token").at_ms > _first(events, "speech_ended").at_ms
    await robot.close()


async def test_speaking_again_after_a_pause_drops_the_speculative_reply(espeak: Any) -> None:
    first, second = espeak_speech(FIRST), espeak_speech("Please play some music.")
    backend = ByTextBackend(delay_s=0.15)  # the speculative reply is still streaming when the person goes on
    robot, mic, events = _robot([backend], espeak, split_ms=300 + first.duration_ms + PAUSE_MS / 2)
    mic.silence(300)
    mic.play(first)
    mic.silence(PAUSE_MS)
    mic.play(second)
    result = await robot.hear_and_reply()
    # The reply to the first phrase was dropped; the one started on the whole utterance was used.
    assert result is not None and result.speculation == "used"
    assert len(backend.requests) == 2 and backend.requests[0][-1]["content"] == FIRST
    assert backend.closed_early == 1, "the speculative stream was closed, not left running"
    assert backend.requests[1][-1]["content"] == WHOLE
    assert result.transcript == WHOLE and result.reply == FINAL["Response"] and result.gesture == "sad"
    # The brain kept only the reply that was used.
    assert [(u["content"], json.loads(a["content"])["Sentiment"]) for u, a in robot.brain.history.exchanges] == [
        (WHOLE, "sad")]
    # Nothing of the dropped reply reached the bus, the body or the speaker.
    assert [e.gesture for e in events if e.kind == "gesture_started"] == ["sad"]
    assert not any(getattr(e, "sentiment", "") == "dance" for e in events)
    spoken = [e.text for e in events if e.kind == "audio_started"]
    assert spoken and all(text in FINAL["Response"] for text in spoken)
    assert len(robot.speaker.played()) == len(spoken)  # type: ignore[attr-defined]
    await robot.close()


async def test_going_on_after_a_gap_shorter_than_the_tail_drops_the_early_speculation(espeak: Any) -> None:
    first, second = espeak_speech(FIRST), espeak_speech("Please play some music.")
    backend = ByTextBackend(delay_s=0.15)
    robot, mic, events = _robot([backend], espeak, split_ms=300 + first.duration_ms + 400)
    assert robot.ears is not None and robot.ears.endpointer.pause_hook_ms == 100
    mic.silence(300)
    mic.play(first)
    mic.silence(260)  # webrtc hears ~100 ms of it as speech: the 100 ms snapshot fires, the 200 ms tail never ends
    mic.play(second)
    result = await robot.hear_and_reply()
    assert result is not None and result.transcript == WHOLE
    assert result.reply == FINAL["Response"] and result.gesture == "sad"
    early = [r for r in backend.requests if r[-1]["content"] == FIRST]
    assert backend.closed_early == len(early), "every reply started on the first phrase was stopped"
    assert [u["content"] for u, _a in robot.brain.history.exchanges] == [WHOLE]
    assert [e.gesture for e in events if e.kind == "gesture_started"] == ["sad"]
    assert all(text in FINAL["Response"] for text in (e.text for e in events if e.kind == "audio_started"))
    await robot.close()


async def test_a_backend_failing_during_speculation_does_not_break_the_turn(espeak: Any) -> None:
    first = espeak_speech(FIRST)
    backend = ScriptedBackend().fail("connection reset", transient=True).say(json.dumps(FINAL))
    robot, mic, events = _robot([backend], espeak, split_ms=first.duration_ms + 1000)
    mic.silence(300)
    mic.play(first)
    result = await robot.hear_and_reply()
    assert result is not None and result.speculation == "dropped"
    assert len(backend.requests) == 2, "the turn asked afresh after the end"
    assert result.reply == FINAL["Response"] and result.gesture == "sad"
    assert not any(e.kind == "stage_error" for e in events), "the speculative failure stayed off the bus"
    assert len(robot.brain.history.exchanges) == 1
    await robot.close()


async def test_typed_turns_and_the_paper_profile_never_speculate(espeak: Any) -> None:
    backend = ByTextBackend(delay_s=0.002)
    robot, _mic, _events = _robot([backend], espeak, split_ms=1000)
    result = await robot.reply_to_text(FIRST)
    assert result.speculation == "" and len(backend.requests) == 1
    paper = Robot(Config(), load_profile("paper"), robot.brain, robot.tts, robot.speaker, robot.body, robot.bus,
                  ears=robot.ears)
    assert robot.speculative and not paper.speculative
    await robot.close()


LONG = ("Rome was founded long ago on seven hills by the river. It grew from a small town into a great empire. "
        "Its roads and laws spread across Europe and beyond. Many of its old buildings still stand today. "
        "People visit the Colosseum every single day of the year.")


async def test_a_pending_reply_changes_the_brain_only_when_committed() -> None:
    profile = load_profile("botson")
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "serious", "Response": LONG}))
    brain = Brain(profile, [backend])
    _ = [e async for e in brain.respond("tell me about Rome", 1)]
    assert len(brain.history.exchanges) == 1 and brain._held is not None  # text held for "yes please"
    held = brain._held
    # Thrown away (even after its whole stream): the history and the held text are as they were.
    dropped = brain.speculate("yes please", 2)
    _ = [e async for e in dropped.events]
    await dropped.abort()
    assert len(brain.history.exchanges) == 1 and brain._held is held
    # Committed before its stream ends: the changes are made when it ends, once.
    used = brain.speculate("yes please", 2)
    used.commit()
    assert len(brain.history.exchanges) == 1
    events = [e async for e in used.events]
    used.commit()
    assert events[-1].model == "held" and len(brain.history.exchanges) == 2
    assert brain.history.exchanges[-1][0]["content"] == "yes please"
    assert len(backend.requests) == 1


class _CountingServer:
    """Wraps the llama.cpp server: counts the chunks it makes after the consumer asked it to stop."""

    def __init__(self, server: Any) -> None:
        self.server = server
        self.chunks = 0
        self.after_stop = 0
        self.returned = False

    def handle_chat_completions(self, request: Any, on_chunk: Any) -> Any:
        """The real call, with each chunk counted (and those after on_chunk said stop)."""
        stopped = False

        def counted(chunk: Any) -> bool:
            nonlocal stopped
            self.chunks += 1
            self.after_stop += stopped
            stopped = bool(on_chunk(chunk))
            return stopped

        try:
            return self.server.handle_chat_completions(request, counted)
        finally:
            self.returned = True


async def test_a_dropped_speculation_stops_the_embedded_model() -> None:
    from botson.brain.embedded import EmbeddedBackend

    backend = EmbeddedBackend(seed=7, temperature=0.2)
    server = backend._server = _CountingServer(backend._server)  # type: ignore[assignment]
    brain = Brain(load_profile("botson"), [backend])
    pending = brain.speculate("Tell me a very long story about a dragon and a castle.", 1)
    assert (await anext(pending.events)).kind == "first_token"
    await pending.abort()
    freed = await asyncio.to_thread(backend._lock.acquire, timeout=60)
    assert freed and server.returned, "the llama.cpp call ended: the next request does not wait behind it"
    backend._lock.release()
    assert server.after_stop == 0 and server.chunks < 60, server.chunks  # a whole reply is up to 130
    assert brain.history.exchanges == []
    backend.close()
