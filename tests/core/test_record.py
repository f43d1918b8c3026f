"""The SQLite record: a turn is committed the moment it ends."""

import sqlite3

import pytest

from botson.errors import ConfigError
from botson.events import EventBus, GestureStarted, PoseSent, ReplyDone, Transcript, TurnDone
from botson.record.sqlite import Recorder


def _play_turn(bus: EventBus, turn: int, text: str) -> None:
    bus.emit(Transcript(turn=turn, text=text))
    bus.emit(PoseSent(turn=turn, angles_deg={"neck": 90.0}))
    bus.emit(GestureStarted(turn=turn, gesture="greeting", body="sim"))
    bus.emit(ReplyDone(turn=turn, text="Hi!", sentiment="greeting", repaired=["no json"], model="m"))
    bus.emit(TurnDone(turn=turn, timings_ms={"first_audio": 420.0}, audio_path="/x.wav"))


def test_turn_is_committed_when_it_ends(tmp_path):
    path = tmp_path / "log.sqlite"
    recorder = Recorder(path)
    bus = EventBus()
    recorder.attach(bus)
    recorder.start_conversation("c1", "botson", "embedded", "sim", {"participant": "P01"})
    _play_turn(bus, 1, "hello")
    # Read it back through a separate connection, as another process would after a crash.
    other = sqlite3.connect(path)
    row = other.execute("SELECT transcript, reply, sentiment, gesture, repaired FROM turns").fetchone()
    assert row == ("hello", "Hi!", "greeting", "greeting", '["no json"]')
    kinds = [k for (k,) in other.execute("SELECT kind FROM events ORDER BY id")]
    assert kinds == ["transcript", "gesture_started", "reply_done", "turn_done"]  # poses are not logged


def test_turns_and_conversations_read_back(tmp_path):
    recorder = Recorder(tmp_path / "log.sqlite")
    bus = EventBus()
    recorder.attach(bus)
    recorder.start_conversation("c1", "paper", "embedded", "sim", {"participant": "P02", "condition": "botson"})
    _play_turn(bus, 1, "one")
    _play_turn(bus, 2, "two")
    recorder.end_conversation()
    turns = recorder.turns("c1")
    assert [t["transcript"] for t in turns] == ["one", "two"]
    assert turns[0]["timings"] == {"first_audio": 420.0}
    assert recorder.conversations(participant="P02")[0]["ended_at"]
    assert recorder.conversations(participant="P09") == []
    assert recorder.delete_conversations(["c1"]) > 2
    assert recorder.turns() == []


def test_unwritable_log_path_is_a_one_line_config_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="record.path"):
        Recorder(blocker / "sub" / "log.sqlite")
