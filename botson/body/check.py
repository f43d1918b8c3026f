"""Check any gesture before it moves anything: a library file, a composed keyframe list, or a name.

Whatever wrote it (a person, a model), a gesture is held to the body's limits:
joint limits, the firmware's speed limit, a number of frames and a total
length. What is over a limit is slowed or clamped when that keeps the shape
(a frame too fast is lengthened; an angle a little past its joint's limit is
clamped), and refused otherwise (a verdict with a one-line problem, never an
exception). A composed gesture is the keyframe list a model writes:

    [{"ms": 300, "right_arm": 150, "neck": 110}, {"ms": 400, "right_arm": 120}, ...]

each frame naming the joints it moves (degrees; the others hold), or the
same as {"name": .., "keyframes": [..]}; a frame may also be {"ms": .., "to": {..}}.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from botson.body.base import JOINTS
from botson.body.gesture import Gesture, GestureError, Keyframe, duration_ms
from botson.body.joints import LIMITS_DEG, REST_ANGLES
from botson.body.library import MAX_MOVE_MS, bundled, parse_gesture, read_json
from botson.body.table import fastest_ms

MAX_COMPOSED_FRAMES = 32
"""Most keyframes a composed gesture may have."""
MAX_GESTURE_MS = 20000
"""Longest a gesture may play, ms (after slowing)."""
CLAMP_MARGIN_DEG = 15
"""An angle at most this far past its joint's limit is clamped; farther, the gesture is refused."""
REST_MS = 400
"""Time given to the move back to rest when a composed gesture doesn't end there."""

VERDICTS = ("accepted", "slowed", "clamped", "refused")


@dataclass
class Verdict:
    """What the check decided: the frames to play (if any), how they were changed, or why not."""

    name: str
    verdict: str = "accepted"
    """accepted | slowed | clamped (clamped and perhaps slowed) | refused."""
    problem: str = ""
    """One line naming the problem, when refused."""
    frames: list[Keyframe] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    """What was changed (slowed frames, clamped joints, rest added)."""
    gesture: Gesture | None = None
    """The library-format gesture, when the input was one (played by name, with its randomization)."""

    @property
    def playable(self) -> bool:
        """True unless refused."""
        return self.verdict != "refused"

    @property
    def total_ms(self) -> int:
        """How long the frames take, ms."""
        return duration_ms(self.frames)

    def as_dict(self) -> dict[str, Any]:
        """For --json and the measurement."""
        return {"name": self.name, "verdict": self.verdict, "playable": self.playable, "problem": self.problem,
                "frames": len(self.frames), "total_ms": self.total_ms, "notes": self.notes}


def refused(name: str, problem: str) -> Verdict:
    """A refusal naming the problem."""
    return Verdict(name, "refused", problem)


def check_file(path: str | Path) -> Verdict:
    """Check a gesture file (library format or composed keyframes)."""
    path = Path(path)
    try:
        table = read_json(path)
    except GestureError as exc:
        return refused(path.stem, str(exc))
    if isinstance(table, dict) and "moves" in table:
        return check_library_table(table, path)
    verdict = check_gesture_value(table, path.stem)
    if verdict.problem:
        verdict.problem = f"{path}: {verdict.problem}"
    return verdict


def check_library_table(table: dict[str, Any], path: Path) -> Verdict:
    """A library-format gesture: validated by the loader, then held to the firmware table and the length."""
    from botson.firmware.gestures_h import GestureTableError, check_fits

    try:
        gesture = parse_gesture(table, path)
        check_fits(gesture)
    except (GestureError, GestureTableError) as exc:
        return refused(str(table.get("name", path.stem))[:40], str(exc))
    frames = gesture.extreme_keyframes()
    if duration_ms(frames) > MAX_GESTURE_MS:
        return refused(gesture.name, f"{path}: a play may last {duration_ms(frames)} ms; at most {MAX_GESTURE_MS}")
    verdict = Verdict(gesture.name, frames=gesture.keyframes(0), gesture=gesture)
    slowed = _slowed_frames(gesture)
    if slowed:
        verdict.verdict = "slowed"
        verdict.notes.append(f"{slowed} frame{'s' if slowed > 1 else ''} lengthened to the speed limit at the largest amplitude")
    return verdict


def _slowed_frames(gesture: Gesture) -> int:
    """Frames of the largest, fastest play that the speed limit lengthens."""
    frames = gesture.extreme_keyframes()
    return sum(1 for before, after in zip(frames, frames[1:], strict=False)
               if after.ms > 1 and after.ms == fastest_ms(before.angles, after.angles))


def check_gesture_value(value: Any, name: str = "composed") -> Verdict:
    """A model's Gesture field: a library name, or composed keyframes."""
    if isinstance(value, str):
        return check_name(value)
    return check_composed(value, name)


def check_chosen(text: str) -> Verdict:
    """A SentimentKnown.gesture: composed keyframes as JSON text, or a library name."""
    stripped = text.strip()
    if stripped[:1] in ("[", "{"):
        try:
            return check_gesture_value(json.loads(stripped))
        except (ValueError, RecursionError):
            return refused("composed", f"not a gesture: {_glimpse(stripped)} is not valid JSON")
    return check_name(stripped)


