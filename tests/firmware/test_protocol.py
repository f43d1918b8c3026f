"""The firmware's serial protocol in simavr: banner, replies, BUSY rules, hostile input."""

from __future__ import annotations

import random
import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .helpers import REST_WAIT_S, Board

STATUS_RE = re.compile(r"STATUS state=(idle|gesture|pose|stream|neck) angles=(\d+(?:,\d+){6}) attached=([01])$")


def test_ready_banner_names_version_protocol_and_joints(board: Board) -> None:
    assert re.fullmatch(r"READY botson-fw \d+\.\d+\.\d+ proto=2 joints=7", board.banner)


def test_version_and_status_answer(idle_board: Board) -> None:
    assert re.fullmatch(r"VERSION botson-fw \d+\.\d+\.\d+ proto=2", idle_board.link.command("VERSION"))
    status = STATUS_RE.match(idle_board.link.command("STATUS"))
    assert status and status.group(1) == "idle" and status.group(2) == "90,90,90,90,90,90,90"


def test_a_gesture_while_one_plays_is_busy_and_stop_is_always_accepted(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("PLAY dance 3").startswith("OK play dance 3 ")
    assert link.command("e") == "BUSY"
    assert link.command("PLAY happy") == "BUSY"
    assert link.command("POSE 100 90 90 90 90 90 90 90") == "BUSY"
    assert link.command("KF 100 90 90 90 90 90 90 90") == "BUSY"
    assert STATUS_RE.match(link.command("STATUS")).group(1) == "gesture"  # type: ignore[union-attr]
    assert link.command("STOP") == "OK stop"
    assert STATUS_RE.match(link.command("STATUS")).group(1) == "idle"  # type: ignore[union-attr]


HOSTILE = [
    ("POSE 0 999999999 90 90 90 90 90 90", "ERR bad number"),
    ("POSE 0 9999 90 90 90 90 90 90", "ERR bad angle"),
    ("POSE 0 -5 90 90 90 90 90 90", "ERR bad angle"),
    ("POSE 10001 90 90 90 90 90 90 90", "ERR bad ms"),
    ("POSE -1 90 90 90 90 90 90 90", "ERR bad ms"),
    ("POSE 100 90 90", "ERR need 8 numbers"),
    ("POSE 100 90 90 90 90 90 90 90 90", "ERR need 8 numbers"),
    ("POSE 0x10 90 90 90 90 90 90 90", "ERR bad number"),
    ("POSE 1e3 90 90 90 90 90 90 90", "ERR bad number"),
    ("POSE +5 90 90 90 90 90 90 90", "ERR bad number"),
    ("POSE - 90 90 90 90 90 90 90", "ERR bad number"),
    ("KF", "ERR need 8 numbers"),
    ("KF END", "ERR not streaming"),
    ("PLAY", "ERR unknown gesture"),
    ("PLAY nope", "ERR unknown gesture"),
    ("PLAY happy 65536", "ERR bad seed"),
    ("PLAY happy -1", "ERR bad seed"),
    ("PLAY happy seed", "ERR bad number"),
    ("TRIM 7 0", "ERR bad joint"),
    ("TRIM 0 31", "ERR bad trim"),
    ("TRIM 0 -31", "ERR bad trim"),
    ("TRIM 0", "ERR need 2 numbers"),
    ("f", "ERR unknown command"),
    ("pose 0 90 90 90 90 90 90 90", "ERR unknown command"),
    ("X" * 65, "ERR line too long"),
    ("POSE 0 " + "90 " * 400, "ERR line too long"),
    ("STATUS\x00", "ERR garbage"),
    ("\x1b[A\x7f", "ERR garbage"),
]


def test_hostile_lines_are_refused_with_a_reason_and_change_nothing(idle_board: Board) -> None:
    link = idle_board.link
    for line, expected in HOSTILE:
        assert link.command(line) == expected, line
    status = STATUS_RE.match(link.command("STATUS"))
    assert status and status.group(1) == "idle" and status.group(2) == "90,90,90,90,90,90,90"
    assert link.command("TRIMS") == "TRIMS 0,0,0,0,0,0,0"


def test_a_64_character_line_is_accepted_and_crlf_works(idle_board: Board) -> None:
    link = idle_board.link
    assert STATUS_RE.match(link.command("STATUS" + " " * 58))
    assert link.command("VERSION\r").startswith("VERSION ")
    assert link.command(" e ").startswith("OK play dance ")
    assert link.command("STOP") == "OK stop"


def test_binary_garbage_never_resets_the_board(idle_board: Board) -> None:
    link = idle_board.link
    rng = random.Random(5)
    junk = bytes(b for b in rng.randbytes(3000) if b != ord("\n"))
    link.send(junk + b"\n")
    assert link.reply(REST_WAIT_S) in ("ERR line too long", "ERR garbage")
    for _ in range(3):
        chunk = bytes(rng.choice([0, 1, 0x7F, 0x80, 0xFF, 0x20, 0x41]) for _ in range(40))
        link.send(chunk + b"\n")
        assert link.reply(REST_WAIT_S) == "ERR garbage"
    assert STATUS_RE.match(link.command("STATUS"))
    assert not any(e.startswith("READY") for e in link.events), "the board reset"


def test_status_round_trips_stay_answered(idle_board: Board) -> None:
    replies = [idle_board.link.command("STATUS") for _ in range(50)]
    assert all(STATUS_RE.match(r) for r in replies)


VERBS = ["", "PLAY ", "POSE ", "KF ", "NECK ", "TRIM ", "a", "STATUS", "REST", "STOP", "TRIMS", "VERSION", "e"]
REPLY_PREFIXES = ("OK ", "BUSY", "ERR ", "STATUS ", "TRIMS ", "VERSION ")


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(verb=st.sampled_from(VERBS), rest=st.text(st.characters(min_codepoint=0, max_codepoint=127, blacklist_characters="\n\r"), max_size=80))
def test_any_line_gets_one_known_reply_and_the_board_keeps_answering(idle_board: Board, verb: str, rest: str) -> None:
    link = idle_board.link
    line = (verb + rest).encode("ascii")
    link.send(line + b"\n")
    if line.strip(b" ") == b"":
        assert STATUS_RE.match(link.command("STATUS"))  # an empty line gets no reply
    else:
        assert link.reply(REST_WAIT_S).startswith(REPLY_PREFIXES), line
    assert link.command("STOP") == "OK stop"
    for joint in range(7):
        assert link.command(f"TRIM {joint} 0") == "OK trim"
