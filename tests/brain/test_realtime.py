"""The realtime brain against the reference realtime server: whole turns through the robot, faults, barge-in."""

from __future__ import annotations

import asyncio
import json
import logging

import numpy as np
import pytest
from openai.types.realtime import RealtimeServerEvent
from pydantic import TypeAdapter

from botson.audio import Audio
from botson.bench.realtime_server import RealtimeReferenceServer
from botson.bench.utterances import ensure_bench_utterances, load_utterance
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.realtime import RealtimeSession, RealtimeSettings
from botson.brain.scripted import ScriptedBackend
from botson.config import load_config
from botson.conversation import build_robot
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.record.sqlite import Recorder
from botson.voice.speakers import FADE_MS, RecordingSpeaker, fade_out

PROFILE = load_profile("botson")
KEY_ENV = "BOTSON_REALTIME_TEST_KEY"
KEY = "sk-realtime-ThisIsASecret0123456789"
FALLBACK_REPLY = json.dumps({"Sentiment": "serious", "Response": "This is the cascaded brain answering."})


@pytest.fixture(scope="module")
def server():
    """One reference realtime server (Whisper and piper loaded once) that checks the key."""
    with RealtimeReferenceServer(key=KEY) as reference:
        yield reference


@pytest.fixture(autouse=True)
def fresh(server, monkeypatch):
    """The key in the environment; the server well-behaved unless a test says otherwise."""
    monkeypatch.setenv(KEY_ENV, KEY)
    server.fault, server.style = "", "tool_first"
    yield


def _utterance(index: int = 0) -> Audio:
    """A bench utterance, then the silence that lets the ears end the turn."""
    return Audio.concat([load_utterance(ensure_bench_utterances()[index][1]), Audio.silence(1200)])


class Rig:
    """A robot on the realtime model with the reference server, a fake mic, a recording speaker, a log."""

    def __init__(self, server: RealtimeReferenceServer, tmp_path, speaker_realtime: bool = False,
                 duplex: str = "half", **brain: object) -> None:
        overrides = {"brain.model": "realtime:gpt-realtime", "brain.base_url": server.base_url,
                     "brain.api_key_env": KEY_ENV, "brain.realtime_first_audio_timeout_s": 10.0,
                     "ears.speculative_reply": False, "ears.duplex": duplex,
                     **{f"brain.{k}": v for k, v in brain.items()}}
        config = load_config(None, overrides)
        self.bus = EventBus()
        self.events: list = []
        self.bus.listen(self.events.append)
        # The speaker plays in real time only where a test cuts a reply by what was heard (barge-in).
        # Full duplex: a mic behind a perfect echo canceller (it hears the person, never the robot).
        self.mic = FakeMic(realtime=True, echo_free=duplex != "half")
        self.speaker = RecordingSpeaker(realtime=speaker_realtime)
        self.recorder = Recorder(tmp_path / "log.sqlite")
        self.robot = build_robot(config, PROFILE, source=self.mic, speaker=self.speaker,
                                 body=SimBody(self.bus, seed=3, time_scale=0.2), bus=self.bus,
                                 recorder=self.recorder, brain=Brain(PROFILE, [ScriptedBackend().say(FALLBACK_REPLY)]))

    async def turn(self, index: int = 0):
        """Say one utterance and wait for the robot's answer."""
        self.mic.play(_utterance(index))
        return await asyncio.wait_for(self.robot.hear_and_reply(), 60)

    def first(self, kind: str, turn: int):
        """The first event of a kind in a turn."""
        return next(e for e in self.events if e.kind == kind and e.turn == turn)

    def errors(self) -> list[str]:
        """Every StageError message."""
        return [e.message for e in self.events if e.kind == "error"]


