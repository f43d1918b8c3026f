"""The end-of-turn decision: the policy's table, and the endpointer holding through a pause inside a sentence."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from botson.audio import Audio, write_wav
from botson.cli.main import main
from botson.config import EarsConfig
from botson.ears import make_endpointer, make_hearing
from botson.ears.end_of_turn import OPENER, EndOfTurn, TurnPolicy
from botson.ears.prosody import Contour
from botson.ears.sources import WavSource
from botson.ears.turn import Verdict
from botson.ears.turnset import espeak_ssml, longest_gap_ms, paused_piper
from botson.events import Event

POLICY = TurnPolicy(min_silence_ms=200, end_silence_ms=800, max_silence_ms=2000, sure_p=0.9, finished_p=0.5,
                    unfinished_p=0.05)


@pytest.mark.parametrize(("probability", "words", "known", "needed_ms"), [
    (0.95, None, False, 200),           # the model is sure: no need to wait for the words
    (0.95, Verdict.INCOMPLETE, True, 2000),  # ...but 'and', 'the', '...' hold the turn open
    (0.5, None, False, 2000),           # not sure: wait for the transcript
    (None, None, False, 2000),          # the model has not answered yet
    (0.3, Verdict.COMPLETE, True, 200),  # finished words, model not against
    (0.01, Verdict.COMPLETE, True, 800),  # finished words, model strongly against: the unsure silence
    (0.7, None, True, 200),             # words say neither: the model decides
    (0.2, None, True, 800),
])
def test_policy_table(probability: float | None, words: Verdict | None, known: bool, needed_ms: int) -> None:
    assert POLICY.silence_needed_ms(probability, words, known) == needed_ms


def test_finished_words_whisper_doubts_the_end_of_wait_the_unsure_silence() -> None:
    policy = TurnPolicy(end_silence_ms=1200, end_mark_min_p=0.5)
    needed = [policy.silence_needed_ms(0.5, Verdict.COMPLETE, True, end_p=p) for p in (0.3, 0.8, None)]
    assert needed == [1200, 200, 200]  # a doubted mark waits; a sure one, or none measured, ends soon
    assert policy.silence_needed_ms(0.5, Verdict.INCOMPLETE, True, end_p=0.9) == 2000  # open words still hold
    assert TurnPolicy(end_silence_ms=1200, end_mark_min_p=0.0).silence_needed_ms(
        0.5, Verdict.COMPLETE, True, end_p=0.01) == 200  # 0: the cue is off


LEVEL_PITCH = Contour(end_st=0.2, slope_st_per_s=0.0, pitched_ms=600.0)


def test_a_sure_end_mark_lifts_the_level_tone_veto() -> None:
    sure = TurnPolicy(end_silence_ms=1200, sure_mark_p=0.8)
    level = [sure.silence_needed_ms(0.5, Verdict.COMPLETE, True, pitch=LEVEL_PITCH, end_p=p) for p in (0.85, 0.6, None)]
    assert level == [200, 1200, 1200]  # only a sure mark overrules the level tone
    assert sure.silence_needed_ms(0.5, Verdict.COMPLETE, True, cues=frozenset({OPENER}), end_p=0.95) == 1200
    assert sure.silence_needed_ms(0.5, Verdict.INCOMPLETE, True, pitch=LEVEL_PITCH, end_p=0.99) == 2000  # open words
    both = replace(sure, sure_mark_silence_ms=700, sure_mark_rules=("level", "opener"))
    assert both.silence_needed_ms(0.5, Verdict.COMPLETE, True, cues=frozenset({OPENER}), end_p=0.95) == 700
    assert both.silence_needed_ms(0.5, Verdict.COMPLETE, True, pitch=LEVEL_PITCH, end_p=0.95) == 700
    assert TurnPolicy(end_silence_ms=1200).silence_needed_ms(  # the policy's own default: off
        0.5, Verdict.COMPLETE, True, pitch=LEVEL_PITCH, end_p=0.99) == 1200


def test_the_middle_rung_shortens_only_the_level_tone_wait() -> None:
    rung = TurnPolicy(end_silence_ms=1200, level_silence_ms=900)
    assert rung.silence_needed_ms(0.5, Verdict.COMPLETE, True, pitch=LEVEL_PITCH) == 900
    assert rung.silence_needed_ms(0.5, Verdict.COMPLETE, True, cues=frozenset({OPENER})) == 1200
    assert rung.silence_needed_ms(0.5, None, True, pitch=LEVEL_PITCH) == 1200  # words saying neither: unsure


def test_the_decision_reads_the_end_mark_probability_the_transcript_carries() -> None:
    from botson.ears.stt import Transcript
    from botson.ears.turn import TurnJudgement

    class Half:
        name = "half"

        def judge(self, samples, text):  # type: ignore[no-untyped-def]
            return TurnJudgement.from_probability(0.5)

    decision = EndOfTurn(Half(), TurnPolicy(end_silence_ms=1200, end_mark_min_p=0.5, level_vetoes=False), wait=True)
    decision.pause(Audio.silence(500).samples)
    for end_p, needed_ms in ((0.35, 1200), (0.9, 200)):
        decision.words = lambda p=end_p: Transcript.scored("Could you please?", p)  # type: ignore[misc]
        assert decision.silence_needed_ms() == needed_ms
    decision.close()


def test_without_a_transcript_the_model_alone_decides() -> None:
    class Fixed:
        name = "fixed"

        def judge(self, samples, text):  # type: ignore[no-untyped-def]
            from botson.ears.turn import TurnJudgement

            return TurnJudgement.from_probability(0.7)

    decision = EndOfTurn(Fixed(), POLICY, wait=True)
    decision.pause(Audio.silence(500).samples)
    assert decision.probability == 0.7 and decision.silence_needed_ms() == 200
    decision.resume()
    assert decision.probability is None
    decision.close()


def _hearing(whisper, path: Path):  # type: ignore[no-untyped-def]
    """The botson-profile ears with the turn model, waiting for the model and whisper (faster than real time)."""
    hearing = make_hearing(EarsConfig(), 800, source=WavSource(path, realtime=False), stt=whisper,
                           short_end_silence_ms=200)
    assert hearing.endpointer.end_of_turn is not None
    assert hearing.endpointer.end_of_turn.policy.end_silence_ms == 1200
    hearing.endpointer.end_of_turn.wait = True
    hearing.stt.wait_for_text = True  # type: ignore[attr-defined]
    return hearing


async def _listen(hearing):  # type: ignore[no-untyped-def]
    events: list[Event] = []
    utterance = await hearing.endpointer.listen(hearing.source, events.append)
    assert utterance is not None
    return utterance


async def test_a_pause_inside_a_sentence_does_not_end_the_turn(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    speech = espeak_ssml('I was thinking about <break time="850ms"/> going to the beach tomorrow.', "en-us", 165, 50)
    gap_start_ms, gap_end_ms = longest_gap_ms(speech)
    assert gap_end_ms - gap_start_ms > 700
    path = write_wav(tmp_path / "paused.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    utterance = await _listen(_hearing(whisper, path))
    assert utterance.end_audio_ms > 500 + gap_end_ms + 500  # the whole sentence, not its first half
    assert utterance.turn_probability is not None


async def test_a_held_first_half_that_reads_finished_waits_for_the_rest(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    """Whisper punctuates 'Could you please' as a sentence at the pause; its pitch stayed level, so the ears wait."""
    speech = espeak_ssml('Could you please <break time="850ms"/> remind me about the meeting?', "en-us", 165, 50)
    _, gap_end_ms = longest_gap_ms(speech)
    path = write_wav(tmp_path / "paused.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    hearing = _hearing(whisper, path)
    utterance = await _listen(hearing)
    assert utterance.end_audio_ms > 500 + gap_end_ms + 500  # the whole sentence, not 'Could you please?'
    assert hearing.endpointer.end_of_turn is not None and hearing.endpointer.end_of_turn.pitch is not None


async def test_a_finished_question_ends_sooner_than_the_end_silence(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    speech = espeak_ssml("Tell me a joke.", "en-us", 165, 50)
    path = write_wav(tmp_path / "done.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    hearing = _hearing(whisper, path)
    utterance = await _listen(hearing)
    assert 200 <= utterance.end_detected_audio_ms - utterance.end_audio_ms < 1200
    assert hearing.endpointer.ended_early
    assert utterance.end_tone == "fallen"  # a statement's final lowering


async def test_after_a_greeting_and_its_comma_the_ears_wait_for_the_rest(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    """piper's 'Hello Botson,' falls at the comma and Whisper writes 'Hello Botson.': the pitch would end the turn
    there; an opener said alone waits the unsure silence instead."""
    from botson.voice.tts import PiperTTS

    speech, phrases = paused_piper(PiperTTS(), "Hello Botson,", "my name is Sam.", 850.0)
    path = write_wav(tmp_path / "comma.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    utterance = await _listen(_hearing(whisper, path))
    assert utterance.end_audio_ms > 500 + phrases[1][0] + 500  # the whole sentence, not 'Hello Botson.'


async def test_a_wh_question_that_ends_level_still_ends_soon(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    """espeak-ng's 'Why is the sky blue?' ends above its median pitch (level); the whole question in the words ends it."""
    speech = espeak_ssml("Why is the sky blue?", "en-us", 165, 50)
    path = write_wav(tmp_path / "where.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    hearing = _hearing(whisper, path)
    utterance = await _listen(hearing)
    assert utterance.end_tone == "level"
    assert hearing.endpointer.ended_early and utterance.end_detected_audio_ms - utterance.end_audio_ms < 1200


@pytest.mark.slow
def test_listen_json_reports_the_end_decision(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    speech = espeak_ssml("Tell me a joke.", "en-us", 165, 50)
    path = write_wav(tmp_path / "done.wav", Audio.concat([Audio.silence(500), speech, Audio.silence(2500)]))
    assert main(["listen", "--wav", str(path), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["end_detected_ms"] - row["speech_end_ms"] < 1200 and 0 <= row["turn_probability"] <= 1
    assert row["end_tone"] == "fallen"


def test_the_end_mark_cue_is_a_config_key_off_by_default() -> None:
    from botson.config import load_config
    from botson.errors import ConfigError

    with pytest.raises(ConfigError, match="0 \\(off\\) to 1"):
        load_config(overrides={"ears.end_mark_min_p": 1.5})
    for value in (0.0, 0.5):
        endpointer = make_endpointer(EarsConfig(end_mark_min_p=value), 800, 200)
        assert endpointer.end_of_turn is not None and endpointer.end_of_turn.policy.end_mark_min_p == value


def test_the_sure_end_mark_is_off_by_default_and_when_on_makes_whisper_score(tmp_path: Path) -> None:
    from botson.config import load_config
    from botson.ears.end_of_turn import SURE_MARK_P
    from botson.errors import ConfigError
    from botson.profile import load_profile

    with pytest.raises(ConfigError, match="ears.sure_mark_p.*0 \\(off\\) to 1"):
        load_config(overrides={"ears.sure_mark_p": 1.5})
    paper, quiet = load_profile("paper"), write_wav(tmp_path / "quiet.wav", Audio.silence(300))
    scored = {}
    for name, config, short_ms in (("on", EarsConfig(sure_mark_p=SURE_MARK_P), 200), ("default", EarsConfig(), 200),
                                   ("paper", EarsConfig(sure_mark_p=SURE_MARK_P), paper.short_end_silence_ms)):
        hearing = make_hearing(config, 800, source=WavSource(quiet, realtime=False),
                               short_end_silence_ms=short_ms)
        policy = getattr(hearing.endpointer.end_of_turn, "policy", None)
        scored[name] = (policy and policy.sure_mark_p, getattr(hearing.stt, "stt", hearing.stt).score_end_mark)
    assert scored == {"on": (SURE_MARK_P, True), "default": (0.0, False), "paper": (None, False)}


def test_paper_profile_keeps_its_one_second_of_silence() -> None:
    from botson.profile import load_profile

    paper = load_profile("paper")
    endpointer = make_endpointer(EarsConfig(), paper.end_silence_ms, paper.short_end_silence_ms)
    assert endpointer.end_of_turn is None and endpointer.end_silence_ms == 1000
