"""Body faults, end to end: the robot on a fake board (a pty speaking protocol v1) that misbehaves.

Whatever the board does, the person hears every reply; the record says what
the body did; the body comes back by itself when the board does.
"""

from __future__ import annotations

import asyncio
import fcntl
import os
from collections.abc import AsyncIterator, Callable
from pathlib import Path

import pytest
from body.fake_board import FakeBoard

from botson.reliability.rig import Rig, start_rig

WAIT_S = 30.0


@pytest.fixture
def board() -> AsyncIterator[FakeBoard]:
    fake = FakeBoard(time_scale=2.0)
    yield fake
    fake.close()


async def robot_on(board: FakeBoard, tmp_path: Path) -> Rig:
    return await start_rig(tmp_path, overrides={"body.uri": f"serial://{board.port}"})


async def until(check: Callable[[], bool]) -> None:
    """Wait (generously) for a condition the robot reaches by itself."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + WAIT_S
    for _ in range(int(WAIT_S / 0.05)):
        if check() or loop.time() > deadline:
            break
        await asyncio.sleep(0.05)
    assert check(), "the robot never got there"


def plays(board: FakeBoard) -> int:
    return sum(line.startswith("PLAY") for line in board.received())


def gestured(rig: Rig, turn: int) -> bool:
    return any(e.kind == "gesture_started" and e.turn == turn for e in rig.events)


async def test_unplugged_mid_gesture_goes_voice_only_and_comes_back_when_plugged_in(
        board: FakeBoard, tmp_path: Path) -> None:
    rig = await robot_on(board, tmp_path)
    try:
        turn = asyncio.create_task(rig.say("Hello, how are you?"))
        await until(lambda: plays(board) == 1)
        board.unplug()
        await turn
        assert rig.heard(1)
        assert any("board lost" in message for message in rig.errors())
        await rig.say("Are you still there?")
        assert rig.heard(2) and not gestured(rig, 2)  # voice-only while unplugged
        board.replug()
        await until(lambda: rig.robot.body.available)
        await rig.say("Can you do a little dance for me?")
        assert rig.heard(3) and gestured(rig, 3) and plays(board) == 2
        assert len(rig.recorder.turns()) == 3
    finally:
        await rig.close()


async def test_a_board_that_resets_by_itself_mid_gesture_plays_the_next_one(board: FakeBoard, tmp_path: Path) -> None:
    rig = await robot_on(board, tmp_path)
    try:
        turn = asyncio.create_task(rig.say("Hello, how are you?"))
        await until(lambda: plays(board) == 1)
        board.reset()
        await turn
        assert rig.heard(1)
        assert any("the board reset during" in message for message in rig.errors(1))
        await rig.say("Can you do a little dance for me?")
        assert gestured(rig, 2) and plays(board) == 2
    finally:
        await rig.close()


@pytest.mark.parametrize("fault", ["garbage", "mute"])
async def test_a_board_that_answers_garbage_or_nothing_leaves_the_voice_alone(
        board: FakeBoard, tmp_path: Path, fault: str) -> None:
    setattr(board, fault, True)
    rig = await robot_on(board, tmp_path)
    try:
        await rig.say("Hello, how are you?")
        await rig.say("Can you do a little dance for me?")
        assert rig.heard(1) and rig.heard(2)
        assert any(message.startswith("body:") for message in rig.errors())
        assert len(rig.recorder.turns()) == 2
    finally:
        await rig.close()


async def test_a_port_taken_by_another_program_is_refused_then_used_once_free(
        board: FakeBoard, tmp_path: Path) -> None:
    other = os.open(board.port, os.O_RDWR | os.O_NOCTTY)  # a serial monitor holding the port
    fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
    rig = await robot_on(board, tmp_path)
    try:
        await rig.say("Hello, how are you?")
        assert rig.heard(1) and plays(board) == 0
        assert any("in use by another program" in message for message in rig.errors())
        os.close(other)
        await until(lambda: rig.robot.body.available)
        await rig.say("Can you do a little dance for me?")
        assert gestured(rig, 2) and plays(board) == 1
    finally:
        await rig.close()
