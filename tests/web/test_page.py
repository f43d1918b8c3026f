"""The page in a real headless Chromium: it loads clean, draws the angles sent, shows a typed turn."""

from __future__ import annotations

import math
import time
from types import SimpleNamespace
from typing import Any

import pytest

from botson.body.base import JOINTS
from botson.events import PoseSent

from .conftest import Tab
from .drawing import REST_DEG, drawn_pose, pose_error_deg

TURN_TIMEOUT_MS = 120_000
"""A typed turn on the embedded model, on a busy 2-core machine, must end within this."""
ROTATE_TOLERANCE_DEG = 0.75
"""The page writes transforms to 0.01; the neck's turn is read back through a sine and a cosine."""


def wait_for_pose(page: Any, pose: dict[str, float], timeout_s: float = 5.0) -> dict[str, float]:
    """Poll the drawing until it shows pose; the last drawn pose either way."""
    deadline = time.monotonic() + timeout_s
    drawn = drawn_pose(page)
    while pose_error_deg(drawn, pose) > ROTATE_TOLERANCE_DEG and time.monotonic() < deadline:
        time.sleep(0.05)
        drawn = drawn_pose(page)
    return drawn


def test_page_loads_with_no_console_errors(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    tab.page.wait_for_selector("#gestures button >> nth=4")
    info = tab.page.evaluate("() => ({profile: document.getElementById('info-profile').textContent,"
                             " voice: document.getElementById('info-voice').textContent,"
                             " body: document.getElementById('info-body').textContent})")
    assert info == {"profile": "botson", "voice": live.robot.tts.name, "body": "sim"}
    gestures = tab.page.eval_on_selector_all("#gestures button", "bs => bs.map(b => b.dataset.gesture)")
    assert gestures == ["greeting", "happy", "sad", "serious", "dance"]
    tab.screenshot("page-loaded")
    assert tab.errors == []


def test_without_a_mic_push_to_talk_says_so(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    tab.page.wait_for_selector("#press:disabled")
    assert "microphone" in tab.page.inner_text("#press").lower()
    response = tab.page.request.post(live.url + "api/press")
    assert response.status == 409
    assert "microphone" in response.json()["detail"]


def test_drawing_shows_each_joint_at_the_angle_sent(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    pose = {"left_foot": 70.0, "right_foot": 115.0, "left_leg": 60.0, "right_leg": 125.0,
            "left_arm": 160.0, "right_arm": 20.0, "neck": 120.0}
    live.emit(PoseSent(angles_deg=pose))
    drawn = wait_for_pose(tab.page, pose)
    tab.screenshot("held-pose")
    live.emit(PoseSent(angles_deg=dict.fromkeys(JOINTS, REST_DEG)))
    assert pose_error_deg(drawn, pose) <= ROTATE_TOLERANCE_DEG, drawn
    assert tab.errors == []


def direction_changes(series: list[float], hysteresis_deg: float = 8.0) -> int:
    """How often a joint's motion reverses by more than hysteresis_deg (swings count twice a cycle)."""
    changes, direction, extreme = 0, 0, series[0]
    for value in series[1:]:
        if direction >= 0 and value < extreme - hysteresis_deg:
            changes += direction > 0
            direction, extreme = -1, value
        elif direction <= 0 and value > extreme + hysteresis_deg:
            changes += direction < 0
            direction, extreme = 1, value
        else:
            extreme = max(extreme, value) if direction >= 0 else min(extreme, value)
    return changes


def watch_gesture(live: Any, tab: Tab, gesture: str, timeout_s: float = 20.0) -> tuple[list[dict], list[dict]]:
    """Click a gesture's button; (poses sent, poses drawn) until the body says it's done."""
    start = len(live.events)
    tab.page.click(f"#gestures button[data-gesture={gesture}]")
    drawn, deadline, shot = [], time.monotonic() + timeout_s, False
    while time.monotonic() < deadline and not [e for e in live.events[start:] if e.kind == "gesture_done"]:
        drawn.append(drawn_pose(tab.page))
        if not shot and len(drawn) == 25:
            tab.screenshot(f"gesture-{gesture}")
            shot = True
        time.sleep(0.02)
    sent = [e.angles_deg for e in live.events[start:] if e.kind == "pose"]
    return sent, drawn


def test_a_wave_raises_an_arm_and_swings_it_as_the_angles_say(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    sent, drawn = watch_gesture(live, tab, "greeting")
    assert len(sent) > 10 and len(drawn) > 10
    arm = max(("left_arm", "right_arm"), key=lambda j: max(abs(p[j] - REST_DEG) for p in sent))
    arm_drawn = [p[arm] for p in drawn]
    assert max(abs(a - REST_DEG) for a in arm_drawn) > 45, f"{arm} never rose: {arm_drawn}"
    assert direction_changes(arm_drawn) >= 4, f"{arm} did not swing: {arm_drawn}"
    for joint in JOINTS:  # gliding between poses never draws an angle the body was not sent
        low = min([REST_DEG] + [p[joint] for p in sent]) - ROTATE_TOLERANCE_DEG
        high = max([REST_DEG] + [p[joint] for p in sent]) + ROTATE_TOLERANCE_DEG
        assert all(low <= p[joint] <= high for p in drawn), (joint, low, high, [p[joint] for p in drawn])
    final = wait_for_pose(tab.page, sent[-1])
    assert pose_error_deg(final, sent[-1]) <= ROTATE_TOLERANCE_DEG
    assert tab.errors == []


@pytest.fixture(scope="module")
def typed_turn(live: Any, browser: Any) -> Any:
    """One typed turn through the page, from the text box to the timing strip."""
    context = browser.new_context(viewport={"width": 1200, "height": 860})
    tab = Tab(context.new_page())
    tab.open(live.url)
    start = len(live.events)
    said = "Hello Botson! Can you dance for me?"
    tab.page.fill("#say-text", said)
    tab.page.press("#say-text", "Enter")
    tab.page.wait_for_selector(".timing-row", timeout=TURN_TIMEOUT_MS)
    events = live.events[start:]
    turn = SimpleNamespace(tab=tab, said=said,
                           reply=next(e for e in events if e.kind == "reply_done"),
                           done=next(e for e in events if e.kind == "turn_done"))
    tab.screenshot("typed-turn")
    yield turn
    context.close()


def turn_on_page(page: Any, turn: int) -> dict[str, Any]:
    """What the conversation shows for one turn."""
    return page.evaluate("""n => {
      const item = document.querySelector(`#conversation .turn[data-turn="${n}"]`);
      const bot = item.querySelector('.botson');
      return {you: item.querySelector('.you .text').textContent, reply: bot.querySelector('.text').textContent,
              sentiment: bot.querySelector('.sentiment').textContent, repaired: bot.dataset.repaired};
    }""", turn)


def test_a_typed_message_shows_the_reply_and_the_sentiment(live: Any, typed_turn: Any) -> None:
    reply = typed_turn.reply
    shown = turn_on_page(typed_turn.tab.page, reply.turn)
    assert shown["you"] == typed_turn.said
    assert shown["reply"] == reply.text and reply.text
    assert shown["sentiment"] == reply.sentiment
    assert reply.sentiment in live.robot.profile.sentiment_names
    assert shown["repaired"] == ("yes" if reply.repaired else "no")
    assert typed_turn.tab.errors == []


def timing_on_page(page: Any, turn: int) -> dict[str, Any]:
    """The timing strip's row for one turn: each stage's ms as printed, and its mark's position."""
    return page.evaluate("""n => {
      const row = document.querySelector(`#timing-rows .timing-row[data-turn="${n}"]`);
      const values = Object.fromEntries([...row.querySelectorAll('dd')].map(d => [d.dataset.key, d.textContent]));
      const marks = Object.fromEntries([...row.querySelectorAll('.mark')].map(m => [m.dataset.key, parseFloat(m.style.left)]));
      return {values, marks};
    }""", turn)


def test_the_timing_strip_shows_the_turn(typed_turn: Any) -> None:
    timings = typed_turn.done.timings_ms
    assert {"first_token", "sentiment_known", "first_audio", "turn_done"} <= set(timings)
    shown = timing_on_page(typed_turn.tab.page, typed_turn.done.turn)
    assert shown["values"] == {key: str(math.floor(max(ms, 0) + 0.5)) for key, ms in timings.items()}
    by_time = sorted(timings, key=lambda key: timings[key])
    positions = [shown["marks"][key] for key in by_time]
    assert positions == sorted(positions) and positions[-1] > positions[0]


def test_a_page_opened_later_shows_the_conversation_so_far(live: Any, typed_turn: Any, tab: Tab) -> None:
    tab.open(live.url)
    tab.page.wait_for_selector(f'.timing-row[data-turn="{typed_turn.done.turn}"]')
    assert turn_on_page(tab.page, typed_turn.reply.turn)["reply"] == typed_turn.reply.text
    assert tab.errors == []


def test_the_page_shows_a_reply_cut_by_the_person(live: Any, tab: Tab) -> None:
    from botson.events import ReplyInterrupted, ReplySentence, Transcript, TurnDone, VoicePaused

    tab.open(live.url)
    tab.page.wait_for_selector("#gestures button >> nth=4")
    live.emit(Transcript(turn=41, text="Tell me about Rome."))
    live.emit(ReplySentence(turn=41, text="Rome was founded on seven hills."))
    live.emit(VoicePaused(turn=41))
    tab.page.wait_for_function("() => document.getElementById('status').textContent === 'hearing you…'")
    live.emit(ReplyInterrupted(turn=41, spoken="Rome was founded", reaction_ms=130.0))
    live.emit(TurnDone(turn=41, timings_ms={"turn_done": 900.0}))
    tab.page.wait_for_selector(".turn[data-turn='41'] .botson.cut")
    assert tab.page.inner_text(".turn[data-turn='41'] .botson .text") == "Rome was founded —"
    assert tab.page.inner_text("#status") == "interrupted: hearing you…"
    assert tab.errors == []
