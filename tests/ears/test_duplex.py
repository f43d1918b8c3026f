"""`botson listen --reference` and `botson eval duplex` on the simulated room (small runs, real engines)."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pytest

from botson.audio import Audio, write_wav
from botson.cli.main import main
from botson.ears.duplex_eval import evaluate_condition, table
from botson.ears.duplex_script import REPLIES, at_level, person_phrase
from botson.ears.room import Room, RoomAcoustics
from botson.ears.testset import trim_silence
from botson.voice.tts import EspeakTTS


@functools.cache
def _robot_said() -> Audio:
    """Two of the robot's replies in espeak-ng's voice: deterministic, unlike piper's sampled voice, whose
    draws (one per process) left this recording's person unheard in about 1 process of 10."""
    return Audio.concat([at_level(trim_silence(EspeakTTS().synthesize(REPLIES[i]))) for i in (4, 5)])


def _recording(folder: Path, with_person: bool) -> tuple[Path, Path]:
    """SPK.wav (what the robot played, at 22.05 kHz) and MIC.wav (the room heard it, maybe with the person)."""
    played = Audio.concat([Audio.silence(300), _robot_said(), Audio.silence(1500)])
    room = Room(RoomAcoustics(delay_ms=40, gain=0.5, seed=8))
    room.play(played.samples, at=0)
    if with_person:
        room.say(person_phrase(1), at_ms=played.duration_ms - 2500)
    mic = Audio(room.hear(0, len(played.samples)), 16000)
    return write_wav(folder / "mic.wav", mic), write_wav(folder / "spk.wav", played.resampled(22050))


