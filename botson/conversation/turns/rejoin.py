"""Rejoining a turn answered too soon: in full duplex, the person goes on just after the robot's voice started.

The ears end a finished-looking turn 200 ms into a pause, and the voice starts some
250-350 ms later; a person who was only pausing ("I want to learn." | "how to dance")
goes on over the first words of the reply. A barge-in that starts within
ears.rejoin_within_ms of the person's last word is not a new turn: the reply is cut
(as any barge-in), the history forgets it (the model never sees the cut reply), and
the turn's words wait to be answered with the continuation, as the words of a reply
cut before the person heard a word of it do. What waits is the turn's transcript
and its audio: with ears.rejoin_words = "audio" the next utterance is transcribed
joined to it (one sentence for the recogniser), with "text" the two transcripts are
joined. A barge-in later than the window is a new turn, as before.

The same window bounds the older rule for a reply the person heard no word of
(joins_unheard): a person who goes on within it was pausing, and their words wait;
one who speaks later (2.5 s after their last word, over a reply that started late
under load) starts a new turn, answered alone, and the unanswered turn stays in the
history as asked (brain.note_unanswered). ears.rejoin_within_ms = 0 turns the
rejoin off and gives the no-word rule back its old unlimited join (the behaviour
before the window: a reply nobody heard never leaves a person's words unanswered).
"""

from __future__ import annotations

from dataclasses import dataclass

from botson.audio import Audio


@dataclass(frozen=True)
class Unanswered:
    """A turn's words that wait for the next utterance (the person heard none, or only a false start, of its
    reply)."""

    text: str
    audio: Audio | None = None

    def joined_text(self, text: str) -> str:
        """These words, then the next utterance's."""
        return f"{self.text} {text}".strip() if self.text and text else text or self.text

    def joined_audio(self, audio: Audio) -> Audio:
        """This turn's audio, then the next utterance's (each keeps its silence at the join: the end's tail, the
        pre-roll): one sentence for the recogniser."""
        if self.audio is None:
            return audio
        return Audio.concat([self.audio, audio.resampled(self.audio.sample_rate_hz)])


def rejoins(speech_end_at_ms: float, onset_at_ms: float, within_ms: float) -> bool:
    """True when the person's speech over the reply began within within_ms of their last word (0: never)."""
    return within_ms > 0 and 0.0 <= onset_at_ms - speech_end_at_ms <= within_ms


def joins_unheard(speech_end_at_ms: float, onset_at_ms: float, within_ms: float) -> bool:
    """True when the words of a turn whose reply the person heard no word of wait for their next utterance: they
    went on within within_ms of their last word (0: whenever, the rule before the window). Later, it is a new turn."""
    return within_ms <= 0 or onset_at_ms - speech_end_at_ms <= within_ms
