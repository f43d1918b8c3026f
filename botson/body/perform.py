"""Play a checked gesture on any body: a library name with its seeded randomization, composed frames
through the keyframe stream, and the sentiment's gesture in place of a refused one (the turn goes on)."""

from __future__ import annotations

from typing import Any

from botson.body.check import Verdict


async def perform(body: Any, verdict: Verdict, fallback: str, seed: int | None = None, turn: int = 0) -> str:
    """Start the gesture a verdict allows, or `fallback` when it was refused; the name played ('' if none)."""
    if not verdict.playable:
        return fallback if fallback and await body.play(fallback, seed=seed, turn=turn) else ""
    if verdict.gesture is not None and verdict.gesture.name in getattr(body, "library", {}):
        return verdict.gesture.name if await body.play(verdict.gesture.name, seed=seed, turn=turn) else ""
    play_keyframes = getattr(body, "play_keyframes", None)
    if play_keyframes is None:
        return ""
    return verdict.name if await play_keyframes(verdict.name, verdict.frames, turn) else ""