async def test_a_realtime_turn_speaks_gestures_first_and_records_both_sides(server, tmp_path):
    """Audio streams up, the reply streams to the speaker, the gesture starts no later than the audio."""
    rig = Rig(server, tmp_path)
    await rig.robot.start()
    result = await rig.turn(0)
    await rig.robot.close()
    assert not rig.errors(), rig.errors()
    assert result is not None and result.reply.startswith("Hello there!") and result.sentiment == "greeting"
    assert "sam" in result.transcript.lower() and not rig.errors()
    assert rig.first("gesture_started", 1).at_ms <= rig.first("audio_started", 1).at_ms
    assert rig.first("reply_audio_arrived", 1).at_ms <= rig.first("audio_started", 1).at_ms
    assert rig.speaker.played() and sum(a.duration_ms for a in rig.speaker.played()) > 1000
    assert {"speech_end_detected", "first_audio", "sentiment_known", "turn_done"} <= set(result.timings_ms)
    turns = rig.recorder.turns()
    assert turns[0]["reply"] == result.reply and turns[0]["transcript"] == result.transcript
    assert turns[0]["model"] == "realtime:gpt-realtime"
    assert any(e["type"] == "input_audio_buffer.append" for e in server.received)
    assert [e["type"] for e in server.received if e["type"] in ("input_audio_buffer.commit", "response.create")] \
        == ["input_audio_buffer.commit", "response.create"]
    database = (tmp_path / "log.sqlite").read_bytes()
    assert KEY.encode() not in database
    _check_protocol(server)


async def _next_received(server: RealtimeReferenceServer, kind: str, seen: int, timeout_s: float = 30.0) -> dict:
    """The first event of this kind the server receives after the `seen` it had: the client's send
    is done when the turn returns, but the server may not have read it yet."""
    deadline = asyncio.get_running_loop().time() + timeout_s
    while True:
        found = [e for e in server.received if e["type"] == kind]
        if len(found) > seen:
            return found[seen]
        assert asyncio.get_running_loop().time() < deadline, f"the server never received {kind}"
        await asyncio.sleep(0.02)


def _count_received(server: RealtimeReferenceServer, kind: str) -> int:
    """How many events of this kind the server has received so far (it is shared by the tests)."""
    return sum(e["type"] == kind for e in server.received)


def _check_protocol(server: RealtimeReferenceServer) -> None:
    """The reference server cannot drift from the protocol: the SDK's own types validate all it sent."""
    adapter = TypeAdapter(RealtimeServerEvent)
    assert server.sent
    for event in server.sent:
        if event["type"] != "response.thinking.delta":  # the 'unknown' fault's deliberate stranger
            adapter.validate_python(event)


async def test_the_session_keeps_the_conversation_and_a_new_one_is_replayed(server, tmp_path):
    """Two turns in one session; after a drop, the next session starts with the earlier exchanges as text."""
    rig = Rig(server, tmp_path)
    await rig.robot.start()
    await rig.turn(0)
    sessions = server.sessions
    await rig.turn(2)
    assert server.sessions == sessions and len(server.conversation) == 4
    server.fault = "drop"
    dropped = await rig.turn(4)
    assert dropped is not None and dropped.reply == "This is the cascaded brain answering."
    assert any("closed" in m and "the person heard" in m for m in rig.errors())
    server.fault = ""
    await rig.turn(7)
    await rig.robot.close()
    replayed = [item["text"] for item in server.conversation[:6]]
    assert replayed[1].startswith("Hello there!") and replayed[5] == "This is the cascaded brain answering."
    assert len(rig.recorder.turns()) == 4


@pytest.mark.parametrize("fault", ["refuse_key", "no_audio", "pcmu"])
async def test_a_failing_server_is_answered_by_the_cascaded_brain(server, tmp_path, fault):
    """Refused key, no audio, an audio format not agreed: one line each, and the person still hears an answer."""
    server.fault = fault
    rig = Rig(server, tmp_path, realtime_first_audio_timeout_s=1.5)
    await rig.robot.start()
    result = await rig.turn(0)
    await rig.robot.close()
    assert result is not None and result.reply == "This is the cascaded brain answering."
    assert "sam" in result.transcript.lower()
    (error,) = [m for m in rig.errors()]
    expected = {"refuse_key": f"401 unauthorized: 127.0.0.1:{server.port}".split(":")[0],
                "no_audio": "nothing from the server", "pcmu": "audio/pcmu"}[fault]
    assert expected in error and "\n" not in error and KEY not in error
    assert rig.recorder.turns()[0]["reply"] == result.reply


