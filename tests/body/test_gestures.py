"""The gesture library: every file validates, starts and ends at rest, is seeded, and stays in bounds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from botson.body.base import JOINTS
from botson.body.gesture import BUILT_IN, GestureError, duration_ms
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S, REST_ANGLES, out_of_limits
from botson.body.library import bundled, load_gesture, resolve

ARM = {"left_arm": JOINTS.index("left_arm"), "right_arm": JOINTS.index("right_arm")}


def test_the_five_gestures_are_bundled_with_their_letters() -> None:
    library = bundled()
    assert set(BUILT_IN) <= set(library)
    for index, name in enumerate(BUILT_IN):
        assert library[name].letter == "abcde"[index]
        assert resolve("abcde"[index]).name == name


@pytest.mark.parametrize("name", BUILT_IN)
def test_each_play_starts_and_ends_at_rest(name: str) -> None:
    for seed in range(30):
        frames = bundled()[name].keyframes(seed)
        assert frames[0].angles == REST_ANGLES and frames[0].ms == 0
        assert frames[-1].angles == REST_ANGLES


@pytest.mark.parametrize("name", BUILT_IN)
def test_same_seed_same_frames_and_different_seeds_differ(name: str) -> None:
    gesture = bundled()[name]
    assert gesture.keyframes(1234) == gesture.keyframes(1234)
    plays = {tuple(gesture.keyframes(seed)) for seed in range(10)}
    assert len(plays) >= 8


@pytest.mark.parametrize("name", BUILT_IN)
def test_draws_stay_within_the_file_bounds(name: str) -> None:
    gesture = bundled()[name]
    for seed in range(50):
        choice = gesture.choose(seed)
        low, high = gesture.bounds.amplitude
        assert low <= choice.amplitude <= high
        low, high = gesture.bounds.timing
        assert low <= choice.timing <= high
        for move, cycles in zip(gesture.moves, choice.cycles, strict=True):
            assert move.cycles[0] <= cycles <= move.cycles[1]


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(BUILT_IN), seed=st.integers(0, 65535))
def test_no_seed_breaks_a_limit_or_the_speed_limit(name: str, seed: int) -> None:
    frames = bundled()[name].keyframes(seed)
    for before, frame in zip(frames, frames[1:], strict=False):
        assert out_of_limits(frame.angles) is None
        largest_deg = max(abs(a - b) for a, b in zip(before.angles, frame.angles, strict=True))
        assert largest_deg <= MAX_SPEED_DEG_S * frame.ms / 1000 + 1e-9


def test_greeting_is_a_wave_with_either_arm() -> None:
    raised_arms = set()
    for seed in range(20):
        frames = bundled()["greeting"].keyframes(seed)
        swing = {arm: max(abs(f.angles[i] - 90) for f in frames) for arm, i in ARM.items()}
        arm = max(swing, key=lambda a: swing[a])
        raised_arms.add(arm)
        assert swing[arm] >= 45, "the waving arm goes well up"
        track = [f.angles[ARM[arm]] for f in frames]
        turns = sum(1 for a, b, c in zip(track, track[1:], track[2:], strict=False) if (b - a) * (c - b) < 0)
        assert turns >= 5, "the raised arm swings back and forth"
    assert raised_arms == {"left_arm", "right_arm"}


def test_gestures_last_a_few_seconds() -> None:
    for name in BUILT_IN:
        seconds = [duration_ms(bundled()[name].keyframes(seed)) / 1000 for seed in range(20)]
        assert min(seconds) >= 1.0 and max(seconds) <= 10.0


def _write(tmp_path: Path, table: object, name: str = "bad.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(table), encoding="utf-8")
    return path


def test_a_file_past_a_joint_limit_is_refused_naming_file_and_joint(tmp_path: Path) -> None:
    path = _write(tmp_path, {"moves": [{"to": {"neck": 170}, "ms": 500}, {"to": "rest", "ms": 500}]})
    with pytest.raises(GestureError) as caught:
        load_gesture(path)
    message = str(caught.value)
    assert "bad.json" in message and "neck" in message and "45..135" in message and "\n" not in message


def test_a_file_past_a_limit_only_at_the_largest_amplitude_is_refused(tmp_path: Path) -> None:
    low, high = LIMITS_DEG["left_foot"]
    table = {"randomize": {"amplitude": [1.0, 1.5]}, "moves": [{"to": {"left_foot": high}, "ms": 300}, {"to": "rest", "ms": 300}]}
    with pytest.raises(GestureError, match="left_foot"):
        load_gesture(_write(tmp_path, table))


@pytest.mark.parametrize(
    ("table", "words"),
    [
        ({"moves": [{"to": {"left_hand": 100}, "ms": 300}]}, "unknown joint 'left_hand'"),
        ({"moves": [{"to": {"neck": 100}, "ms": 300}]}, "return to rest"),
        ({"moves": []}, "non-empty 'moves'"),
        ({"moves": [{"spin": 1}]}, "needs 'to' or 'oscillate'"),
        ({"moves": [{"oscillate": {"neck": {"amplitude": 10}}, "period_ms": 0}]}, "period_ms"),
    ],
)
def test_malformed_files_name_the_problem(tmp_path: Path, table: object, words: str) -> None:
    with pytest.raises(GestureError, match=words):
        load_gesture(_write(tmp_path, table))


def test_not_json_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("{moves: ", encoding="utf-8")
    with pytest.raises(GestureError, match="broken.json: not valid JSON"):
        load_gesture(path)


def test_unknown_gesture_lists_the_known_ones() -> None:
    with pytest.raises(GestureError, match="known gestures are bow, celebrate, dance, greeting"):
        resolve("moonwalk")
