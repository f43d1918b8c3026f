"""Fit one play of a gesture to a length of speech: stretched, looped or cut, never past the speed limit.

A gesture timed to speech lasts as long as the sentence it goes with. Within
STRETCH_RANGE its timing is scaled whole (every frame by the same factor, so
its shape and rhythm stay); a sentence much longer than the gesture gets the
gesture looped (whole plays, each from rest back to rest) and then scaled to
fit; a sentence much shorter gets it cut: played at the fastest allowed
scale up to where a move back to rest still ends on time. A frame that
scaling made too fast is lengthened to the planner's speed limit, so the
fitted frames are as safe as the gesture's own.
"""

from __future__ import annotations

from typing import Any

from botson.body.gesture import Keyframe, duration_ms
from botson.body.joints import REST_ANGLES
from botson.body.table import fastest_ms

STRETCH_RANGE = (0.6, 1.6)
"""Slowest-down and sped-up factors applied to a gesture's timing whole; beyond them it is looped or cut."""


def fit_frames(frames: list[Keyframe], target_ms: float) -> list[Keyframe]:
    """The frames of one play retimed to last about target_ms (exactly, unless the speed limit forbids)."""
    total_ms = duration_ms(frames)
    if total_ms <= 0 or target_ms <= 0:
        return list(frames)
    loops = round(target_ms / total_ms) if target_ms > total_ms * STRETCH_RANGE[1] else 1  # each near its own pace
    looped = list(frames) * loops
    factor = max(target_ms / (total_ms * loops), STRETCH_RANGE[0])
    fitted = _speed_limited(_scaled(looped, factor))
    return fitted if duration_ms(fitted) <= target_ms else _cut(fitted, target_ms)


def _scaled(frames: list[Keyframe], factor: float) -> list[Keyframe]:
    """Every frame's time times factor, rounded on the running total (rounding never adds up)."""
    out: list[Keyframe] = []
    elapsed_ms, placed_ms = 0, 0
    for frame in frames:
        elapsed_ms += frame.ms
        end_ms = round(elapsed_ms * factor)
        out.append(Keyframe(end_ms - placed_ms, frame.angles))
        placed_ms = end_ms
    return out


def _speed_limited(frames: list[Keyframe]) -> list[Keyframe]:
    """Frames lengthened where they would move a joint faster than the planner's limit."""
    pose = REST_ANGLES
    out: list[Keyframe] = []
    for frame in frames:
        out.append(Keyframe(max(frame.ms, fastest_ms(pose, frame.angles)), frame.angles))
        pose = frame.angles
    return out


def _cut(frames: list[Keyframe], target_ms: float) -> list[Keyframe]:
    """The frames up to where a move back to rest still ends by target_ms, then that move (taking what's left)."""
    out: list[Keyframe] = []
    pose, elapsed_ms = REST_ANGLES, 0
    for frame in frames:
        if elapsed_ms + frame.ms + fastest_ms(frame.angles, REST_ANGLES) > target_ms:
            break
        out.append(frame)
        pose, elapsed_ms = frame.angles, elapsed_ms + frame.ms
    back_ms = max(fastest_ms(pose, REST_ANGLES), round(target_ms) - elapsed_ms)
    return [*out, Keyframe(back_ms, REST_ANGLES)]


def gesture_frames(chosen: str, fallback: str, library: dict[str, Any], seed: int | None) -> tuple[str, list[Keyframe]]:
    """The name and one play's frames of the model's gesture (checked) or else of `fallback` (('', []) if none)."""
    from botson.body.check import check_chosen
    from botson.body.library import resolve

    verdict = check_chosen(chosen) if chosen else None
    if verdict is not None and verdict.playable:
        return verdict.name, verdict.gesture.keyframes(seed) if verdict.gesture else verdict.frames
    if not fallback:
        return "", []
    found = resolve(fallback, library or None)
    return found.name, found.keyframes(seed)