async def test_unknown_and_malformed_events_are_ignored_and_logged_once(server, tmp_path, caplog):
    """An unknown event type and a line that is not JSON before each reply: two turns, two warnings in all."""
    caplog.set_level(logging.WARNING, logger="botson.realtime")
    server.fault = "unknown"
    rig = Rig(server, tmp_path)
    await rig.robot.start()
    first, second = await rig.turn(0), await rig.turn(2)
    await rig.robot.close()
    assert first and second and first.reply.startswith("Hello") and second.sentiment == "happy"
    warnings = [r for r in caplog.records if r.name == "botson.realtime"]
    assert len(warnings) == 2 and not rig.errors()


async def test_barge_in_cancels_stops_and_truncates_at_what_was_played(server, tmp_path):
    """Cut mid-reply: response.cancel, the speaker stops, the item is truncated at the audio played."""
    rig = Rig(server, tmp_path, speaker_realtime=True)
    await rig.robot.start()
    strategy = rig.robot.turn_taking

    audio_started = asyncio.Event()
    rig.bus.listen(lambda e: audio_started.set() if e.kind == "audio_started" else None)

    async def cut_after_first_audio():
        await asyncio.wait_for(audio_started.wait(), 60)
        await asyncio.sleep(0.8)
        await strategy.barge_in()

    truncates = _count_received(server, "conversation.item.truncate")
    cutter = asyncio.create_task(cut_after_first_audio())
    result = await rig.turn(0)
    await cutter
    truncate = await _next_received(server, "conversation.item.truncate", truncates)
    await rig.robot.close()
    played_ms = sum(a.duration_ms for a in rig.speaker.played())
    assert abs(truncate["audio_end_ms"] - played_ms) < 150
    assert any(e["type"] == "response.cancel" for e in server.received)
    assert result is not None and result.repaired and result.repaired[0].startswith("cut by the person")
    full = "Hello there! It is lovely to meet you. How can I help you today?"
    assert 0 < len(result.reply) < len(full)
    assert server.conversation[1]["text"] != full  # the model's memory matches what was heard
    assert any(e.kind == "audio_ended" and e.stopped for e in rig.events)
    _check_protocol(server)


async def test_full_duplex_talking_over_the_reply_cancels_truncates_and_is_heard_next(server, tmp_path):
    """The barge-in detector on the open mic cuts the realtime reply; the person's words are the next turn."""
    rig = Rig(server, tmp_path, speaker_realtime=True, duplex="full")
    await rig.robot.start()
    assert not rig.robot.turn_taking.mutes_mic
    loop, cut_in = asyncio.get_running_loop(), []

    def talk_over(event) -> None:
        if event.kind == "audio_started" and not cut_in:
            cut_in.append(loop.call_later(0.8, rig.mic.play, _utterance(1)))

    rig.bus.listen(talk_over)
    truncates = _count_received(server, "conversation.item.truncate")
    cut = await rig.turn(0)
    assert cut is not None and cut.interrupted and cut.repaired[0].startswith("cut by the person")
    kinds = [e.kind for e in rig.events]
    # the voice fades out at the first pitched speech, before the cut (not an abrupt stop at the barge-in)
    assert kinds.index("voice_paused") < kinds.index("barge_in") < kinds.index("reply_interrupted")
    truncate = await _next_received(server, "conversation.item.truncate", truncates)
    played_ms = sum(a.duration_ms for a in rig.speaker.played())
    assert abs(truncate["audio_end_ms"] - played_ms) < 150
    assert any(e["type"] == "response.cancel" for e in server.received)
    assert rig.mic.heard_while_muted_ms == 0  # the mic stayed open
    # The next turn hears what the person said over the reply, from its start (the server transcribes it).
    answer = await asyncio.wait_for(rig.robot.hear_and_reply(), 60)
    await rig.robot.close()
    assert answer is not None and not answer.interrupted and answer.reply
    said = ensure_bench_utterances()[1][0].lower().strip(".?!").split()
    assert said[0] in answer.transcript.lower()
    _check_protocol(server)


