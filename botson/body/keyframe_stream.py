"""Streaming a composed gesture to the board as KF lines, topping up its small queue when it says BUSY."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable

from botson.body.gesture import Keyframe

Exchange = Callable[[str], Awaitable[str | None]]
"""Sends one protocol line and returns the board's reply (None on timeout)."""

Accepted = Callable[[str | None, str], bool]
"""True when a reply starts with the OK prefix (and reports an ERR otherwise)."""


def kf_line(frame: Keyframe) -> str:
    """The protocol line for one keyframe: `KF ms a0 ... a6`."""
    return f"KF {frame.ms} " + " ".join(str(a) for a in frame.angles)


def busy_wait_s(frame: Keyframe) -> float:
    """How long to wait before resending a frame the board's full queue refused, seconds."""
    return min(max(frame.ms / 4000, 0.02), 0.2)


async def stream_frames(frames: list[Keyframe], exchange: Exchange, accepted: Accepted) -> None:
    """Send the frames after the first, resending on BUSY (which feeds the watchdog), then KF END; REST on refusal."""
    for frame in frames:
        while True:
            reply = await exchange(kf_line(frame))
            if reply == "BUSY":
                await asyncio.sleep(busy_wait_s(frame))
                continue
            if not accepted(reply, "OK kf"):
                await exchange("REST")
                return
            break
    await exchange("KF END")
