"""`botson gesture compose`: the model's gesture for a line, checked, counted over a set of lines."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.bench.reference_server import ReferenceServer
from botson.brain.compose import compose, measure
from botson.brain.scripted import ScriptedBackend
from botson.cli.main import main


def scripted(*gestures: str) -> ScriptedBackend:
    """A model that writes these Gesture values (JSON text), one reply each."""
    backend = ScriptedBackend()
    for gesture in gestures:
        backend.say('{"Sentiment": "happy", "Gesture": ' + gesture + ', "Response": "Here I go!"}')
    return backend


async def test_a_composed_gesture_is_checked_and_counted() -> None:
    fine = '[{"ms": 400, "right_arm": 150}, {"ms": 400, "right_arm": 90}]'
    fast = '[{"ms": 10, "left_arm": 10}]'
    past = '[{"ms": 400, "neck": 140}]'
    report = await measure([scripted(fine, fast, past, '"prose, not keyframes"')], ("a", "b", "c", "d"))
    assert report["counts"] == {"accepted": 1, "slowed": 1, "clamped": 1, "refused": 1}
    first = (await compose([scripted(fine)], "Hello")).as_dict()
    assert first["verdict"] == "accepted" and first["keyframes"][1] == [400, 90, 90, 90, 90, 90, 150, 90]


@pytest.fixture
def reference_config(tmp_path: Path) -> Path:
    """A botson.toml pointing the brain at nothing yet (the test fills the URL in)."""
    return tmp_path / "botson.toml"


def test_compose_against_a_model_that_writes_no_gesture_says_so_in_one_line(
        reference_config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with ReferenceServer(ttft_ms=10, tokens_per_s=2000) as server:
        reference_config.write_text(f'[brain]\nmodel = "openai:botson-reference"\nbase_url = "{server.base_url}"\n'
                                    'fallback = []\n')
        code = main(["gesture", "compose", "Hello there!", "--json", "--config", str(reference_config)])
    row = json.loads(capsys.readouterr().out)
    assert code == 1 and row["verdict"] == "refused" and row["problem"] == "the model wrote no Gesture"


def test_compose_needs_a_line_or_measure(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gesture", "compose"]) == 2
    assert "give a line of text, or --measure" in capsys.readouterr().err
