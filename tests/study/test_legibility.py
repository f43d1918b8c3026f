"""The gesture legibility task: seeded trials shown on a body, answers to CSV, accuracy and confusion matrix."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from botson.body.sim import SimBody
from botson.cli.main import main
from botson.errors import ConfigError
from botson.events import EventBus
from botson.study.legibility import load_task, read_answers, report, run_session

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "studies"


def task_file(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "task.toml"
    path.write_text(body)
    return path


def test_each_participant_gets_every_gesture_in_a_seeded_order(tmp_path: Path) -> None:
    task = load_task(task_file(tmp_path, 'gestures = ["nod", "shrug", "point"]\nplays_per_gesture = 2\nseed = 3\n'))
    assert task.trials("P01") == task.trials("P01") != task.trials("P02")
    assert sorted(g for g, _ in task.trials("P01")) == ["nod", "nod", "point", "point", "shrug", "shrug"]
    assert task.labels["nod"] == "Yes" and task.labels["shrug"] == "I don't know"


@pytest.mark.parametrize(("body", "message"), [
    ('gestures = ["nod", "moonwalk"]\n', "gestures = ['moonwalk']: allowed values are bow"),
    ('gestures = ["nod", "shrug"]\n[labels]\nnod = "x"\nshrug = "x"\n', "two gestures have the same label"),
    ('gestures = ["nod"]\nplays_per_gesture = 0\n', "plays_per_gesture = 0: allowed values are 1 or more"),
])
def test_a_wrong_task_file_is_one_line(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_task(task_file(tmp_path, body))


async def test_a_session_plays_each_trial_and_writes_the_answers(tmp_path: Path) -> None:
    task = load_task(task_file(tmp_path, 'gestures = ["nod", "shake_head"]\nplays_per_gesture = 2\n'))
    body = SimBody(EventBus(), time_scale=0.01)
    out = tmp_path / "answers.csv"
    always_yes = lambda choices: "Yes"  # noqa: E731 - a participant who always answers "Yes"
    assert await run_session(task, "P01", body, always_yes, out) == 4
    assert sorted(body.played()) == ["nod", "nod", "shake_head", "shake_head"]
    result = report(read_answers(out), task)
    assert result.accuracy("nod") == 1.0 and result.accuracy("shake_head") == 0.0 and result.overall == 0.5
    assert result.confusion["shake_head"] == {"nod": 2}


def test_the_example_study_reports_accuracy_and_confusion(capsys: pytest.CaptureFixture[str]) -> None:
    answers = EXAMPLE / "legibility-example" / "answers.csv"
    assert main(["study", "legibility-report", str(EXAMPLE / "legibility.toml"), "--answers", str(answers), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["participants"] == 8 and set(result["accuracy"]) >= {"nod", "shrug", "bow"}
    assert sum(sum(row.values()) for row in result["confusion"].values()) == 128
