"""Profiles: a pre-prompt, a voice, timing and a sentiment set, bundled as one TOML file."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from botson.config_check import build
from botson.errors import ConfigError

VOICES = ("piper", "espeak", "openai")
GESTURE_FIELDS = ("", "library", "compose")
"""What a profile's reply schema asks the model about the gesture: nothing (the sentiment's gesture),
a name from the library, or composed keyframes."""
MAX_GLANCE_DEG = 45
"""The neck's own limits are 45 to 135 degrees around its rest at 90."""


@dataclass(frozen=True)
class Sentiment:
    """One sentiment the LLM may pick: its letter, its name and the gesture it plays."""

    letter: str
    name: str
    gesture: str


@dataclass(frozen=True)
class Profile:
    """Everything that makes one persona of Botson."""

    name: str
    preprompt: str
    sentiments: tuple[Sentiment, ...]
    description: str = ""
    word_budget: int = 30
    """Replies are held to about this many words."""
    word_budget_slack: float = 1.2
    """A sentence ending within this factor of the budget is still spoken; 1.0 holds replies to the budget exactly."""
    end_silence_ms: int = 500
    """Silence that ends the person's turn."""
    short_end_silence_ms: int = 0
    """Silence that ends a turn whose eager transcript reads as finished (adaptive end); 0: always end_silence_ms."""
    fallback_sentiment: str = "serious"
    """Used when the model gives no usable sentiment."""
    first_clause_chars: int = 0
    """The reply's first clause goes to the voice once it is this long and ends (at , ; : or a dash),
    before its sentence is complete; 0 waits for the first whole sentence (the paper's way)."""
    thinking_glance_deg: float = 0.0
    """The neck glances this far aside (degrees, + is one way, - the other) while the robot waits through a
    pause or thinks after the turn, and back when it answers; 0: never (the paper's robot)."""
    voice: str = "piper"
    espeak_voice: str = "en-us"
    espeak_rate_wpm: int = 175
    espeak_pitch: int = 50
    gesture_field: str = ""
    """"library": the reply has a Gesture field naming a library gesture; "compose": keyframes; "": none."""
    memory: bool = True
    """False: never remember facts about the person (the paper's profile), whatever brain.memory says."""
    memory_note: bool = True
    """Put the remembered facts in a system note before the latest words; false: memory only answers
    questions about them (the botson profile, by measurement on SmolLM2-135M: see docs/brain.md)."""
    remember_field: str = ""
    """Name of a reply-schema field for facts the model notes (e.g. "Remember"); "" for none."""
    sentiment_cues: bool = False
    """Each reply's grammar offers only the sentiments the person's words support (brain/sentiment_cues.py):
    the small-model profile, by measurement (docs/brain.md)."""

    def sentiment(self, name_or_letter: str) -> Sentiment | None:
        """The sentiment with this name or letter (any case), or None."""
        key = name_or_letter.strip().lower()
        for s in self.sentiments:
            if key in (s.name, s.letter):
                return s
        return None

    @property
    def sentiment_names(self) -> list[str]:
        """Names in table order."""
        return [s.name for s in self.sentiments]

    def gesture_for(self, sentiment_name: str) -> str:
        """The gesture a sentiment plays (the fallback's when unknown)."""
        found = self.sentiment(sentiment_name) or self.sentiment(self.fallback_sentiment)
        return found.gesture if found else sentiment_name


def builtin_profiles() -> list[str]:
    """Names of the profiles shipped in the package."""
    folder = resources.files("botson.profiles")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _profile_text(name_or_path: str) -> tuple[str, str]:
    """The TOML text of a built-in profile or a profile file, and where it came from."""
    if name_or_path in builtin_profiles():
        return resources.files("botson.profiles").joinpath(f"{name_or_path}.toml").read_text(), name_or_path
    path = Path(name_or_path).expanduser()
    if path.suffix == ".toml" and path.is_file():
        return path.read_text(encoding="utf-8"), str(path)
    raise ConfigError(
        f"profile = {name_or_path!r}: allowed values are {', '.join(builtin_profiles())} or a path to a profile .toml"
    )


def load_profile(name_or_path: str) -> Profile:
    """Load and validate a profile by built-in name or file path."""
    text, origin = _profile_text(name_or_path)
    try:
        table: dict[str, Any] = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"profile {origin}: not valid TOML ({exc})") from None
    if not table.get("sentiments") or not table.get("name") or not table.get("preprompt"):
        raise ConfigError(f"profile {origin}: needs a name, a preprompt and at least one [[sentiments]]")
    try:
        profile: Profile = build(Profile, table)
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"profile {origin}: {exc}") from None
    _validate(profile, origin)
    return profile


def _validate(profile: Profile, origin: str) -> None:
    """Refuse a profile whose parts don't fit together."""
    if profile.voice not in VOICES:
        raise ConfigError(f"profile {origin}: voice = {profile.voice!r}: allowed values are {', '.join(VOICES)}")
    if profile.sentiment(profile.fallback_sentiment) is None:
        raise ConfigError(
            f"profile {origin}: fallback_sentiment = {profile.fallback_sentiment!r}: "
            f"allowed values are {', '.join(profile.sentiment_names)}"
        )
    if profile.gesture_field not in GESTURE_FIELDS:
        raise ConfigError(f"profile {origin}: gesture_field = {profile.gesture_field!r}: "
                          f"allowed values are {', '.join(repr(v) for v in GESTURE_FIELDS)}")
    _validate_sentiments(profile, origin)
    if abs(profile.thinking_glance_deg) > MAX_GLANCE_DEG:
        raise ConfigError(f"profile {origin}: thinking_glance_deg = {profile.thinking_glance_deg}: "
                          f"allowed values are -{MAX_GLANCE_DEG} to {MAX_GLANCE_DEG} (0: no glance)")
    for key in ("end_silence_ms", "short_end_silence_ms", "word_budget"):
        low = 1 if key == "word_budget" else 0
        if getattr(profile, key) < low:
            raise ConfigError(f"profile {origin}: {key} = {getattr(profile, key)}: allowed values are {low} or more")


def _validate_sentiments(profile: Profile, origin: str) -> None:
    """Each sentiment's letter and name once, and a gesture the body library has (or "" for none)."""
    from botson.body.library import bundled

    gestures = sorted(bundled())
    for attribute in ("letter", "name"):
        values = [getattr(s, attribute).lower() for s in profile.sentiments]
        twice = sorted({v for v in values if values.count(v) > 1})
        if twice:
            raise ConfigError(f"profile {origin}: sentiment {attribute} {twice[0]!r} is used twice; "
                              f"give each [[sentiments]] its own {attribute}")
    for sentiment in profile.sentiments:
        if sentiment.gesture and sentiment.gesture not in gestures:
            raise ConfigError(f"profile {origin}: sentiment {sentiment.name!r}: gesture = {sentiment.gesture!r}: "
                              f"allowed values are {', '.join(gestures)} (or \"\" for none)")
