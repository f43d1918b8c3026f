"""A scripted participant: per condition, lines of text or WAV files with pauses, then survey answers.

TOML or JSON, e.g.

    [conditions.botson]
    lines = ["Hi Botson!", { say = "Five letters, a body of water?", pause_s = 2 }, { wav = "clue.wav" }]
    [survey]
    helpful_botson = 3
    helpful_voice = ["7", 5]   # successive tries: 7 is refused and re-asked, 5 is kept

Used to rehearse a protocol with nobody there, and by the tests.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from botson.study.model import Study, StudyError


@dataclass(frozen=True)
class ScriptLine:
    """One thing the participant does: say a text, or play a WAV into the mic, after a pause."""

    text: str = ""
    wav: Path | None = None
    pause_s: float = 0.0
    """Wait before this line (thinking time), seconds; counts against the time limit."""


@dataclass
class ParticipantScript:
    """A whole scripted session."""

    path: Path
    lines: dict[str, list[ScriptLine]] = field(default_factory=dict)
    """Lines by condition name."""
    answers: dict[str, list[str]] = field(default_factory=dict)
    """Survey answers by item id: the tries in order (a refused try is followed by the next)."""
    realtime: bool = False
    """Pace reply audio in real time (a rehearsal that takes as long as the real session)."""

    @property
    def needs_ears(self) -> bool:
        """True if any line is a WAV (speech recognition must load)."""
        return any(line.wav for lines in self.lines.values() for line in lines)


def load_script(path: str | Path, study: Study) -> ParticipantScript:
    """Read a script and check it against the study: known conditions and items, readable WAVs."""
    file = Path(path).expanduser()
    if not file.is_file():
        raise StudyError(f"script {file} not found")
    try:
        raw = json.loads(file.read_text()) if file.suffix == ".json" else tomllib.loads(file.read_text())
    except (ValueError, tomllib.TOMLDecodeError) as exc:
        raise StudyError(f"script {file.name}: not valid {'JSON' if file.suffix == '.json' else 'TOML'} ({exc})") from None
    script = ParticipantScript(path=file, realtime=bool(raw.get("realtime", False)))
    for name, table in dict(raw.get("conditions", {})).items():
        if name not in study.condition_names:
            raise StudyError(f"script {file.name}: condition '{name}' is not defined; defined: "
                             f"{', '.join(study.condition_names)}")
        script.lines[name] = [_line(entry, file) for entry in table.get("lines", [])]
    for item_id, value in dict(raw.get("survey", {})).items():
        if item_id not in [i.id for i in study.items]:
            raise StudyError(f"script {file.name}: survey item '{item_id}' is not in the study")
        script.answers[item_id] = [str(v) for v in value] if isinstance(value, list) else [str(value)]
    return script


def _line(entry: Any, file: Path) -> ScriptLine:
    """One entry: a string, or a table with say/wav and pause_s."""
    if isinstance(entry, str):
        return ScriptLine(text=entry)
    if not isinstance(entry, dict) or not ("say" in entry or "wav" in entry):
        raise StudyError(f"script {file.name}: each line is a text or a table with 'say' or 'wav' (got {entry!r})")
    wav = None
    if "wav" in entry:
        wav = (file.parent / str(entry["wav"])).resolve()
        if not wav.is_file():
            raise StudyError(f"script {file.name}: WAV file {wav} not found")
    return ScriptLine(text=str(entry.get("say", "")), wav=wav, pause_s=float(entry.get("pause_s", 0.0)))
