"""The KF stream: resends a frame the full queue refused, ends with KF END, and rests the body on an error."""

from __future__ import annotations

import asyncio

from botson.body.gesture import Keyframe
from botson.body.keyframe_stream import kf_line, stream_frames


class ScriptedBoard:
    """Answers each line from a script (then OK kf), and records what it was sent."""

    def __init__(self, replies: list[str | None]) -> None:
        self.replies = list(replies)
        self.sent: list[str] = []

    async def exchange(self, line: str) -> str | None:
        self.sent.append(line)
        return self.replies.pop(0) if self.replies else "OK kf"


def accepted(reply: str | None, ok_prefix: str) -> bool:
    return bool(reply and reply.startswith(ok_prefix))


FRAMES = [Keyframe(ms=40, angles=(90, 90, 90, 90, 90, 90, 90)), Keyframe(ms=80, angles=(80, 100, 90, 90, 70, 110, 90))]


def test_a_frame_refused_busy_is_sent_again_and_the_stream_ends() -> None:
    board = ScriptedBoard(["OK kf", "BUSY", "OK kf"])
    asyncio.run(stream_frames(FRAMES, board.exchange, accepted))
    assert board.sent == [kf_line(FRAMES[0]), kf_line(FRAMES[1]), kf_line(FRAMES[1]), "KF END"]
    assert board.sent[0] == "KF 40 90 90 90 90 90 90 90"


def test_an_error_stops_the_stream_and_rests_the_body() -> None:
    board = ScriptedBoard(["ERR angle out of range"])
    asyncio.run(stream_frames(FRAMES, board.exchange, accepted))
    assert board.sent == [kf_line(FRAMES[0]), "REST"]
