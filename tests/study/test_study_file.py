"""The study file: the paper's design loads; each kind of error is refused naming its line."""

from __future__ import annotations

import pytest

from botson.cli.main import main
from botson.study.load import load_study
from botson.study.model import ParticipantError, StudyError
from botson.study.orders import balance_problem, williams_square

from .conftest import PAPER_STUDY


def line_of(text: str, needle: str, nth: int = 1) -> int:
    """1-based line number of the nth line containing needle."""
    hits = [n for n, line in enumerate(text.splitlines(), start=1) if needle in line]
    return hits[nth - 1]


def test_paper_study_has_the_papers_design() -> None:
    study = load_study(PAPER_STUDY)
    assert study.condition_names == ["botson", "voice-only"]
    assert study.condition("voice-only").embodied is False
    assert study.condition("botson").gesture_mode == "sentiment"
    assert study.task.time_limit_s == 300
    orders = [study.order_for(f"P{n:02d}") for n in range(1, 7)]
    assert orders.count(("botson", "voice-only")) == 3
    assert orders.count(("voice-only", "botson")) == 3
    trust = study.item("trust_preference")
    assert (trust.low, trust.high, trust.points) == ("voice-only", "botson", 5)


def test_unknown_condition_names_its_line(paper_text: str, write_study) -> None:
    text = paper_text.replace('condition = "voice-only"', 'condition = "voice_only"', 1)
    with pytest.raises(StudyError) as caught:
        load_study(write_study(text))
    line = line_of(text, 'condition = "voice_only"')
    assert str(caught.value) == (f"paper-pilot.toml:{line}: condition 'voice_only' is not defined; "
                                 "defined: botson, voice-only")


def test_likert_item_without_anchors_is_refused(paper_text: str, write_study) -> None:
    text = paper_text.replace('anchors = ["Not at all", "Very much"]\n', "", 1)
    with pytest.raises(StudyError) as caught:
        load_study(write_study(text))
    item_line = line_of(text, "[[survey.items]]", nth=4)
    assert str(caught.value).startswith(f"paper-pilot.toml:{item_line}: likert item 'gestures_engagement' needs anchors")


def test_unbalanced_orders_are_refused(paper_text: str, write_study) -> None:
    text = paper_text.replace('["voice-only", "botson"]]', '["botson", "voice-only"]]', 1)
    with pytest.raises(StudyError, match=r"paper-pilot.toml:\d+: orders are not balanced: position 1 has botson 2x"):
        load_study(write_study(text))


def test_uneven_participant_count_is_refused(paper_text: str, write_study) -> None:
    text = paper_text.replace("participants = 6", "participants = 5")
    line = line_of(text, "participants = 5")
    with pytest.raises(StudyError, match=rf"^paper-pilot.toml:{line}: 5 participants can't be split evenly"):
        load_study(write_study(text))


def test_order_naming_an_unknown_condition_is_refused(paper_text: str, write_study) -> None:
    text = paper_text.replace('["voice-only", "botson"]]', '["voice", "botson"]]', 1)
    with pytest.raises(StudyError, match="condition 'voice' is not defined; defined: botson, voice-only"):
        load_study(write_study(text))


@pytest.mark.parametrize(("old", "new", "message"), [
    ("time_limit_s = 300", "time_limit = 300", "unknown key 'time_limit' in [task]"),
    ('gesture_mode = "off"', 'gesture_mode = "still"', "gesture_mode 'still' is not allowed"),
    ('profile = "paper"', 'profile = "nobody"', "profile = 'nobody': allowed values are"),
    ('low = "voice-only"\n', "", "preference item 'trust_preference' needs low and high"),
    ('model = "embedded"', 'model = "gpt-4o"', "model = 'gpt-4o': allowed values are embedded, auto, gguf:PATH, openai:MODEL"),
    ('id = "helpful_botson"', 'id = "helpful_voice"', "survey item 'helpful_voice' is defined twice"),
    ('body = "sim://"', 'body = "bogus://"', "body = 'bogus://': allowed values are sim://, none://"),
    ('body = "sim://"', 'body = "serial://"', "body = 'serial://': name a port"),
    ('body = "sim://"', 'body = "serial:///dev/ttyACM0?baud=fast"', "baud must be a number"),
])
def test_other_errors_name_the_key(paper_text: str, write_study, old: str, new: str, message: str) -> None:
    assert old in paper_text
    with pytest.raises(StudyError) as caught:
        load_study(write_study(paper_text.replace(old, new, 1)))
    assert message in str(caught.value)
    assert str(caught.value).split(":")[1].isdigit()


def test_latin_square_for_four_conditions_is_balanced() -> None:
    names = ["botson", "voice-only", "gestures-off", "random-gestures"]
    square = williams_square(names)
    assert len(square) == 4
    assert balance_problem(square, names) == ""
    follows = {(row[i], row[i + 1]) for row in square for i in range(3)}
    assert len(follows) == 12


def test_latin_square_study_with_odd_conditions(paper_text: str, write_study) -> None:
    extra = ('\n[[conditions]]\nname = "random-gestures"\nprofile = "paper"\nbody = "sim://"\n'
             'gesture_mode = "random"\n')
    text = paper_text.replace("[counterbalancing]", extra + "\n[counterbalancing]")
    text = text.replace('method = "balanced"', 'method = "latin-square"').replace("participants = 6", "participants = 12")
    text = text.replace('orders = [["botson", "voice-only"], ["voice-only", "botson"]]\n', "")
    study = load_study(write_study(text))
    assert len(study.counterbalancing.orders) == 6
    assert study.order_for("P07") == study.counterbalancing.orders[0]


@pytest.mark.parametrize("bad", ["Jane Doe", "jane", "P", "P07; drop"])
def test_names_are_refused_as_participant_ids(bad: str) -> None:
    study = load_study(PAPER_STUDY)
    with pytest.raises(ParticipantError, match="pseudonymous"):
        study.check_participant(bad)


def test_validate_command_prints_the_design(capsys) -> None:
    assert main(["study", "validate", str(PAPER_STUDY)]) == 0
    out = capsys.readouterr().out
    assert "order 1: botson -> voice-only" in out and "order 2: voice-only -> botson" in out


def test_validate_command_error_is_one_line(paper_text: str, write_study, capsys) -> None:
    path = write_study(paper_text.replace('condition = "voice-only"', 'condition = "voice_only"', 1))
    assert main(["study", "validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("botson: error: paper-pilot.toml:") and "\n" not in err
