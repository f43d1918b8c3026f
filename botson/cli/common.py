"""Shared CLI pieces: options every robot command takes, and loading config + profile from them."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

from botson.config import Config, load_config
from botson.errors import ConfigError
from botson.profile import Profile, load_profile

GESTURE_WORDS = {
    "greeting": "waves hello",
    "happy": "bounces its arms happily",
    "sad": "droops its head and arms",
    "serious": "nods slowly, arms still",
    "dance": "dances, swinging arms and feet",
}
"""How the chat shows a gesture in words."""


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """--profile, --model, --body, --voice: one-off overrides of botson.toml."""
    parser.add_argument("--profile", help="profile name (botson, paper) or path to a profile .toml")
    parser.add_argument("--model", help="brain model: embedded, openai:gpt-4o, azure:DEPLOYMENT, ...")
    parser.add_argument("--body", help="body URI: sim://, none://, serial:///dev/ttyACM0, firmware-sim://")
    parser.add_argument("--voice", help="voice engine: profile, piper, espeak, openai")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def config_from_args(args: argparse.Namespace, **forced: Any) -> tuple[Config, Profile]:
    """Config from --config and the override options, then its profile."""
    overrides: dict[str, Any] = {}
    for option, key in (("profile", "profile"), ("model", "brain.model"), ("body", "body.uri"),
                        ("voice", "voice.tts")):
        value = getattr(args, option, None)
        if value:
            overrides[key] = value
    overrides.update(forced)
    config = load_config(getattr(args, "config", None), overrides)
    return config, load_profile(config.profile)


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """The folder `path`, created if needed and checked writable now, not after a turn's work; else ConfigError."""
    folder = Path(path).expanduser()
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{option} {path}: is a file, not a folder; choose a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise ConfigError(f"{option} {path}: cannot write files in this folder ({reason}); "
                          "choose a writable folder") from None
    return folder


def describe_gesture(gesture: str) -> str:
    """A gesture in words, for the terminal."""
    if not gesture:
        return "stays still"
    return GESTURE_WORDS.get(gesture, f"plays '{gesture}'")


def timing_table(timings_ms: dict[str, float]) -> str:
    """The turn's timing table, one stage a line."""
    labels = [("speech_end_detected", "end of speech detected"), ("transcript_ready", "transcript ready"),
              ("first_token", "first LLM token"), ("sentiment_known", "sentiment known"),
              ("first_audio", "first audio out"), ("turn_done", "turn done")]
    rows = [f"    {label:<24}{timings_ms[key]:>8.0f} ms" for key, label in labels if key in timings_ms]
    return "\n".join(rows)
