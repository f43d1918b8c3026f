"""What a study file declares: conditions, task, counterbalancing and survey, as frozen dataclasses."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from botson.errors import ConfigError

GESTURE_MODES = ("sentiment", "off", "random")
"""sentiment: the paper's gesture per sentiment; off: body present, still; random: a control for gesture meaning."""
METHODS = ("balanced", "latin-square", "fixed")
"""balanced: every order equally often (3 and 3 in the paper); latin-square: Williams design; fixed: one order."""
ITEM_KINDS = ("likert", "preference", "choice", "open")


class StudyError(ConfigError):
    """A study file is wrong; the message names the file and line."""


class ParticipantError(StudyError):
    """A participant ID is not a pseudonym of the study's pattern."""


@dataclass(frozen=True)
class Condition:
    """One arm of the study: which agent the participant talks to."""

    name: str
    label: str = ""
    profile: str = "paper"
    model: str = ""
    """Brain model ('' keeps botson.toml's)."""
    voice: str = ""
    """TTS engine: piper, espeak, openai ('' takes the profile's)."""
    body: str = "sim://"
    """Body URI; none:// is the voice-only agent."""
    gesture_mode: str = "sentiment"
    trigger: str = ""
    """'button': each turn starts with a press (the paper's); 'hands-free': always listening; '' keeps botson.toml's."""
    duplex: str = ""
    """'half': no interrupting the agent; 'full': the participant can talk over it (barge-in); '' keeps botson.toml's."""
    head_tracking: bool = False
    """The neck follows the participant's face (eyes.track; the camera is botson.toml's eyes.camera)."""
    face: str = ""
    """The robot's face: 'none', 'web', 'oled' or 'screen' (face.kind); '' keeps botson.toml's."""

    def config_overrides(self) -> dict[str, Any]:
        """Dotted botson.toml overrides that make this condition's agent."""
        overrides: dict[str, Any] = {"profile": self.profile, "body.uri": self.body, "eyes.track": self.head_tracking}
        if self.model:
            overrides["brain.model"] = self.model
        if self.voice:
            overrides["voice.tts"] = self.voice
        if self.trigger:
            overrides["trigger.kind"] = "hands-free" if self.trigger == "hands-free" else "keyboard"
        if self.duplex:
            overrides["ears.duplex"] = self.duplex
        if self.face:
            overrides["face.kind"] = self.face
        return overrides

    @property
    def hands_free(self) -> bool:
        """True when the participant never presses to talk."""
        return self.trigger == "hands-free"

    @property
    def embodied(self) -> bool:
        """True when the agent has a body that can gesture."""
        return not self.body.startswith("none:")


@dataclass(frozen=True)
class Task:
    """What participants do with each agent, and for how long."""

    name: str = "task"
    description: str = ""
    time_limit_s: float = 300.0


@dataclass(frozen=True)
class Counterbalancing:
    """The condition orders, assigned to participants in turn (P01 gets the first)."""

    method: str
    orders: tuple[tuple[str, ...], ...]
    participants: int = 0
    """Planned number of participants (0: not planned); balance is checked against it."""


@dataclass(frozen=True)
class SurveyItem:
    """One survey question: a 1..points Likert item, a preference between two agents, a choice or open text."""

    id: str
    kind: str
    text: str
    anchors: tuple[str, ...] = ()
    """Labels of the lowest and highest point, or one label per point."""
    points: int = 5
    condition: str = ""
    """The condition this item rates, if any."""
    pair: str = ""
    """Items sharing a pair name are compared within participants (Wilcoxon signed-rank)."""
    low: str = ""
    """Preference items: the condition that 1 means."""
    high: str = ""
    """Preference items: the condition that the top point means."""
    options: tuple[str, ...] = ()
    figure: str = ""
    """Caption of this item's bar chart in the report ('' for none)."""

    @property
    def scaled(self) -> bool:
        """True for items answered on the 1..points scale."""
        return self.kind in ("likert", "preference")

    def check_answer(self, raw: str) -> str:
        """The answer normalised, or ValueError saying what is allowed."""
        text = raw.strip()
        if self.scaled:
            if not text.isdigit() or not 1 <= int(text) <= self.points:
                raise ValueError(f"answer with a whole number from 1 to {self.points}")
            return str(int(text))
        if self.kind == "choice":
            for n, option in enumerate(self.options, start=1):
                if text.lower() in (option.lower(), str(n)):
                    return option
            raise ValueError(f"answer with one of: {', '.join(self.options)} (or its number)")
        return text


@dataclass(frozen=True)
class Study:
    """A whole study file, validated."""

    name: str
    title: str
    path: Path
    task: Task
    conditions: tuple[Condition, ...]
    counterbalancing: Counterbalancing
    items: tuple[SurveyItem, ...]
    participant_pattern: str = r"P\d+"
    keep_audio: bool = False
    data_dir: str = ""
    keep_frames: bool = False
    """Save the camera frame at the end of each turn (JPEG) beside the data; off: frames stay in memory."""

    def condition(self, name: str) -> Condition:
        """The condition with this name (KeyError if none)."""
        for condition in self.conditions:
            if condition.name == name:
                return condition
        raise KeyError(name)

    @property
    def condition_names(self) -> list[str]:
        """Names in file order."""
        return [c.name for c in self.conditions]

    def item(self, item_id: str) -> SurveyItem:
        """The survey item with this id (KeyError if none)."""
        for item in self.items:
            if item.id == item_id:
                return item
        raise KeyError(item_id)

    def check_participant(self, participant: str) -> str:
        """The ID if it is a pseudonym of this study's pattern, else ParticipantError."""
        if not re.fullmatch(self.participant_pattern, participant):
            raise ParticipantError(
                f"participant {participant!r} is not a pseudonymous ID of the form {self.participant_pattern} "
                "(e.g. P07); never use names"
            )
        return participant

    def participant_index(self, participant: str) -> int:
        """The participant's number from 1 (P07 -> 7), from the digits in the ID."""
        digits = re.findall(r"\d+", self.check_participant(participant))
        if not digits:
            raise ParticipantError(f"participant {participant!r} has no number to pick a condition order by")
        return int(digits[-1])

    def order_for(self, participant: str) -> tuple[str, ...]:
        """This participant's condition order: orders are dealt in turn, P01 gets the first."""
        orders = self.counterbalancing.orders
        return orders[(self.participant_index(participant) - 1) % len(orders)]

    def data_path(self) -> Path:
        """The folder of this study's data: data_dir (relative to the study file), else BOTSON_HOME/studies/NAME."""
        if not self.data_dir:
            from botson.config import data_dir

            return data_dir() / "studies" / self.name
        folder = Path(self.data_dir).expanduser()
        return folder if folder.is_absolute() else self.path.parent / folder
