"""A gesture fitted to a sentence's audio: stretched, looped or cut, never past the speed limit, ending at rest."""

from __future__ import annotations

import pytest

from botson.body.fit import STRETCH_RANGE, fit_frames, gesture_frames
from botson.body.gesture import Keyframe, duration_ms
from botson.body.joints import REST_ANGLES
from botson.body.library import bundled
from botson.body.table import fastest_ms


def _moves(frames: list[Keyframe]) -> list[tuple[int, ...]]:
    """The poses a play goes through, in order (its shape, without the timing)."""
    return [frame.angles for frame in frames if frame.ms > 0]


def _within_speed(frames: list[Keyframe]) -> bool:
    pose = REST_ANGLES
    for frame in frames:
        if frame.ms < fastest_ms(pose, frame.angles):
            return False
        pose = frame.angles
    return True


@pytest.mark.parametrize("name", ["nod", "greeting", "dance", "think", "celebrate"])
def test_every_fit_keeps_the_speed_limit_and_ends_at_rest(name: str) -> None:
    frames = bundled()[name].keyframes(7)
    for factor in (0.1, 0.4, 0.8, 1.0, 1.3, 2.5, 4.0):
        fitted = fit_frames(frames, duration_ms(frames) * factor)
        assert _within_speed(fitted) and fitted[-1].angles == REST_ANGLES, (name, factor)


def test_a_gesture_a_little_short_is_stretched_whole_to_the_exact_length() -> None:
    frames = bundled()["greeting"].keyframes(3)
    target_ms = duration_ms(frames) * 1.4
    fitted = fit_frames(frames, target_ms)
    assert duration_ms(fitted) == round(target_ms)
    assert _moves(fitted) == _moves(frames)  # same shape, slower


def test_a_much_longer_sentence_loops_the_gesture_and_fills_it() -> None:
    frames = bundled()["nod"].keyframes(3)
    target_ms = duration_ms(frames) * 3.2
    fitted = fit_frames(frames, target_ms)
    assert duration_ms(fitted) == round(target_ms)
    assert _moves(fitted) == _moves(frames) * 3


def test_a_much_shorter_sentence_cuts_the_gesture_back_to_rest_on_time() -> None:
    frames = bundled()["dance"].keyframes(3)
    target_ms = duration_ms(frames) * STRETCH_RANGE[0] * 0.5
    fitted = fit_frames(frames, target_ms)
    assert duration_ms(fitted) == round(target_ms) and fitted[-1].angles == REST_ANGLES
    assert _moves(fitted)[:-1] == _moves(frames)[: len(_moves(fitted)) - 1]  # its start, as it is


def test_no_target_leaves_the_frames_as_they_are() -> None:
    frames = bundled()["wave"].keyframes(1)
    assert fit_frames(frames, 0) == frames


def test_the_frames_are_the_model_s_gesture_or_else_the_sentiment_s() -> None:
    composed = '[{"ms": 400, "right_arm": 150}, {"ms": 400, "right_arm": 90}]'
    name, frames = gesture_frames(composed, "happy", bundled(), seed=1)
    assert name == "composed" and max(f.angles[5] for f in frames) == 150
    assert gesture_frames("wave", "happy", bundled(), seed=1) == ("wave", bundled()["wave"].keyframes(1))
    assert gesture_frames("I think it waves", "happy", bundled(), seed=1) == ("happy", bundled()["happy"].keyframes(1))
    assert gesture_frames("", "", bundled(), seed=1) == ("", [])