def check_name(name: str) -> Verdict:
    """A library gesture by name."""
    key = name.strip().lower().replace(" ", "_").replace("-", "_")
    library = bundled()
    if key not in library:
        return refused(name[:40], f"unknown gesture {name[:40]!r}: known gestures are {', '.join(sorted(library))}")
    return Verdict(key, frames=library[key].keyframes(0), gesture=library[key])


def check_composed(value: Any, name: str = "composed") -> Verdict:
    """Composed keyframes: counted, read, clamped, slowed, ended at rest, and held to the length."""
    if isinstance(value, dict) and "keyframes" in value:
        name, value = str(value.get("name", name))[:40], value["keyframes"]
    if not isinstance(value, list) or not value:
        return refused(name, f"not a gesture: expected a list of keyframes like [{{\"ms\": 300, \"neck\": 110}}], "
                             f"got {_glimpse(value)}")
    if len(value) > MAX_COMPOSED_FRAMES:
        return refused(name, f"{len(value)} keyframes; a composed gesture has at most {MAX_COMPOSED_FRAMES}")
    verdict = Verdict(name)
    pose = REST_ANGLES
    frames = [Keyframe(0, REST_ANGLES)]
    for index, spec in enumerate(value):
        frame = _frame(spec, index, pose, verdict)
        if frame is None:
            return verdict
        frames.append(frame)
        pose = frame.angles
    if pose != REST_ANGLES:
        frames.append(Keyframe(REST_MS, REST_ANGLES))
        verdict.notes.append("a move back to rest added")
    return _slow(frames, verdict)


def _glimpse(value: Any) -> str:
    """A short view of what was given instead of a gesture."""
    text = value if isinstance(value, str) else repr(value)
    return repr(text[:40] + ("..." if len(text) > 40 else ""))


def _frame(spec: Any, index: int, pose: tuple[int, ...], verdict: Verdict) -> Keyframe | None:
    """One composed keyframe, or None with the verdict turned to refused."""
    where = f"keyframe {index}"
    if not isinstance(spec, dict):
        verdict.verdict, verdict.problem = "refused", f"{where}: expected {{\"ms\": N, joint: degrees, ...}}, got {_glimpse(spec)}"
        return None
    angles = dict(spec.get("to", {})) if isinstance(spec.get("to"), dict) else {}
    angles.update({k: v for k, v in spec.items() if k not in ("ms", "to")})
    ms = _reading(spec.get("ms"), f"{where}.ms", 0, MAX_MOVE_MS, verdict)
    if ms is None:
        return None
    out = list(pose)
    for joint, value in angles.items():
        if joint not in JOINTS:
            verdict.verdict, verdict.problem = "refused", f"{where}: unknown joint {str(joint)[:30]!r} (joints: {', '.join(JOINTS)})"
            return None
        angle = _angle(value, joint, where, verdict)
        if angle is None:
            return None
        out[JOINTS.index(joint)] = angle
    return Keyframe(ms, tuple(out))


def _reading(value: Any, where: str, low: float, high: float, verdict: Verdict) -> int | None:
    """A finite number low..high, rounded; None with the verdict refused otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | float) or isinstance(value, float) and not math.isfinite(value):
        verdict.verdict, verdict.problem = "refused", f"{where}: expected a number, got {_glimpse(value)}"
        return None
    if not low <= value <= high:
        verdict.verdict, verdict.problem = "refused", f"{where}: {_short(value)} is outside {low:g}..{high:g}"
        return None
    return round(value)


def _short(value: float) -> str:
    """A number for a message, huge ones shortened."""
    return f"{value:.4g}" if abs(value) < 1e15 else f"{float(value):.3e}"


def _angle(value: Any, joint: str, where: str, verdict: Verdict) -> int | None:
    """An angle clamped to its joint when at most CLAMP_MARGIN_DEG past it; None (refused) when farther."""
    low, high = LIMITS_DEG[joint]
    angle = _reading(value, f"{where}.{joint}", max(low - CLAMP_MARGIN_DEG, 0), min(high + CLAMP_MARGIN_DEG, 180), verdict)
    if angle is None:
        verdict.problem += f" (its limit is {low}..{high}, clamped up to {CLAMP_MARGIN_DEG} deg past it)"
        return None
    clamped = min(max(angle, low), high)
    if clamped != angle:
        verdict.verdict = "clamped"
        verdict.notes.append(f"{where}: {joint} {angle} clamped to {clamped}")
    return clamped


def _slow(frames: list[Keyframe], verdict: Verdict) -> Verdict:
    """Lengthen each frame too fast for the speed limit; refuse if the whole gets too long."""
    out = [frames[0]]
    slowed = 0
    for frame in frames[1:]:
        fastest = fastest_ms(out[-1].angles, frame.angles)
        slowed += fastest > frame.ms
        out.append(Keyframe(max(frame.ms, fastest), frame.angles))
    verdict.frames = out
    if verdict.total_ms > MAX_GESTURE_MS:
        return refused(verdict.name, f"lasts {verdict.total_ms} ms; a gesture is at most {MAX_GESTURE_MS} ms")
    if slowed:
        verdict.notes.append(f"{slowed} frame{'s' if slowed > 1 else ''} lengthened to the speed limit")
        verdict.verdict = "clamped" if verdict.verdict == "clamped" else "slowed"
    return verdict
