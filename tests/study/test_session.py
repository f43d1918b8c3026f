"""A scripted participant runs the whole study on the simulated body; withdrawal deletes it again."""

from __future__ import annotations

import asyncio
import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path

import pytest

from botson.cli.main import main
from botson.study.analysis import analyse
from botson.study.console import Console
from botson.study.data import load_data
from botson.study.load import load_study
from botson.study.model import ParticipantError, StudyError
from botson.study.script import ScriptLine, load_script
from botson.study.session import Session, Timer, _pause
from botson.study.store import withdraw

from .conftest import PAPER_STUDY, SCRIPT, fast_study_text


@dataclass
class Ran:
    """One scripted session's files and output."""

    study_path: Path
    db: Path
    lines: list[str]


def run_scripted(folder: Path, participant: str, keep_audio: bool) -> Ran:
    """Run the scripted participant through a copy of the paper's study, in-process."""
    study_path = folder / "study.toml"
    study_path.write_text(fast_study_text(PAPER_STUDY.read_text(), keep_audio=keep_audio))
    (folder / "script.toml").write_text(SCRIPT)
    study = load_study(study_path)
    lines: list[str] = []
    db = folder / "data" / "study.sqlite"
    session = Session(study, participant, db, script=load_script(folder / "script.toml", study),
                      console=Console(write=lines.append))
    asyncio.run(session.run())
    return Ran(study_path, db, lines)


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> Ran:
    """P08 (voice-only first) with audio kept."""
    return run_scripted(tmp_path_factory.mktemp("session"), "P08", keep_audio=True)


def rows(db: Path, query: str) -> list[tuple]:
    """Rows of a query on the study database."""
    with sqlite3.connect(db) as connection:
        return connection.execute(query).fetchall()


def test_order_comes_from_counterbalancing(ran: Ran) -> None:
    assert "participant P08: condition order voice-only -> botson (order 2 of 2, balanced)" in ran.lines[0]
    conversations = rows(ran.db, "SELECT body, tags FROM conversations ORDER BY started_at")
    tags = [json.loads(t) for _, t in conversations]
    assert [t["condition"] for t in tags] == ["voice-only", "botson"]
    assert {t["participant"] for t in tags} == {"P08"} and {t["study"] for t in tags} == {"paper-pilot"}
    assert [body for body, _ in conversations] == ["none", "sim"]


def test_every_scripted_line_is_a_logged_turn(ran: Ran) -> None:
    turns = rows(ran.db, "SELECT c.tags, t.transcript, t.reply, t.gesture, t.timings FROM turns t "
                 "JOIN conversations c ON c.id = t.conversation_id ORDER BY t.id")
    assert [t[1] for t in turns] == ["Is three down LATE?", "Hi Botson, can you help me with a crossword?", "What is a five letter word for sea?"]
    by_condition: dict[str, list[tuple]] = {json.loads(t[0])["condition"]: [] for t in turns}
    for t in turns:
        by_condition[json.loads(t[0])["condition"]].append(t)
    assert all(t[3] == "" for t in by_condition["voice-only"])  # no body: no gesture
    assert all(t[3] for t in by_condition["botson"])  # the sim body played one each turn
    assert all(t[2] and json.loads(t[4])["turn_done"] > 0 for t in turns)
    assert any(json.loads(t[4]).get("first_audio", 0) > 0 for t in turns)


def test_survey_re_asks_bad_answers_and_stores_each(ran: Ran) -> None:
    answers = dict(rows(ran.db, "SELECT item, value FROM survey_answers WHERE participant = 'P08'"))
    assert answers["helpful_voice"] == "5" and answers["more_fun"] == "botson"
    assert "gestures_meaning" not in answers  # open item left blank
    assert any("'7' is not a valid answer: answer with a whole number from 1 to 5" in line for line in ran.lines)
    assert any("'robot' is not a valid answer" in line for line in ran.lines)


def test_report_reads_the_run(ran: Ran) -> None:
    study = load_study(ran.study_path)
    analysis = analyse(study, load_data(ran.db.parent))
    assert analysis.participants == ["P08"]
    assert analysis.items["helpful_voice"].stats.mean == 5
    assert analysis.choices["more_fun"] == {"botson": 1, "voice-only": 0, "no difference": 0}
    measures = {m.condition: m for m in analysis.measures}
    assert measures["botson"].turns == 2 and measures["botson"].gestures == 2
    assert measures["voice-only"].gestures == 0 and measures["voice-only"].latency_ms.n == 1


