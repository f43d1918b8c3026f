"""Checking one TOML table against a config dataclass: types, allowed values and numeric ranges, each error one line.

botson/config.py declares the sections; this module knows how to read a table
into one of them, so a typo names itself and the allowed values or keys.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, Literal

from botson.errors import ConfigError

RANGES: dict[str, tuple[float | None, float | None, str]] = {
    "brain.timeout_s": (1e-9, None, "more than 0 seconds"),
    "brain.connect_timeout_s": (1e-9, None, "more than 0 seconds"),
    "brain.stall_timeout_s": (1e-9, None, "more than 0 seconds"),
    "brain.realtime_first_audio_timeout_s": (1e-9, None, "more than 0 seconds"),
    "brain.max_retries": (0, None, "0 or more"),
    "brain.context_tokens": (0, None, "0 or more"),
    "brain.remote_context_tokens": (0, None, "0 or more"),
    "brain.threads": (1, None, "1 or more"),
    "brain.prompt_threads": (0, None, "0 (automatic) or more"),
    "brain.temperature": (0, 2, "0 to 2"),
    "brain.repeat_penalty": (1, 2, "1 (none) to 2"),
    "brain.seed": (-1, None, "-1 (random) or 0 and more"),
    "ears.end_silence_ms": (0, None, "0 (the profile's) or more"),
    "ears.min_speech_ms": (0, None, "0 or more"),
    "ears.max_utterance_ms": (1, None, "more than 0"),
    "ears.no_speech_timeout_ms": (1, None, "more than 0"),
    "ears.pre_roll_ms": (0, None, "0 or more"),
    "ears.whisper_threads": (0, None, "0 (automatic) or more"),
    "ears.stt_timeout_s": (1e-9, None, "more than 0 seconds"),
    "ears.vad_noise_gate_db": (0, None, "0 (off) or more"),
    "ears.short_end_silence_ms": (0, None, "0 (the profile's) or more"),
    "ears.max_end_silence_ms": (1, None, "more than 0"),
    "ears.unsure_end_silence_ms": (0, 5000, "0 (1200 ms) to 5000"),
    "ears.end_mark_min_p": (0, 1, "0 (off) to 1"),
    "ears.sure_mark_p": (0, 1, "0 (off) to 1"),
    "ears.pause_snapshot_ms": (20, 200, "20 to 200"),
    "ears.pause_quiet_db": (0, 80, "0 (off) to 80"),
    "ears.barge_in_min_speech_ms": (20, 2000, "20 to 2000"),
    "ears.take_back_min_speech_ms": (0, 2000, "0 (never) to 2000"),
    "ears.rejoin_within_ms": (0, 5000, "0 (never) to 5000"),
    "ears.first_word_after_end_ms": (0, 2000, "0 to 2000"),
    "voice.tts_timeout_s": (1e-9, None, "more than 0 seconds"),
    "voice.threads": (0, 64, "0 (onnxruntime's default) to 64"),
    "body.seed": (-1, 65535, "-1 (random) or 0 to 65535"),
    "trigger.gpio_pin": (0, 27, "0 to 27 (BCM numbering)"),
    "trigger.presence_ms": (0, None, "0 or more"),
    "trigger.absent_ms": (1, None, "more than 0"),
    "eyes.min_score": (0, 1, "0 to 1"),
    "eyes.fov_deg": (1, 179, "1 to 179 degrees"),
    "eyes.fps": (0.1, 60, "0.1 to 60"),
    "eyes.width": (32, 4096, "32 to 4096 pixels"),
    "web.port": (0, 65535, "0 (any free port) to 65535"),
}
"""Numeric keys with a range: (lowest, highest, the range in words); a value outside is refused naming it."""


def _check_range(where: str, value: float) -> None:
    """ConfigError if a numeric key is outside its range in RANGES."""
    low, high, words = RANGES.get(where, (None, None, ""))
    if (low is not None and value < low) or (high is not None and value > high):
        raise ConfigError(f"{where} = {value!r}: allowed values are {words}")


def _check_value(where: str, value: Any, kind: Any) -> Any:
    """Coerce one TOML value to the field's type or raise ConfigError naming it."""
    origin = typing.get_origin(kind)
    if origin is Literal:
        allowed = typing.get_args(kind)
        if value not in allowed:
            raise ConfigError(f"{where} = {value!r}: allowed values are {', '.join(map(str, allowed))}")
        return value
    if origin is tuple and dataclasses.is_dataclass(typing.get_args(kind)[0]):
        row_type = typing.get_args(kind)[0]
        if not isinstance(value, list) or not all(isinstance(row, dict) for row in value):
            raise ConfigError(f"{where}: expected a list of tables ([[{where}]])")
        return tuple(build(row_type, row, where) for row in value)
    if origin is tuple:
        items = [value] if isinstance(value, str) else value
        if not isinstance(items, list) or not all(isinstance(i, str) for i in items):
            raise ConfigError(f"{where} = {value!r}: expected a list of strings")
        return tuple(items)
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        _check_range(where, value)
        return float(value)
    if kind is int and isinstance(value, int) and not isinstance(value, bool):
        _check_range(where, value)
        return value
    if kind in (str, bool) and isinstance(value, kind):
        return value
    raise ConfigError(f"{where} = {value!r}: expected {getattr(kind, '__name__', kind)}")


def build(cls: type, table: dict[str, Any], where: str = "") -> Any:
    """A config dataclass from a TOML table; unknown keys and bad values name themselves."""
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    values: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{where}.{key}" if where else key
        if key not in names:
            raise ConfigError(f"unknown key '{path}': allowed keys are {', '.join(names)}")
        kind = hints[key]
        if dataclasses.is_dataclass(kind):
            if not isinstance(value, dict):
                raise ConfigError(f"'{path}' must be a table ([{path}])")
            values[key] = build(kind, value, path)  # type: ignore[arg-type]
        else:
            values[key] = _check_value(path, value, kind)
    return cls(**values)
