"""Charging py-spy's collapsed stacks to the turn's stages."""

from __future__ import annotations

from botson.bench.profile import LOADING, is_idle, stage_of, table, tally

PIPER = "thread (1): w;_worker (concurrent/futures/thread.py:58);PiperTTS.synthesize (botson/voice/tts.py:58);Session.run (onnxruntime/capi/x.py:220)"
WHISPER = "thread (2): e;EagerTranscriber.transcribe (botson/ears/eager.py:70);WhisperModel.transcribe (faster_whisper/transcribe.py:900)"
IDLE = "thread (3): MainThread;BaseEventLoop._run_once (asyncio/base_events.py:1884);EpollSelector.select (selectors.py:468)"
LOAD = "thread (3): MainThread;build_robot (botson/orchestrator.py:380);PiperVoice.load (piper/voice.py:193)"


def test_innermost_engine_frame_names_the_stage() -> None:
    assert stage_of(PIPER) == "text-to-speech (piper)"
    assert stage_of(WHISPER) == "speech-to-text (faster-whisper)"
    assert stage_of(LOAD) == LOADING


def test_waiting_threads_are_not_work() -> None:
    assert is_idle(IDLE)
    assert not is_idle(PIPER)


def test_tally_sums_samples_and_table_shows_shares() -> None:
    counts = tally([f"{PIPER} 30", f"{WHISPER} 10", f"{IDLE} 500", "garbage"])
    assert counts == {"text-to-speech (piper)": 30, "speech-to-text (faster-whisper)": 10}
    text = table(counts, rate_hz=10.0)
    assert "| text-to-speech (piper) | 3.0 | 75% |" in text
    assert text.splitlines()[-1] == "| total | 4.0 | 100% |"