def test_same_id_twice_is_refused(ran: Ran) -> None:
    study = load_study(ran.study_path)
    session = Session(study, "P08", ran.db, script=load_script(ran.study_path.parent / "script.toml", study),
                      console=Console(write=lambda _: None))
    with pytest.raises(ParticipantError, match="P08 already has data"):
        asyncio.run(session.run())


def test_withdraw_deletes_rows_and_audio(ran: Ran, capsys) -> None:
    audio = list((ran.db.parent / "audio" / "P08").glob("*.wav"))
    assert len(audio) == 3  # keep_audio = true: one reply WAV per turn
    assert withdraw(ran.db, "paper-pilot", "P99").total_rows == 0  # an ID with no data: nothing goes
    events_before = rows(ran.db, "SELECT COUNT(*) FROM events")[0][0]
    assert main(["study", "withdraw", str(ran.study_path), "--participant", "P08", "--data", str(ran.db.parent)]) == 0
    out = capsys.readouterr().out
    expected_total = 2 + 3 + events_before + 7
    assert f"deleted {expected_total} rows (events {events_before}, turns 3, conversations 2, survey_answers 7, participant_memory 0)" in out
    assert "and 3 audio files" in out
    assert not any(p.exists() for p in audio)
    for table in ("conversations", "turns", "events", "survey_answers"):
        assert rows(ran.db, f"SELECT COUNT(*) FROM {table}")[0][0] == 0


async def test_pause_past_the_time_limit_ends_the_condition() -> None:
    timer = Timer(1.0)
    assert await _pause(ScriptLine(text="late", pause_s=5.0), timer) is False
    assert await _pause(ScriptLine(text="now", pause_s=0.0), timer) is True
    timer.end()
    assert timer.over() and timer.left_text() == "0:00 left"


def test_script_naming_an_unknown_condition_is_refused(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text('[conditions.voice_only]\nlines = ["hi"]\n')
    with pytest.raises(StudyError, match="condition 'voice_only' is not defined; defined: botson, voice-only"):
        load_script(tmp_path / "bad.toml", load_study(PAPER_STUDY))


def test_run_refuses_a_name_as_participant(capsys) -> None:
    assert main(["study", "run", str(PAPER_STUDY), "--participant", "Jane Doe", "--text"]) == 2
    assert "is not a pseudonymous ID" in capsys.readouterr().err


class TypedConsole(Console):
    """A terminal whose typed lines come from a list (the experimenter's and participant's keys)."""

    def __init__(self, typed: list[str]) -> None:
        super().__init__(write=lambda _: None)
        self.typed = typed

    async def read_line(self, prompt: str = "", timeout_s: float | None = None) -> str | None:
        """The next listed line, or None (end of input)."""
        if not self.typed:
            self.at_eof = True
            return None
        return self.typed.pop(0)


async def test_typed_input_skips_blank_lines_and_ends_on_the_end_word() -> None:
    study = load_study(PAPER_STUDY)
    session = Session(study, "P01", Path("unused.sqlite"), typed=True,
                      console=TypedConsole(["hello", "", "  is it ocean? ", "/end", "never read"]))
    timer = Timer(60.0)
    said = [text async for text, _ in session._inputs(study.condition("botson"), timer)]
    assert said == ["hello", "is it ocean?"]
    assert session.console.typed == ["never read"]  # type: ignore[attr-defined]


async def test_typed_input_stops_when_time_is_up() -> None:
    study = load_study(PAPER_STUDY)
    session = Session(study, "P01", Path("unused.sqlite"), typed=True, console=TypedConsole(["hello"]))
    timer = Timer(60.0)
    timer.end()
    assert [text async for text, _ in session._inputs(study.condition("botson"), timer)] == []


async def test_voice_mode_listens_after_a_press_and_again_after_silence() -> None:
    study = load_study(PAPER_STUDY)
    console = TypedConsole(["", "/end"])
    session = Session(study, "P01", Path("unused.sqlite"), console=console)
    inputs = session._inputs(study.condition("botson"), Timer(60.0))
    assert await inputs.__anext__() == ("", None)  # Enter pressed: listen on the mic
    session._press_needed = True  # nobody spoke: the next listen waits for a press again
    with pytest.raises(StopAsyncIteration):
        await inputs.__anext__()  # the experimenter typed /end instead


def test_run_without_a_speaker_names_the_study_option(tmp_path: Path, capsys) -> None:
    from botson.devices import find_audio_device

    if find_audio_device("default", "output") is not None:
        pytest.skip("this machine has a speaker")
    argv = ["study", "run", str(PAPER_STUDY), "--participant", "P97", "--text", "--data", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "pass --speaker none to record the voices instead" in err and "--out" not in err
