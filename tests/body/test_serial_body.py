"""The serial body against a fake board on a pty: banner, timeouts, BUSY, streaming, unplug and replug."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator

import pytest

from botson.body.serial_body import SerialBody
from botson.events import Event, EventBus, GestureDone, GestureStarted, PoseSent, StageError

from .fake_board import FakeBoard


@pytest.fixture
def board() -> Iterator[FakeBoard]:
    """A fresh fake board; closed after the test."""
    fake = FakeBoard(time_scale=0.5)
    yield fake
    fake.close()


def recorder(bus: EventBus) -> list[Event]:
    """Every event on the bus, in order."""
    events: list[Event] = []
    bus.listen(events.append)
    return events


async def test_connects_after_banner_and_plays_builtin(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, banner_timeout_s=3)
    await body.start()
    assert body.available and body.firmware == "0.0.0-fake"
    assert await body.play("greeting", seed=42)
    assert await body.wait_idle(5)
    assert "PLAY greeting 42" in board.received()
    kinds = [type(e) for e in events]
    assert GestureDone in kinds, [e for e in events if not isinstance(e, PoseSent)] + [board.sent()]
    assert kinds.index(GestureStarted) < kinds.index(GestureDone)
    assert any(isinstance(e, PoseSent) for e in events)
    await body.close()


async def test_busy_while_playing(board: FakeBoard) -> None:
    body = SerialBody(EventBus(), board.port)
    await body.start()
    assert await body.play("dance", seed=1)
    assert not await body.play("happy", seed=2)
    assert await body.wait_idle(5)
    assert await body.play("happy", seed=2)
    assert await body.wait_idle(5)
    await body.close()


async def test_no_banner_and_no_reply_means_voice_only_with_one_error(board: FakeBoard) -> None:
    board.banner, board.mute = False, True
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, banner_timeout_s=0.5, reply_timeout_s=0.3, retry_s=0.2)
    await body.start()
    assert not body.available
    assert not await body.play("happy")
    await asyncio.sleep(1.5)  # several retries fail meanwhile
    lost = [e for e in events if isinstance(e, StageError) and "voice-only" in e.message]
    assert len(lost) == 1 and "banner" in lost[0].message
    await body.close()


async def test_board_that_did_not_reset_answers_version(board: FakeBoard) -> None:
    board.banner = False
    body = SerialBody(EventBus(), board.port, banner_timeout_s=0.4)
    await body.start()
    assert body.available and "VERSION" in board.received()
    await body.close()


async def test_every_exchange_times_out(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, reply_timeout_s=0.3)
    await body.start()
    board.mute = True
    assert not await body.play("sad")
    assert await body.command("STATUS") is None
    assert any(isinstance(e, StageError) and "no reply to 'PLAY sad" in e.message for e in events)
    assert not body.busy
    await body.close()


async def test_streams_host_gestures_respecting_busy(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, stream_builtins=True)
    await body.start()
    assert await body.play("happy", seed=7)
    assert await body.wait_idle(15)
    frames = body.library["happy"].keyframes(7)
    kf_lines = [line for line in board.received() if line.startswith("KF ") and line != "KF END"]
    assert len(set(kf_lines)) <= len(frames) <= len(kf_lines)
    assert board.received()[-1] == "KF END" and "BUSY" in board.sent()
    assert "DONE stream" in board.sent() and "ERR watchdog" not in board.sent()
    assert [type(e) for e in events if isinstance(e, GestureStarted | GestureDone)] == [GestureStarted, GestureDone]
    await body.close()


async def test_rest_cancels_and_reports_done(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port)
    await body.start()
    assert await body.play("dance", seed=3)
    await body.rest()
    assert not body.busy and "REST" in board.received()
    assert any(isinstance(e, GestureDone) and e.gesture == "dance" for e in events)
    await body.close()


async def test_unplug_goes_voice_only_and_replug_comes_back(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, retry_s=0.3, banner_timeout_s=2)
    await body.start()
    assert await body.play("dance", seed=5)
    board.unplug()
    await _until(lambda: not body.available, 3)
    assert await body.wait_idle(1)  # nothing to wait for any more
    assert not await body.play("happy")
    await asyncio.sleep(1.0)  # retries fail while unplugged
    board.replug()
    await _until(lambda: body.available, 8)
    assert await body.play("happy", seed=1) and await body.wait_idle(5)
    lost = [e for e in events if isinstance(e, StageError) and "voice-only" in e.message]
    assert len(lost) == 1 and "lost" in lost[0].message
    assert board.resets >= 1 and body.firmware
    await body.close()


async def _until(condition: object, timeout_s: float) -> None:
    """Poll a condition (a callable) until true, or fail after timeout_s."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while not condition():  # type: ignore[operator]
        assert loop.time() < deadline, "condition not met in time"
        await asyncio.sleep(0.05)


