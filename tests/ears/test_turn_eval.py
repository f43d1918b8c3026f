"""The turn set (built for real) and `botson eval ears --turns` on a slice of it."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from botson.cli.main import main
from botson.ears.end_of_turn import TurnPolicy
from botson.ears.evaluate_turns import Observed, Pause, replay
from botson.ears.prosody import Contour
from botson.ears.testset import Item
from botson.ears.turnset import CONDITIONS, PAUSE_RANGE_MS, build, held_out


@pytest.fixture(scope="module")
def turn_set(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Item]]:
    """Two paused sentences (espeak-ng and piper each), two finished ones, a short answer, a held-out paused
    sentence and finished turn, and v3's first question and comma pause in each part."""
    return build(tmp_path_factory.mktemp("turnset"), limit=2)


def test_paused_items_hold_one_pause_of_the_stated_length(turn_set: tuple[Path, list[Item]]) -> None:
    folder, items = turn_set
    paused = [i for i in items if i.id.startswith("pause")]
    assert len(paused) == 4 and {i.voice.split("-")[0] for i in paused} == {"espeak", "piper"}
    for item in paused:
        (_, first_end), (second_start, _) = item.phrases_ms
        assert PAUSE_RANGE_MS[0] - 150 <= second_start - first_end <= PAUSE_RANGE_MS[1] + 150
    assert all(len(i.phrases_ms) == 1 for i in items if i.id.startswith(("done", "short")))
    assert all(set(i.files) == set(CONDITIONS) and (folder / i.files["snr10"]).is_file() for i in items)
    held = [i for i in items if held_out(i.id)]
    assert {i.id for i in held} == {"held-pause-00-espeak", "held-pause-00-piper", "held-done-00-espeak",
                                    "held-done-00-piper", "held-ask-00-espeak", "held-ask-00-piper",
                                    "held-comma-pause-00-espeak", "held-comma-pause-00-piper"}
    assert {i.voice for i in held} == {"espeak-f", "piper"}  # other espeak voices than the tuning part's
    assert {i.text for i in items if i.id.startswith("short")} == {"No."}
    commas = [i for i in items if i.id.startswith("comma-")]
    assert {i.text for i in commas} == {"Hi robot, I have a question."} and all(len(i.phrases_ms) == 2 for i in commas)
    assert {i.text for i in items if i.id.startswith("ask")} == {"Are you a robot?"}


def test_replay_splits_at_a_pause_the_policy_does_not_hold() -> None:
    item = Item("x", "espeak", "a b", [(0.0, 500.0), (1300.0, 2000.0)], 4000.0, {})
    mid = Pause(800.0, False, 0.9, "I was thinking.", 50.0, 100.0)
    end = Pause(10**9, True, 0.9, "I was thinking about it.", 50.0, 100.0)
    observed = Observed(item, "clean", [mid, end])
    assert replay(TurnPolicy(), observed).split  # finished-looking words at the pause: ends at 200 ms + whisper
    held = Observed(item, "clean", [Pause(800.0, False, 0.9, "I was thinking about", 50.0, 100.0), end])
    outcome = replay(TurnPolicy(), held)
    assert not outcome.split and outcome.delay_ms == 300.0  # whisper answered 100 ms after the 200 ms mark


def test_replay_holds_finished_words_whose_end_mark_whisper_doubted() -> None:
    item = Item("x", "piper", "a b", [(0.0, 500.0), (1300.0, 2000.0)], 4000.0, {})
    end = Pause(10**9, True, 0.9, "Could you please remind me?", 50.0, 100.0, end_p=0.9)
    observed = Observed(item, "clean", [Pause(800.0, False, 0.9, "Could you please?", 50.0, 100.0, end_p=0.35), end])
    assert replay(TurnPolicy(), observed).split  # the cue is off by default
    outcome = replay(TurnPolicy(end_silence_ms=1200, end_mark_min_p=0.5), observed)
    assert not outcome.split and outcome.delay_ms == 300.0