async def test_sentiment_as_its_own_response_and_as_a_spoken_prefix(server, tmp_path):
    """A model that calls the function alone is answered and asked to speak; the prefix way reads the first word."""
    server.style = "tool_alone"
    rig = Rig(server, tmp_path)
    await rig.robot.start()
    alone = await rig.turn(0)
    await rig.robot.close()
    assert alone is not None and alone.sentiment == "greeting" and alone.reply.startswith("Hello there!")
    assert any(e["type"] == "conversation.item.create" and e["item"]["type"] == "function_call_output"
               for e in server.received)
    assert rig.first("gesture_started", 1).at_ms <= rig.first("audio_started", 1).at_ms
    server.style = "tool_first"
    prefix = Rig(server, tmp_path, realtime_sentiment="prefix")
    await prefix.robot.start()
    spoken = await prefix.turn(5)
    await prefix.robot.close()
    assert spoken is not None and spoken.sentiment == "serious" and spoken.reply.startswith("That is a good question")
    updates = [e["session"] for e in server.received if e["type"] == "session.update"]
    assert "tools" in updates[-2] and "tools" not in updates[-1]
    _check_protocol(server)


async def test_server_turn_detection_commits_and_replies_by_itself(server, tmp_path):
    """server_vad: the server hears the end, commits and replies; Botson sends neither commit nor response.create."""
    rig = Rig(server, tmp_path, realtime_turn_detection="server_vad")
    await rig.robot.start()
    before = len(server.received)
    result = await rig.turn(0)
    await rig.robot.close()
    assert result is not None and result.reply.startswith("Hello there!") and not rig.errors()
    sent_by_botson = {e["type"] for e in server.received[before:]}
    assert "input_audio_buffer.commit" not in sent_by_botson and "response.create" not in sent_by_botson
    update = next(e for e in reversed(server.received) if e["type"] == "session.update")
    assert update["session"]["audio"]["input"]["turn_detection"]["type"] == "server_vad"
    assert any(e["type"] == "input_audio_buffer.speech_stopped" for e in server.sent)
    _check_protocol(server)


async def test_azure_realtime_sends_the_key_as_api_key_with_the_deployment(server):
    """azure-realtime: the SDK's Azure websocket with api-key, api-version and the deployment."""
    settings = RealtimeSettings(model="my-realtime", key_env=KEY_ENV, azure_endpoint=server.base_url,
                                azure_api_version="2025-04-01-preview",
                                websocket_base_url=f"ws://127.0.0.1:{server.port}/openai")
    session = RealtimeSession(settings, "You are Botson.", PROFILE.sentiment_names)
    await session.open()
    assert session.name == "azure-realtime:my-realtime" and session.connected
    await session.close()


def test_realtime_config_errors_name_the_key():
    """A realtime model as a fallback, a bad turn detection: one line naming the key."""
    from botson.brain.factory import make_brain
    from botson.errors import ConfigError

    with pytest.raises(ConfigError, match=r"brain.fallback\[0\]"):
        make_brain(load_config(None, {"brain.fallback": ["realtime:gpt-realtime"]}), PROFILE)
    with pytest.raises(ConfigError, match="brain.realtime_turn_detection.*semantic_vad"):
        load_config(None, {"brain.realtime_turn_detection": "vad"})


async def test_full_duplex_a_short_word_over_the_reply_pauses_it_and_it_goes_on_where_it_paused(server, tmp_path):
    """200 ms of a word fades the realtime reply out; it is no barge-in, so the reply resumes and is heard whole."""
    from botson.ears.duplex_script import short_word

    rig = Rig(server, tmp_path, speaker_realtime=True, duplex="full")
    await rig.robot.start()
    loop, sounded = asyncio.get_running_loop(), []

    def noise_over(event) -> None:
        if event.kind == "audio_started" and not sounded:
            sounded.append(loop.call_later(0.8, rig.mic.play, short_word()))

    rig.bus.listen(noise_over)
    before = len(server.received)  # (the module's server has this file's earlier tests' events)
    result = await rig.turn(0)
    await rig.robot.close()
    assert result is not None and not result.interrupted
    kinds = [e.kind for e in rig.events]
    assert "barge_in" not in kinds and not any(e["type"] == "response.cancel" for e in server.received[before:])
    assert kinds.index("voice_paused") < kinds.index("voice_resumed")
    played = rig.speaker.played()
    # the stretch stopped at the pause ends with a fade of the very samples the next playback starts with
    fade = played[0].sample_rate_hz * FADE_MS // 1000
    assert any(len(after.samples) > fade and len(cut.samples) > fade
               and np.array_equal(cut.samples[-fade:], fade_out(after.samples[:fade]))
               for cut, after in zip(played, played[1:], strict=False))
