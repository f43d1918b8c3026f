"""The paper's pilot as a dataset: 6 participants whose answers give the paper's reported figures.

Survey answers are chosen so the means are those of section V (helpfulness 4.33 voice-only,
2.83 Botson; trust preference 3.00; gestures-engagement 3.17; comfort 3.67; 3 of 6 found
Botson more fun; 3 Botson-first, 3 voice-first). The paper reports no turn logs, so the
turns are synthetic, made deterministically from a fixed seed.
"""

from __future__ import annotations

import random
from datetime import UTC, datetime, timedelta
from typing import Any

from botson.study.data import Dataset

STUDY = "paper-pilot"
PARTICIPANTS = ("P01", "P02", "P03", "P04", "P05", "P06")
ORDERS = (("botson", "voice-only"), ("voice-only", "botson"))

ANSWERS: dict[str, tuple[str, ...]] = {
    "helpful_voice": ("5", "4", "4", "5", "4", "4"),
    "helpful_botson": ("3", "2", "3", "4", "2", "3"),
    "trust_preference": ("3", "2", "4", "3", "2", "4"),
    "gestures_engagement": ("3", "4", "3", "2", "4", "3"),
    "comfort": ("4", "4", "3", "4", "3", "4"),
    "more_fun": ("botson", "voice-only", "botson", "no difference", "botson", "voice-only"),
    "liked": (
        "The voice-only agent's conversation flowed better; Botson's voice sounds robotic.",
        "ChatGPT sounded more natural. Pressing the button each time slowed me down.",
        "Botson was more fun, I liked it waving at me.",
        "Both gave the same answers. The voice-only one interrupted me once when I paused.",
        "The gestures made it feel like a real partner.",
        "The voice-only agent was quicker to talk to.",
    ),
    "gestures_meaning": (
        "Mostly clear.", "Yes.", "I liked the dance.",
        "Not always: I didn't know what some gestures meant.", "Clear enough.", "",
    ),
}

USER_LINES = ("What's a five letter word for a large body of water?", "Is the answer ocean?",
              "Three down is 'opposite of early', four letters.", "Can you give me a hint for two across?",
              "I think it starts with an S.", "Thanks, that fits!", "What rhymes with bright and means a lamp?",
              "Spell it for me please.")
REPLIES = ("Try OCEAN: five letters, and it fits with the O you have.", "Yes, LATE fits three down.",
           "Think of something you'd find in a kitchen.", "Great job! That one is right.",
           "Hmm, S is a good start. Could it be SHORE?", "LIGHT, spelled L I G H T.",
           "Hello! Let's solve this crossword together.", "Sorry, I didn't catch that. Could you repeat the clue?")
SENTIMENTS = ("greeting", "happy", "sad", "serious", "dance")
START = datetime(2025, 3, 10, 10, 0, tzinfo=UTC)


def paper_fixture(seed: int = 7) -> Dataset:
    """The whole fixture dataset, the same every call."""
    rng = random.Random(seed)
    data = Dataset()
    for n, participant in enumerate(PARTICIPANTS):
        order = ORDERS[n % 2]
        for position, condition in enumerate(order, start=1):
            begin = START + timedelta(minutes=30 * n + 8 * (position - 1))
            _add_conversation(data, rng, participant, condition, position, begin)
        data.answers += [{"study": STUDY, "participant": participant, "item": item, "value": values[n],
                          "at": _iso(START + timedelta(minutes=30 * n + 17, seconds=10 * k))}
                         for k, (item, values) in enumerate(ANSWERS.items())]
    return data


def _add_conversation(data: Dataset, rng: random.Random, participant: str, condition: str,
                      position: int, begin: datetime) -> None:
    """One participant's session with one agent: its row and its turns."""
    embodied = condition == "botson"
    duration_s = 300 - rng.randint(0, 45)
    turns = rng.randint(8, 12) if embodied else rng.randint(12, 16)
    conversation_id = f"fixture-{participant}-{condition}"
    data.conversations.append({
        "id": conversation_id, "started_at": _iso(begin), "ended_at": _iso(begin + timedelta(seconds=duration_s)),
        "profile": "paper", "model": "openai:gpt-4o", "body": "serial:///dev/ttyACM0" if embodied else "none://",
        "tags": {"study": STUDY, "participant": participant, "condition": condition, "position": str(position)},
    })
    for turn in range(1, turns + 1):
        at = begin + timedelta(seconds=duration_s * turn / (turns + 1))
        data.turns.append(_turn(rng, conversation_id, turn, at, embodied))


def _turn(rng: random.Random, conversation_id: str, turn: int, at: datetime, embodied: bool) -> dict[str, Any]:
    """One synthetic turn with plausible latencies (robotic voice and button: slower)."""
    reply = REPLIES[6] if turn == 1 else rng.choice(REPLIES[:6] + REPLIES[7:])
    sentiment = "greeting" if turn == 1 else rng.choice(SENTIMENTS[1:])
    transcript_ms = rng.uniform(900, 1300) if embodied else rng.uniform(300, 600)
    first_token_ms = transcript_ms + rng.uniform(400, 900)
    first_audio_ms = first_token_ms + rng.uniform(500, 900)
    timings = {"speech_end_detected": 0.0, "transcript_ready": round(transcript_ms, 1),
               "first_token": round(first_token_ms, 1), "sentiment_known": round(first_token_ms + 150, 1),
               "first_audio": round(first_audio_ms, 1),
               "turn_done": round(first_audio_ms + 330 * len(reply.split()), 1)}
    return {"conversation_id": conversation_id, "turn": turn, "at": _iso(at),
            "transcript": rng.choice(USER_LINES), "reply": reply, "sentiment": sentiment,
            "gesture": sentiment if embodied else "", "repaired": [], "audio_path": "",
            "timings": timings, "model": "openai:gpt-4o"}


def _iso(moment: datetime) -> str:
    """UTC ISO 8601 with milliseconds, as the Recorder writes it."""
    return moment.isoformat(timespec="milliseconds")
