"""Load and validate gesture files; a bad file gets one line naming the file and the joint."""

from __future__ import annotations

import json
import math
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

MAX_MOVE_MS = 10000
"""Longest move or oscillation period, ms (the firmware's POSE_MAX_MS; its tables hold uint16)."""
MAX_STEPS_PER_CYCLE = 64
MAX_CYCLES = 255
"""An oscillation's most cycles (the firmware keeps them in a uint8)."""
MAX_PLAY_FRAMES = 2000
"""Most keyframes one play of a file may expand to (checked before expanding)."""
MAX_FILE_BYTES = 1_000_000
LARGEST_NUMBER = 100_000.0
"""No number in a gesture file is larger than this (in magnitude): angles, ms, factors."""


def _pair(value: Any, where: str, kind: type) -> tuple[Any, Any]:
    """A [low, high] pair from the file, checked."""
    if not (isinstance(value, list) and len(value) == 2):
        raise GestureError(f"{where}: expected [low, high], got {str(value)[:40]!r}")
    low, high = kind(_number(value[0], where)), kind(_number(value[1], where))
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
        raise GestureError(f"{where}: expected a number, got {str(value)[:40]!r}")
    if isinstance(value, float) and not math.isfinite(value) or abs(value) > LARGEST_NUMBER:
        raise GestureError(f"{where}: {str(value)[:20]} is not a usable number (finite, at most {LARGEST_NUMBER:g})")
    return float(value)


def _whole(value: Any, where: str, low: int, high: int) -> int:
    """A whole number low..high from the file (ms, steps, cycles)."""
    number = _number(value, where)
    if not low <= number <= high:
        raise GestureError(f"{where}: {number:g} is outside {low}..{high}")
    return int(number)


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
        ms = _whole(spec.get("ms", 0), f"{where}.ms", 0, MAX_MOVE_MS)
        return Move(ms=ms, to={j: _number(a, f"{where}.to.{j}") for j, a in pose.items()})
    if "oscillate" in spec:
        table = _joints(spec["oscillate"], f"{where}.oscillate")
        period_ms = _whole(spec.get("period_ms", 0), f"{where}.period_ms", 1, MAX_MOVE_MS)
        steps = _whole(spec.get("steps_per_cycle", 8), f"{where}.steps_per_cycle", 2, MAX_STEPS_PER_CYCLE)
        cycles = _pair(spec.get("cycles", [1, 1]), f"{where}.cycles", int)
        if cycles[1] > MAX_CYCLES:
            raise GestureError(f"{where}.cycles: at most {MAX_CYCLES} cycles, got {cycles[1]}")
        return Move(
            oscillate={j: _oscillator(s, f"{where}.oscillate.{j}") for j, s in table.items()},
            period_ms=period_ms,
            cycles=cycles,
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


def _check_size(gesture: Gesture) -> None:
    """Refuse a file whose longest play would expand to more than MAX_PLAY_FRAMES keyframes (before expanding it)."""
    frames = sum(1 + m.steps_per_cycle * m.cycles[1] if m.oscillate else 1 for m in gesture.moves)
    if frames > MAX_PLAY_FRAMES:
        raise GestureError(f"{gesture.path}: a play could have {frames} keyframes; at most {MAX_PLAY_FRAMES}")


def _validate(gesture: Gesture) -> None:
    """Refuse a gesture that leaves a joint limit at its largest amplitude, or that doesn't end at rest."""
    _check_size(gesture)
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
    if len(table["moves"]) > MAX_PLAY_FRAMES:
        raise GestureError(f"{path}: {len(table['moves'])} moves; at most {MAX_PLAY_FRAMES}")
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
    return parse_gesture(read_json(path), path)


def read_json(path: Path) -> Any:
    """A gesture file's JSON; GestureError naming the file when it is missing, too large or not JSON."""
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise GestureError(f"{path}: {path.stat().st_size} bytes; a gesture file is at most {MAX_FILE_BYTES}")
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GestureError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise GestureError(f"{path}: not text (expected a JSON gesture file)") from None
    except json.JSONDecodeError as exc:
        raise GestureError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise GestureError(f"{path}: JSON nested too deeply") from None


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
