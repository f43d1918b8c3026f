"""Record faults, end to end: the log refuses writes while the robot talks; nobody hears a difference.

Disk full and a read-only database are made with SQLite's own limits on the
robot's connection (max_page_count gives the SQLITE_FULL a full disk gives;
query_only the SQLITE_READONLY of a read-only file), and a full disk also with
the OS's own refusal (RLIMIT_FSIZE), since tests may not mount a small or
read-only filesystem (root only). The lock is a real second program's connection.
"""

from __future__ import annotations

import resource
import sqlite3
from pathlib import Path

from botson.reliability.rig import Rig, start_rig

LINES = ("Hello, how are you?", "What is your name?", "Tell me a joke.")


def saved_transcripts(path: Path) -> list[str]:
    """The transcripts in the log file, read by a separate connection (as an analysis would)."""
    with sqlite3.connect(path) as connection:
        return [row[0] for row in connection.execute("SELECT transcript FROM turns ORDER BY id")]


def wal_bytes(path: Path) -> int:
    """The size of the log's write-ahead file now."""
    return Path(f"{path}-wal").stat().st_size


async def talk(rig: Rig, lines: tuple[str, ...] = LINES) -> None:
    """Some turns; each must be heard."""
    for line in lines:
        result = await rig.say(line)
        assert rig.heard(result.turn), line


async def test_disk_full_keeps_the_turns_and_writes_them_once_there_is_room(rig: Rig) -> None:
    pages = rig.recorder.db.execute("PRAGMA page_count").fetchone()[0]
    rig.recorder.db.execute(f"PRAGMA max_page_count = {pages}")
    await talk(rig)
    assert len(saved_transcripts(rig.recorder.path)) < len(LINES)  # the file filled up on the way
    assert rig.recorder.unwritten >= 1
    assert any("full" in message for message in rig.errors())  # said on the bus: the page shows it
    rig.recorder.db.execute("PRAGMA max_page_count = 1073741823")  # room again
    await talk(rig, ("One more?",))
    assert saved_transcripts(rig.recorder.path) == [*LINES, "One more?"]
    assert rig.recorder.unwritten == 0


async def test_the_os_refusing_to_grow_the_log_keeps_the_turns_and_writes_them_once_it_may(tmp_path: Path) -> None:
    # A real write refusal from the OS (RLIMIT_FSIZE: no root needed), not SQLite's own page limit: the WAL may
    # not grow, so SQLite's write() fails as it would on a full disk (SQLITE_IOERR_WRITE here, SQLITE_FULL there).
    # The limit is the whole process's and its children's, so the voice is piper (in-process): espeak-ng's
    # PulseAudio library is killed by the limit on its shared-memory file, which a full disk never touches.
    rig = await start_rig(tmp_path, voice="piper")
    try:
        await _os_refuses_then_allows(rig)
    finally:
        await rig.close()


async def _os_refuses_then_allows(rig: Rig) -> None:
    """Turns while the log file may not grow, then one after; every turn heard and, in the end, written in order."""
    await talk(rig, ("Hello, how are you?",))
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (wal_bytes(rig.recorder.path) + 1, hard))
    try:
        await talk(rig)
        assert saved_transcripts(rig.recorder.path) == ["Hello, how are you?"]
        assert rig.recorder.unwritten == len(LINES)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    assert any("disk I/O error" in message for message in rig.errors())  # said on the bus: the page shows it
    await talk(rig, ("One more?",))
    assert saved_transcripts(rig.recorder.path) == ["Hello, how are you?", *LINES, "One more?"]
    assert rig.recorder.unwritten == 0
    with sqlite3.connect(rig.recorder.path) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


async def test_a_read_only_database_keeps_the_turns_and_saves_them_aside_at_the_end(rig: Rig) -> None:
    rig.recorder.db.execute("PRAGMA query_only = ON")
    await talk(rig)
    assert any("readonly" in message for message in rig.errors())
    path = rig.recorder.path
    await rig.close()
    assert saved_transcripts(path) == []
    rescued = list(path.parent.glob(f"{path.name}.unsaved-*.jsonl"))
    assert len(rescued) == 1
    text = rescued[0].read_text()
    assert all(line in text for line in LINES)


async def test_an_analysis_holding_a_write_lock_does_not_stall_the_robot(rig: Rig) -> None:
    analysis = sqlite3.connect(rig.recorder.path, isolation_level=None)
    analysis.execute("BEGIN IMMEDIATE")  # e.g. a notebook that wrote a table and did not commit
    await talk(rig)
    assert any("locked" in message for message in rig.errors())
    analysis.execute("COMMIT")
    analysis.close()
    await talk(rig, ("One more?",))
    assert saved_transcripts(rig.recorder.path) == [*LINES, "One more?"]


async def test_an_analysis_reading_during_the_study_blocks_nothing(rig: Rig) -> None:
    analysis = sqlite3.connect(rig.recorder.path, isolation_level=None)
    analysis.execute("BEGIN")
    assert analysis.execute("SELECT COUNT(*) FROM turns").fetchone()[0] == 0  # a long read transaction
    await talk(rig)
    assert saved_transcripts(rig.recorder.path) == list(LINES)
    assert rig.errors() == []
    analysis.execute("COMMIT")
    analysis.close()


async def test_a_turn_cut_off_by_closing_is_kept_as_interrupted_not_as_finished(rig: Rig) -> None:
    await talk(rig, ("Hello, how are you?",))
    rig.events.clear()
    rig.recorder.on_event(_transcript(2))  # a turn that never ends
    await rig.close()
    with sqlite3.connect(rig.recorder.path) as connection:
        turns = connection.execute("SELECT turn FROM turns").fetchall()
        kinds = [r[0] for r in connection.execute("SELECT kind FROM events WHERE turn = 2")]
    assert turns == [(1,)]
    assert kinds == ["transcript", "turn_interrupted"]


def _transcript(turn: int):
    from botson.events import Transcript

    return Transcript(turn=turn, text="Are you still there?")
