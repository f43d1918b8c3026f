"""The gesture library beyond the paper's five: files, meanings, seeded plays, and every body plays them."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from botson.body.gesture import BUILT_IN
from botson.body.joints import REST_ANGLES, out_of_limits
from botson.body.library import bundled, resolve
from botson.body.serial_body import SerialBody
from botson.body.sim import SimBody
from botson.events import EventBus, GestureDone
from botson.firmware.gestures_h import built_in_gestures

from .fake_board import FakeBoard

NEW = ("nod", "shake_head", "wave", "shrug", "think", "look_left", "look_right", "bow", "celebrate", "point")


def test_the_library_has_the_issues_gestures_each_with_a_one_line_meaning() -> None:
    library = bundled()
    assert set(NEW) <= set(library)
    for gesture in library.values():
        assert gesture.about and "\n" not in gesture.about and len(gesture.about) < 160, gesture.name


def test_the_papers_five_keep_their_letters_and_no_new_gesture_takes_one() -> None:
    assert [resolve(letter).name for letter in "abcde"] == list(BUILT_IN)
    assert {g.letter for g in bundled().values() if g.letter} == set("abcde")


@pytest.mark.parametrize("name", sorted(bundled()))
def test_each_gesture_is_seeded_inside_the_limits_and_ends_at_rest(name: str) -> None:
    gesture = bundled()[name]
    assert gesture.keyframes(7) == gesture.keyframes(7)
    assert len({tuple(gesture.keyframes(seed)) for seed in range(12)}) > 1
    for seed in range(12):
        frames = gesture.keyframes(seed)
        assert frames[-1].angles == REST_ANGLES
        assert all(out_of_limits(frame.angles) is None for frame in frames)


def test_the_firmware_carries_the_whole_library_the_five_first() -> None:
    names = [g.name for g in built_in_gestures()]
    assert names[:5] == list(BUILT_IN) and sorted(names) == sorted(bundled())


async def test_the_simulated_body_plays_a_library_gesture() -> None:
    bus = EventBus()
    done: list[GestureDone] = []
    bus.listen(lambda e: done.append(e) if isinstance(e, GestureDone) else None)
    body = SimBody(bus, seed=3, time_scale=0.05)
    assert await body.play("shake_head")
    assert await body.wait_idle(10)
    necks = [pose["neck"] for pose in body.poses()]
    assert min(necks) < 75 and max(necks) > 105 and [d.gesture for d in done] == ["shake_head"]


@pytest.fixture
def board() -> Iterator[FakeBoard]:
    """A fake board that knows only the paper's five (a firmware flashed before the library grew)."""
    fake = FakeBoard(time_scale=0.5)
    yield fake
    fake.close()


async def test_an_older_board_that_lacks_a_gesture_gets_it_streamed(board: FakeBoard) -> None:
    body = SerialBody(EventBus(), board.port, banner_timeout_s=3)
    await body.start()
    assert await body.play("nod", seed=4)
    assert await body.wait_idle(15)
    assert await body.play("nod", seed=5)
    assert await body.wait_idle(15)
    received = board.received()
    assert received.count("PLAY nod 4") == 1 and not any(line.startswith("PLAY nod 5") for line in received)
    assert received.count("KF END") == 2 and "DONE stream" in board.sent()
    await body.close()