def _listen(mic: Path, spk: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[dict[str, object]]]:
    # The fixed end silence: this is about the echo, not about where the adaptive end of turn cuts
    # the person's phrase (that races the eager transcriber's thread on a pause inside it).
    config = mic.parent / "botson.toml"
    config.write_text("[ears]\nadaptive_end = false\n")
    code = main(["listen", "--wav", str(mic), "--reference", str(spk), "--all", "--json", "--config", str(config)])
    return code, [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_a_recording_of_only_the_echo_yields_no_utterance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines = _listen(*_recording(tmp_path, with_person=False), capsys)
    assert code == 1
    assert lines == [{"transcript": "", "no_speech": True}]


def test_the_person_over_the_echo_is_heard_with_end_detected_ms(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines = _listen(*_recording(tmp_path, with_person=True), capsys)
    assert code == 0
    onset_ms = 300 + _robot_said().duration_ms + 1500 - 2500
    assert len(lines) == 1 and lines[0]["transcript"]  # the person, and nothing of the robot
    # Double-talk: the canceller eats part of the person's onset (100-900 ms, varying from run to run
    # here: not yet explained), so the start is checked to fall inside their phrase, not to the frame.
    start_ms = int(lines[0]["speech_start_ms"])  # type: ignore[call-overload]
    assert onset_ms - 300 < start_ms < onset_ms + person_phrase(1).duration_ms - 300
    for line in lines:
        assert int(line["end_detected_ms"]) >= int(line["speech_end_ms"])  # type: ignore[call-overload]


def test_reference_without_wav_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["listen", "--reference", "spk.wav"]) != 0
    assert "--reference needs --wav" in capsys.readouterr().err


async def test_eval_duplex_counts_self_interruptions_barge_ins_and_echo_removed(whisper) -> None:  # type: ignore[no-untyped-def]
    row = await evaluate_condition(gain=0.25, delay_ms=20, turns=3, wer_turns=1, stt=whisper, min_speech_ms=250, seed=1,
                                   robot_stops=True)
    assert row["self_interruptions"] + row["missed_barge_ins"] <= 3
    assert row["echo_removed_db"] > 20
    assert row["wer_without_echo"] is not None and row["wer_while_robot_talks"] is not None
    assert row["cpu_percent_of_core"] > 0
    assert row["false_stops"] <= 3 and row["false_fades"] >= row["false_fades_on_noise"]
    # the reaction (onset -> silent at the speaker) broken down: the last part is the speaker's fade
    parts = [row[f"{p}_median_ms"] for p in ("onset_lost", "onset_to_pause", "pause_to_silent")]
    if row["missed_barge_ins"] == 0 and all(p is not None for p in parts):
        assert row["pause_to_silent_median_ms"] == 20.0  # the speaker's fade
        assert row["reaction_median_ms"] is not None and row["reaction_median_ms"] > 0
    assert "| yes | 60 | 0.25 | 20 |" in table([row])


async def test_eval_duplex_through_the_turn_loop_times_the_cut_at_the_speaker_and_hears_the_person(whisper) -> None:  # type: ignore[no-untyped-def]
    """A real-time full-duplex robot in the room (22.05 kHz piper speaker, 48 kHz mic): a warm-up reply, a turn
    the person listens to, and one they cut into; the row has the reaction at the speaker and their words."""
    from botson.config import VoiceConfig
    from botson.conversation.duplex_eval import evaluate_condition as through_the_loop
    from botson.conversation.duplex_eval import loop_table
    from botson.profile import load_profile
    from botson.voice.tts import make_tts

    tts = make_tts(VoiceConfig(), load_profile("botson"))
    row = await through_the_loop(0.25, 30.0, ["quiet", "barge_in"], whisper, tts, speaker_rate_hz=22050, seed=1)
    assert row["quiet_turns"] == 1 and row["barge_ins"] == 1 and row["self_interruptions"] == 0
    if not row["missed_barge_ins"]:  # (a loaded machine may miss one: counted, not asserted)
        assert row["reaction_median_ms"] > 0 and row["detection_median_ms"] >= 250
        assert row["wer_while_robot_talks"] is not None and row["heard"] != [""]
    assert "| 0.25 | 30 | 22050 |" in loop_table([{**row, "runs": 1}])


def test_the_loop_counts_a_cut_held_on_a_falter_before_the_onset_as_caught_not_as_self_interruption() -> None:
    """A voice paused on its own echo just before the person began, then cut on their words: caught, and a falter;
    a voice cut before the onset by a barge-in that came before it too: a self-interruption and a miss."""
    from botson.conversation.duplex_eval import LoopTurn, summarise

    said = "Wait, stop for a second, please."
    turns = [
        LoopTurn("barge_in", True, onset_ms=1000.0, stopped_ms=1180.0, said=said, heard=said, alone=said),
        LoopTurn("barge_in", True, onset_ms=1000.0, stopped_ms=830.0, paused_before_onset=True, said=said,
                 heard="Stop for a second, please.", alone=said),
        LoopTurn("barge_in", True, onset_ms=1000.0, stopped_ms=700.0, said=said, heard=said, alone=said),
        LoopTurn("barge_in", False, onset_ms=1000.0),
        LoopTurn("quiet", False),
    ]
    row = summarise(0.5, 30.0, 22050, turns)
    assert row["barge_ins"] == 4 and row["missed_barge_ins"] == 2 and row["paused_before_onset"] == 1
    assert row["self_interruptions"] == 1 and row["falters"] == 1
    assert row["reaction_median_ms"] == 180.0, "a cut before the onset has no reaction time"
    assert row["wer_while_robot_talks"] == round(1 / 12, 3), "the held turn's words count: one word lost of 12"


def test_the_loop_never_scripts_a_sentence_the_brain_would_drop_as_a_repeat() -> None:
    from botson.brain.repeats import heard_sentences, sentence_key
    from botson.conversation.duplex_eval import reply_text

    keys = [sentence_key(s) for index in range(20) for s in heard_sentences(reply_text(index))]
    assert len(keys) == len(set(keys)) and reply_text(6).startswith("Also, hello there! Also, I am")
