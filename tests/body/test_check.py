"""`botson gesture check` and the checks behind it: every wrong gesture is slowed, clamped or refused in one line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from botson.body.check import MAX_COMPOSED_FRAMES, check_composed, check_gesture_value
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S, REST_ANGLES
from botson.body.library import GESTURE_DIR
from botson.cli.main import main

BAD = {
    "nan": ('[{"ms": NaN, "neck": 100}]', "keyframe 0.ms: expected a number"),
    "infinite": ('[{"ms": 100, "neck": Infinity}]', "keyframe 0.neck: expected a number"),
    "huge": ('[{"ms": 100, "neck": 1e308}]', "keyframe 0.neck: 1.000e+308 is outside 30..150"),
    "day": ('[{"ms": 86400000, "neck": 100}]', "keyframe 0.ms: 8.64e+07 is outside 0..10000"),
    "joint": ('[{"ms": 100, "tail": 100}]', "unknown joint 'tail'"),
    "name": ('"moonwalk"', "unknown gesture 'moonwalk': known gestures are bow"),
    "prose": ("Sure! I would wave my arm happily.", "not valid JSON"),
    "malformed": ('[{"ms": 100, "neck": 100}', "not valid JSON"),
    "frame": ('[{"ms": 100}, "wave it"]', "keyframe 1: expected"),
    "empty": ("[]", "not a gesture"),
    "far": ('[{"ms": 100, "left_foot": 10}]', "keyframe 0.left_foot: 10 is outside 45..135"),
    "long": (json.dumps([{"ms": 9000, "neck": 90 + (-1) ** i * 20} for i in range(4)]), "lasts"),
    "many": (json.dumps([{"ms": 10, "neck": 100}] * 40), "40 keyframes; a composed gesture has at most 32"),
    "cycles": ('{"moves": [{"oscillate": {"neck": {"amplitude": 5}}, "period_ms": 100, "cycles": [1, 1000]}, '
               '{"to": "rest", "ms": 100}]}', "at most 255 cycles"),
    "library_nan": ('{"moves": [{"to": {"neck": NaN}, "ms": 100}, {"to": "rest", "ms": 100}]}', "not a usable number"),
    "library_joint": ('{"moves": [{"to": {"wing": 100}, "ms": 100}, {"to": "rest", "ms": 100}]}', "unknown joint 'wing'"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_wrong_gesture_file_gets_one_line_naming_the_problem(case: str, tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    text, expected = BAD[case]
    path = tmp_path / f"{case}.json"
    path.write_text(text)
    assert main(["gesture", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and expected in err and str(path) in err, err
    assert main(["gesture", "check", str(path), "--json"]) == 1
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["verdict"] == "refused" and expected in verdict["problem"]


def test_a_million_frames_are_refused_before_anything_is_read_into_frames() -> None:
    verdict = check_composed([{"ms": 10, "neck": 100}] * 1_000_000)
    assert verdict.verdict == "refused" and f"at most {MAX_COMPOSED_FRAMES}" in verdict.problem


def test_every_library_file_checks_playable(capsys: pytest.CaptureFixture[str]) -> None:
    for path in sorted(GESTURE_DIR.glob("*.json")):
        assert main(["gesture", "check", str(path), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["verdict"] in ("accepted", "slowed")


def assert_inside_limits_and_speed(frames: list) -> None:
    """Every frame inside the joint limits and no faster than the speed limit, ending at rest."""
    assert frames[-1].angles == REST_ANGLES
    for before, after in zip(frames, frames[1:], strict=False):
        for joint, (low, high) in zip(LIMITS_DEG, LIMITS_DEG.values(), strict=True):
            assert low <= dict(zip(LIMITS_DEG, after.angles, strict=True))[joint] <= high
        moved = max(abs(a - b) for a, b in zip(before.angles, after.angles, strict=True))
        assert moved <= MAX_SPEED_DEG_S * after.ms / 1000 + 1e-9


def test_too_fast_is_slowed_and_a_little_past_a_limit_is_clamped_keeping_the_shape() -> None:
    verdict = check_gesture_value([{"ms": 50, "right_arm": 170, "neck": 140}, {"ms": 0, "right_arm": 100}])
    assert verdict.verdict == "clamped" and verdict.playable
    assert [f.angles[5:] for f in verdict.frames] == [(90, 90), (170, 135), (100, 135), (90, 90)]
    assert_inside_limits_and_speed(verdict.frames)
    slow = check_gesture_value([{"ms": 40, "to": {"left_arm": 20}}])
    assert slow.verdict == "slowed" and math.isclose(slow.frames[1].ms, 260, abs_tol=1)
    assert_inside_limits_and_speed(slow.frames)


def test_a_library_name_is_a_gesture_too(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert check_gesture_value("Shake head").name == "shake_head"
    path = tmp_path / "mine.json"
    path.write_text('{"name": "mine", "keyframes": [{"ms": 300, "neck": 120}, {"ms": 300, "neck": 60}]}')
    assert main(["gesture", "check", str(path)]) == 0
    assert capsys.readouterr().out.startswith("mine: accepted, 4 frames, 1000 ms")


def test_play_streams_a_composed_file_on_a_body_after_checking_it(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "fast.json"
    path.write_text('[{"ms": 50, "right_arm": 170}, {"ms": 100, "right_arm": 120}]')
    assert main(["gesture", "play", str(path), "--body", "sim://", "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["verdict"] == "slowed" and row["finished"] and row["body"] == "sim"
