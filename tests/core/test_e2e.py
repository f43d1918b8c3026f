"""The whole loop on the real embedded engines: whisper, SmolLM2 in llama.cpp, piper, the sim body."""

import pytest

from botson.audio import read_wav
from botson.body.sim import SimBody
from botson.config import load_config
from botson.conversation import build_robot
from botson.demo import DEMO_UTTERANCES, ensure_utterances
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.record.sqlite import Recorder
from botson.voice.speakers import RecordingSpeaker

pytestmark = pytest.mark.slow

KEY_WORDS = ("sam", "crossword", "dance", "name")


async def test_recorded_conversation_through_the_real_engines(tmp_path):
    config = load_config(overrides={"record.path": str(tmp_path / "log.sqlite")})
    profile = load_profile(config.profile)
    bus = EventBus()
    events = []
    bus.listen(events.append)
    mic = FakeMic(realtime=False)  # faster than real time: this test is about the engines, not the clock
    recorder = Recorder(config.record.sqlite_path())
    robot = build_robot(config, profile, source=mic, speaker=RecordingSpeaker(realtime=False),
                        body=SimBody(bus, seed=3, time_scale=0.2), bus=bus, recorder=recorder,
                        out_dir=tmp_path)
    await robot.start()
    await robot.new_conversation({"mode": "test"})
    results = []
    for wav, key in zip(ensure_utterances(), KEY_WORDS, strict=False):
        mic.play(read_wav(wav))
        result = await robot.hear_and_reply()
        assert result is not None
        results.append((result, key))
    await robot.close()

    for result, key in results:
        assert key in result.transcript.lower(), result.transcript
        assert result.sentiment in profile.sentiment_names
        assert result.reply.strip()
        assert result.gesture
        duration_s = read_wav(result.audio_path).duration_ms / 1000
        assert 0.3 < duration_s < 30, duration_s
        assert result.timings_ms["speech_end_detected"] > 0
        assert result.timings_ms["first_audio"] <= result.timings_ms["turn_done"]
    assert sum(e.kind == "gesture_started" for e in events) == len(results)
    assert len(recorder.turns()) == len(results)
    assert len(DEMO_UTTERANCES) >= 3