def test_replay_ends_a_level_toned_turn_whisper_was_sure_of_sooner() -> None:
    item = Item("x", "espeak", "a", [(0.0, 900.0)], 3000.0, {})
    level = Contour(end_st=0.2, slope_st_per_s=0.0, pitched_ms=600.0)
    observed = Observed(item, "clean", [Pause(10**9, True, 0.5, "My sister is a doctor.", 50.0, 100.0, level,
                                              end_p=0.95)])
    assert replay(TurnPolicy(end_silence_ms=1200), observed).delay_ms == 1200.0  # off: the level tone waits
    assert replay(TurnPolicy(end_silence_ms=1200, sure_mark_p=0.9), observed).delay_ms == 300.0  # with the words


def test_the_early_snapshots_finished_words_end_the_turn_before_the_tails_arrive() -> None:
    item = Item("x", "espeak", "a b", [(0.0, 500.0)], 4000.0, {})
    early = Pause(10**9, True, 0.9, "Why is the sky blue?", 50.0, 150.0, Contour(-2.0, -5.0, 800.0, 40.0),
                  early_text="Why is the sky blue?", early_at_ms=40.0, early_stt_ms=110.0)
    assert replay(TurnPolicy(), Observed(item, "clean", [early])).delay_ms == 200.0, "known at 150 ms"
    late = replace(early, early_stt_ms=200.0)
    assert replay(TurnPolicy(), Observed(item, "clean", [late])).delay_ms == 240.0, "known at 240 ms"
    for tail_decides in (replace(early, early_text="Why is the sky"), replace(early, pitch=Contour(-2.0, -5.0, 800.0, 12.0))):
        assert replay(TurnPolicy(), Observed(item, "clean", [tail_decides])).delay_ms == 350.0, \
            "unfinished early words, or speech in noise: the tail's words decide"


def test_eval_ears_turns_reports_policies_and_the_confusion_table(
        turn_set: tuple[Path, list[Item]], capsys: pytest.CaptureFixture[str]) -> None:
    folder, _items = turn_set
    assert main(["eval", "ears", "--turns", "--dir", str(folder), "--conditions", "clean", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    policies = {r["policy"] for r in report["rows"]}
    assert {"silence 800 ms", "words", "model", "model + words (s4)", "words + tone (s5)",
            "words + tone + questions, openers (default)"} <= policies
    rows = {(r["policy"], r["part"]): r for r in report["rows"] if r["condition"] == "clean"}
    silence = rows["silence 800 ms", "tune"]
    assert silence["real"]["paused"] == 6 and silence["real"]["finished"] == 8
    assert silence["real"]["finished_delay_ms"]["median"] == 800.0
    assert rows["silence 800 ms", "held"]["real"]["paused"] == 4 and rows["silence 800 ms", "held"]["real"]["finished"] == 4
    table = report["confusion_model_at_200ms"]
    assert sum(table["end"].values()) >= 14 and sum(table["mid-sentence"].values()) >= 6
    tone, decision = report["confusion_tone"]["all"], report["confusion_decision"]["all"]
    assert sum(tone["end"].values()) == sum(decision["end"].values()) == sum(table["end"].values())
    assert report["prosody_cpu_ms"]["median"] is not None and report["sweep_best"]
    marks = report["end_mark"]  # the end-mark cue replayed: every threshold per part, off among them
    assert marks["pauses_scored"] > 0 and {0.0, 0.5} <= {r["end_mark_min_p"] for r in marks["rows"]}
    assert marks["chosen"] in {row["end_mark_min_p"] for row in marks["tuning_cost"]}
    sure = marks["sure_mark"]  # the other direction: a sure mark (or a middle rung) shortening the level/opener wait
    weighed = {w["rule"] for w in sure["weighed_s"]}
    assert {"off", "level p>=0.8 at 200", "level+opener p>=0.9 at 700", "level rung 1000"} <= weighed
    assert sure["chosen"] in weighed and {r["part"] for r in sure["rows"]} == {"tune", "held"}
