"""Load and validate gesture files; a bad file gets one line naming the file and the joint."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from botson.body.base import JOINTS
from botson.body.gesture import (
    BUILT_IN,
    GESTURE_DIR,
    Bounds,
    Gesture,
    GestureError,
    Move,
    Oscillator,
)
from botson.body.joints import REST_ANGLES, out_of_limits
from botson.body.table import percent_range


def _pair(value: Any, where: str, kind: type) -> tuple[Any, Any]:
    """A [low, high] pair from the file, checked."""
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int | float) for v in value)):
        raise GestureError(f"{where}: expected [low, high], got {value!r}")
    low, high = kind(value[0]), kind(value[1])
    if low > high or low <= 0:
        raise GestureError(f"{where}: expected 0 < low <= high, got {value!r}")
    return low, high


def _joints(table: Any, where: str) -> dict[str, Any]:
    """A {joint: value} table whose keys are real joints."""
    if not isinstance(table, dict):
        raise GestureError(f"{where}: expected a table of joints")
    for joint in table:
        if joint not in JOINTS:
            raise GestureError(f"{where}: unknown joint '{joint}' (joints: {', '.join(JOINTS)})")
    return table


def _number(value: Any, where: str) -> float:
    """A number from the file, checked."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GestureError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _oscillator(spec: Any, where: str) -> Oscillator:
    """One joint's oscillator from {amplitude, offset, phase_deg}."""
    if not isinstance(spec, dict):
        raise GestureError(f"{where}: expected {{amplitude, offset, phase_deg}}")
    return Oscillator(
        amplitude_deg=_number(spec.get("amplitude", 0), f"{where}.amplitude"),
        offset_deg=_number(spec.get("offset", 90), f"{where}.offset"),
        phase_deg=_number(spec.get("phase_deg", 0), f"{where}.phase_deg"),
    )


def _move(spec: Any, where: str) -> Move:
    """One move: {"to": {...}, "ms": N} or {"oscillate": {...}, "period_ms": N, "cycles": [lo, hi]}."""
    if not isinstance(spec, dict):
        raise GestureError(f"{where}: expected a table")
    if "to" in spec:
        to = spec["to"]
        pose = dict(zip(JOINTS, map(float, REST_ANGLES), strict=True)) if to == "rest" else _joints(to, f"{where}.to")
        ms = int(_number(spec.get("ms", 0), f"{where}.ms"))
        return Move(ms=ms, to={j: _number(a, f"{where}.to.{j}") for j, a in pose.items()})
    if "oscillate" in spec:
        table = _joints(spec["oscillate"], f"{where}.oscillate")
        period_ms = int(_number(spec.get("period_ms", 0), f"{where}.period_ms"))
        steps = int(_number(spec.get("steps_per_cycle", 8), f"{where}.steps_per_cycle"))
        if period_ms <= 0 or steps < 2:
            raise GestureError(f"{where}: period_ms must be > 0 and steps_per_cycle >= 2")
        return Move(
            oscillate={j: _oscillator(s, f"{where}.oscillate.{j}") for j, s in table.items()},
            period_ms=period_ms,
            cycles=_pair(spec.get("cycles", [1, 1]), f"{where}.cycles", int),
            steps_per_cycle=steps,
        )
    raise GestureError(f"{where}: a move needs 'to' or 'oscillate'")


def _factor_range(value: Any, where: str) -> tuple[float, float]:
    """An amplitude or timing range: plays draw a whole percent in it, 1..255 (the firmware's uint8)."""
    low, high = _pair(value, where, float)
    low_pct, high_pct = percent_range((low, high))
    if low_pct > high_pct or low_pct < 1 or high_pct > 255:
        raise GestureError(f"{where}: expected a range holding a whole percent within 0.01..2.55, got {value!r}")
    return low, high


def _bounds(spec: Any, where: str) -> Bounds:
    """The randomization bounds of a gesture."""
    spec = spec or {}
    return Bounds(
        amplitude=_factor_range(spec.get("amplitude", [1, 1]), f"{where}.amplitude"),
        timing=_factor_range(spec.get("timing", [1, 1]), f"{where}.timing"),
        mirror=bool(spec.get("mirror", False)),
    )


def _validate(gesture: Gesture) -> None:
    """Refuse a gesture that leaves a joint limit at its largest amplitude, or that doesn't end at rest."""
    for index, frame in enumerate(gesture.extreme_keyframes()):
        problem = out_of_limits(frame.angles)
        if problem:
            raise GestureError(f"{gesture.path}: keyframe {index}: {problem} (at the largest amplitude)")
    if gesture.keyframes(0)[-1].angles != REST_ANGLES:
        raise GestureError(f"{gesture.path}: the last move must return to rest (\"to\": \"rest\")")


def parse_gesture(table: Any, path: Path) -> Gesture:
    """A validated Gesture from a file's parsed JSON."""
    if not isinstance(table, dict) or not isinstance(table.get("moves"), list) or not table["moves"]:
        raise GestureError(f"{path}: expected a table with a non-empty 'moves' list")
    gesture = Gesture(
        name=str(table.get("name", path.stem)),
        letter=str(table.get("letter", "")),
        about=str(table.get("about", "")),
        moves=tuple(_move(m, f"{path}: moves[{i}]") for i, m in enumerate(table["moves"])),
        bounds=_bounds(table.get("randomize"), f"{path}: randomize"),
        path=path,
    )
    _validate(gesture)
    return gesture


def load_gesture(path: str | Path) -> Gesture:
    """Read and validate one gesture file."""
    path = Path(path)
    try:
        table = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GestureError(f"{path}: cannot read ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise GestureError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return parse_gesture(table, path)


def load_library(directory: str | Path = GESTURE_DIR) -> dict[str, Gesture]:
    """Every gesture file in a directory, by name, validated."""
    gestures = [load_gesture(p) for p in sorted(Path(directory).glob("*.json"))]
    return {g.name: g for g in gestures}


_BUNDLED: dict[str, Gesture] = {}


def bundled() -> dict[str, Gesture]:
    """The bundled gesture library (loaded once)."""
    if not _BUNDLED:
        _BUNDLED.update(load_library(GESTURE_DIR))
    return _BUNDLED


def resolve(name: str, library: dict[str, Gesture] | None = None) -> Gesture:
    """A gesture by name or letter a..e; GestureError listing the known ones."""
    library = library if library is not None else bundled()
    if len(name) == 1 and "a" <= name <= "e":
        name = BUILT_IN[ord(name) - ord("a")]
    if name not in library:
        raise GestureError(f"unknown gesture '{name}': known gestures are {', '.join(sorted(library))}")
    return library[name]
