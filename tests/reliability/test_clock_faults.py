"""The machine's clock jumping during a conversation (NTP stepping a Pi that has no real-time clock).

The wall clock is the fake JumpingClock given to the record (the only part of
Botson that reads the wall clock); every timing is on the monotonic clock.
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from pathlib import Path

from botson.record.sqlite import Recorder
from botson.reliability.faults import JumpingClock
from botson.reliability.rig import start_rig
from botson.study.analysis import _minutes

HOUR_S = 3600.0
SANE_MS = 60_000
"""No timing of a turn on this machine comes near a minute; a wall-clock jump would make one an hour."""


def _at(stamp: str) -> datetime:
    return datetime.fromisoformat(stamp)


async def test_a_clock_jumping_forward_and_back_leaves_the_record_ordered_and_its_timings_sane(
        tmp_path: Path) -> None:
    clock = JumpingClock()
    rig = await start_rig(tmp_path, wall_clock=clock)
    try:
        await rig.say("Hello, how are you?")
        clock.jump(HOUR_S)  # forward an hour mid-conversation
        await rig.say("What is your name?")
        clock.jump(-2 * HOUR_S)  # then back two
        await rig.say("Tell me a joke.")
        first = rig.robot.conversation_id
        await rig.robot.new_conversation()  # the next conversation starts from the clock as it is now
        await rig.say("Hello again.")
        assert all(rig.heard(turn) for turn in (1, 2, 3))
    finally:
        await rig.close()
    record = Recorder(rig.recorder.path)  # read back as an analysis would
    conversations = record.conversations()
    assert [c["id"] for c in conversations][0] == first  # in the order they happened, not by their clock
    one, two = conversations
    assert _at(two["started_at"]) < _at(one["started_at"])  # the second really began on the jumped-back clock
    assert abs(_at(two["started_at"]) - (datetime.now(UTC) - timedelta(hours=1))) < timedelta(minutes=5)
    turns = record.turns(first)
    stamps = [_at(one["started_at"])] + [_at(t["at"]) for t in turns] + [_at(one["ended_at"])]
    assert stamps == sorted(stamps) and stamps[-1] - stamps[0] < timedelta(minutes=5)
    assert 0 < _minutes(one, [t["at"] for t in turns]) < 5
    assert [t["turn"] for t in turns] == [1, 2, 3]
    for turn in record.turns():
        timings = [ms for ms in turn["timings"].values() if isinstance(ms, int | float)]
        assert timings and all(0 <= ms < SANE_MS for ms in timings), turn
    events = record.db.execute("SELECT turn, at_ms FROM events ORDER BY id").fetchall()
    for number in {row[0] for row in events}:
        times = [row[1] for row in events if row[0] == number]
        assert times == sorted(times) and times[-1] - times[0] < SANE_MS
    record.close()
