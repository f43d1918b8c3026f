"""Ask the configured model for a gesture for a line of text, and measure how often it can be played.

The model answers as the `compose` profile's robot does (one inference:
Sentiment, Gesture keyframes, Response), and its Gesture goes through the same
check as in a conversation (botson/body/check.py): accepted, slowed, clamped
or refused. `measure` does that over a set of lines and counts the verdicts.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from botson.body.check import VERDICTS, Verdict, check_chosen, refused
from botson.brain.base import ChatBackend
from botson.brain.brain import Brain
from botson.events import ReplyDone, SentimentKnown
from botson.profile import Profile, load_profile

PROMPTS = (
    "Hello, nice to meet you!", "Can you show me where the exit is?", "I don't know the answer either.",
    "Yes, that's exactly right.", "No, I don't think so.", "We won the game!", "I'm feeling a bit sad today.",
    "Thank you for helping me.", "Let me think about that for a moment.", "Look over there, a dog!",
    "Wow, I did not expect that!", "Tell me a story about the sea.", "Goodbye, see you tomorrow.",
    "Can you dance for me?", "What is two plus two?", "My grandmother is ill.", "Is it going to rain?",
    "I passed my driving test!", "Please listen carefully.", "Which way is the library?",
)
"""Lines the measurement asks gestures for: greetings, answers, feelings, pointing, thinking."""


@dataclass(frozen=True)
class Composed:
    """What the model wrote for one line and what the check made of it."""

    text: str
    sentiment: str
    raw_gesture: str
    verdict: Verdict

    def as_dict(self) -> dict[str, Any]:
        """For --json."""
        return {"text": self.text, "sentiment": self.sentiment, "gesture": self.raw_gesture,
                **self.verdict.as_dict(), "keyframes": [[f.ms, *f.angles] for f in self.verdict.frames]}


async def compose(backends: list[ChatBackend], text: str, profile: Profile | None = None) -> Composed:
    """One line's composed gesture, checked (a model that wrote no gesture gets a refusal)."""
    brain = Brain(profile or load_profile("compose"), backends)
    sentiment, gesture = "", ""
    async for event in brain.respond(text):
        if isinstance(event, SentimentKnown):
            sentiment, gesture = event.sentiment, event.gesture
        elif isinstance(event, ReplyDone):
            sentiment = sentiment or event.sentiment
    verdict = check_chosen(gesture) if gesture else refused("composed", "the model wrote no Gesture")
    return Composed(text, sentiment, gesture, verdict)


async def measure(backends: list[ChatBackend], prompts: tuple[str, ...] = PROMPTS) -> dict[str, Any]:
    """Compose a gesture for each line; the count of each verdict and every result."""
    results = [await compose(backends, text) for text in prompts]
    counts = Counter(r.verdict.verdict for r in results)
    return {"counts": {v: counts.get(v, 0) for v in VERDICTS}, "lines": len(results),
            "results": [r.as_dict() for r in results]}