class _Port:
    """What serial.tools.list_ports reports for one port."""

    def __init__(self, device: str, vid: int | None, pid: int | None) -> None:
        self.device, self.vid, self.pid = device, vid, pid


def test_auto_finds_an_arduino_or_ch340_by_usb_id() -> None:
    from botson.body.ports import find_port

    assert find_port([_Port("/dev/ttyS0", None, None), _Port("/dev/ttyUSB0", 0x1A86, 0x7523)]) == "/dev/ttyUSB0"
    assert find_port([_Port("/dev/ttyACM1", 0x2341, 0x0043)]) == "/dev/ttyACM1"
    assert find_port([_Port("/dev/ttyACM0", 0x1234, 0x5678)]) is None


async def test_a_missing_port_is_voice_only_not_a_crash(tmp_path: object) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, "/dev/botson-no-such-port", retry_s=0.2)
    await body.start()
    await asyncio.sleep(0.7)
    assert not body.available and not await body.play("greeting")
    assert len([e for e in events if isinstance(e, StageError)]) == 1
    await body.close()


def test_replies_are_matched_to_their_commands() -> None:
    from botson.body.replies import parse_angles, reply_fits

    assert reply_fits("PLAY happy 3", "OK play happy 3") and reply_fits("c", "OK play sad 9")
    assert reply_fits("KF 50 90 90 90 90 90 90 90", "BUSY") and reply_fits("REST", "ERR garbage")
    assert not reply_fits("REST", "OK kf") and not reply_fits("STATUS", "OK rest")
    assert not reply_fits("KF END", "STATUS state=idle") and reply_fits("KF END", "OK kf end")
    assert parse_angles("STATUS state=gesture angles=90,91,92,93,94,95,96 attached=1") == (90, 91, 92, 93, 94, 95, 96)
    assert parse_angles("OK rest") is None


async def test_a_stalled_stream_trips_the_board_watchdog(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, stream_builtins=True, reply_timeout_s=1.0)
    await body.start()
    board.mute_after_kf = 4
    assert await body.play("sad", seed=2)
    assert await body.wait_idle(5)
    assert "ERR watchdog" in board.sent() and "DONE rest" in board.sent()
    assert any(isinstance(e, StageError) and "watchdog" in e.message for e in events)
    assert [e.gesture for e in events if isinstance(e, GestureDone)] == ["sad"]
    await body.close()


async def test_gestures_host_in_the_uri_streams_the_sim_bodys_gesture_files(board: FakeBoard) -> None:
    from botson.body.factory import make_body

    body = make_body(f"serial://{board.port}?gestures=host", EventBus())
    assert isinstance(body, SerialBody) and body.stream_builtins
    body.banner_timeout_s = 3
    await body.start()
    assert await body.play("greeting", seed=5)
    assert await body.wait_idle(15)
    assert any(line.startswith("KF ") for line in board.received())
    assert not any(line.startswith("PLAY") for line in board.received())
    await body.close()
    assert not make_body(f"serial://{board.port}", EventBus()).stream_builtins  # type: ignore[attr-defined]
