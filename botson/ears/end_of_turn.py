"""One end-of-turn decision from the silence so far, the turn model's probability and the transcript's last words.

At JUDGE_AT_MS of silence the endpointer hands the audio so far to EndOfTurn,
which runs the turn model on it in a worker thread. From then on, each silent
frame asks silence_needed_ms(): the TurnPolicy maps (probability, words) to how
much silence ends this turn: min_silence_ms when the turn is clearly finished,
end_silence_ms when unsure, max_silence_ms when it is clearly not (an open last
word, '...'). The pitch at the end of the speech (prosody.tone, measured at once,
a few ms) vetoes finished-looking words whose pitch stayed level: Whisper punctuates
a held first half ('Could you please?'), the voice does not fall. Word cues temper
that veto (word_cues): a whole question or a short answer said alone is not vetoed
(a wh-question often ends level), an opener said alone ('Hello Botson.', 'Thank
you.') waits the unsure silence whatever the pitch. A final mark Whisper was sure of (stt.Transcript.end_p
at or above sure_mark_p, off by default) may lift the level tone's veto. A voiced frame starts a new pause.
Thresholds: by measurement, `botson eval ears` (docs/latency.md, "End of turn").
"""

from __future__ import annotations

import concurrent.futures
import functools
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from botson.ears.prosody import (
    FINAL_RISE_ST,
    LEVEL_LOW_ST,
    MIN_PITCHED_MS,
    MIN_SNR_DB,
    RISEN_ST,
    Contour,
    Tone,
    contour,
    snr_db,
    tone,
)
from botson.ears.transcript import (
    complete_question,
    last_sentence_words,
    only_opener,
    short_answer,
    without_looped_tail,
)
from botson.ears.turn import TurnEngine, Verdict, looped, words_verdict

JUDGE_AT_MS = 200
"""Silence after which the turn model is asked (the endpointer's TAIL_MS: the audio then is the utterance)."""
SURE_P = 1.01
"""Model probability at or above which the turn ends without waiting for the words (above 1: never)."""
FINISHED_P = 1.01
"""With words that say neither finished nor unfinished: the model's probability that ends the turn (never)."""
UNFINISHED_P = 0.0
"""Below this the model overrules finished-looking words (wait the unsure silence): off; the level tone vetoes
instead. Beside the tone, the model's veto at 0.05 saved 1 split of 72 on the tuning part but made every
finished-looking turn wait for the model (real median +115 ms under load)."""
NOISY_UNFINISHED_P = 0.5
"""With a noise gate (TurnPolicy.min_snr_db, off by default): where the noise hides the pitch, the model's veto
below this probability comes back (last session's rule)."""
LOOPED_P = 0.9
"""Finished words whose transcript ended in Whisper's loop end the turn quickly only at or above this
probability (else the unsure silence): chosen by `botson eval ears --turns` (docs/latency.md)."""
END_MARK_MIN_P = 0.0
"""Finished-looking words whose final mark Whisper gave a lower probability of ending the sentence
(stt.Transcript.end_p) wait the unsure silence: chosen by `botson eval ears --turns` (docs/latency.md)."""
SURE_MARK_P = 0.8
"""At or above this end-mark probability, finished-looking words the level tone would make wait end at
sure_mark_silence_ms instead, when ears.sure_mark_p turns it on (off by default: it adds splits).
Chosen by `botson eval ears --turns` (key end_mark.sure_mark) on the tuning part: all ends' waiting beyond the
200 ms floor plus 3 s (three unsure waits) per split or cut fell 111.8 -> 105.8 s; held out 137.2 -> 125.2 s
(18 ends no longer wait 1.2 s, 2 more splits). docs/latency.md, Session 8, 'A sure end mark'."""
MIN_SILENCE_MS = 200
UNSURE_SILENCE_MS = 1200
"""Silence that ends a turn neither the words nor the model call finished: longer than the pauses of the set."""
MAX_SILENCE_MS = 2000
# Chosen by `botson eval ears --turns` on the tuning part of the turn set (turns-v2: 72 paused and 96 finished
# turns, clean, 20 and 10 dB; a held-out part of 72 and 72 is reported apart): the level tone's veto took the
# splits at mid-sentence pauses from 11 to 5 of 72 (held out: 24 to 5) with no finished turn cut and the median
# delay on finished turns at 200 ms with instant engines. The model's veto (UNFINISHED_P 0.5, session 4) is off:
# Smart Turn is near chance on these synthetic voices, and without it no finished-looking turn waits for the model.
# Letting a confident model end a turn on its own (SURE_P, FINISHED_P) stays off (it ended 'Hello robot, | please
# tell me the time.' at the comma). See docs/latency.md, "Session 5".


@dataclass(frozen=True)
class TurnPolicy:
    """How much silence ends a turn, given what the model and the words say."""

    min_silence_ms: int = MIN_SILENCE_MS
    """Silence that ends a clearly finished turn."""
    end_silence_ms: int = 800
    """Silence that ends a turn nobody is sure about (the profile's end silence)."""
    max_silence_ms: int = MAX_SILENCE_MS
    """Silence that ends a clearly unfinished one (the person may be thinking)."""
    sure_p: float = SURE_P
    finished_p: float = FINISHED_P
    unfinished_p: float = UNFINISHED_P
    looped_p: float = LOOPED_P
    wait_for_words: bool = True
    """Until the transcript is known (and the model is not sure), hold the turn open up to max_silence_ms."""
    level_vetoes: bool = True
    """Finished-looking words whose pitch ended level (prosody.Tone.LEVEL) wait the unsure silence."""
    level_low_st: float = LEVEL_LOW_ST
    risen_st: float = RISEN_ST
    final_rise_st: float = FINAL_RISE_ST
    question_ends: bool = True
    """A whole question ('Why is the sky blue?', transcript.complete_question) ends at min_silence_ms even when
    its pitch ended level: a wh-question often does, and the level veto made every question wait."""
    answers_end: bool = True
    """A short answer said alone ('No.', 'Yes, please.') ends at min_silence_ms even when its pitch read level:
    on the tuning part that took the finished turns waiting 1.2 s from 46 to 40 of 144, no split added."""
    opener_waits: bool = True
    """A greeting, thanks or 'well' said alone ('Hello Botson.', 'Thank you.') waits the unsure silence: after its
    comma the person often goes on."""
    end_mark_min_p: float = END_MARK_MIN_P
    """Below this end-mark probability, finished-looking words wait the unsure silence (0: off)."""
    sure_mark_p: float = 0.0
    """At or above this end-mark probability, the waits in sure_mark_rules end at sure_mark_silence_ms (0: off)."""
    sure_mark_silence_ms: int = MIN_SILENCE_MS
    sure_mark_rules: tuple[str, ...] = ("level",)
    """Which waits a sure end mark overrules: 'level' (the level tone's veto), 'opener' (an opener said alone)."""
    level_silence_ms: int | None = None
    """The silence a level-toned finished-looking turn waits (None: the unsure end_silence_ms): a middle rung."""
    min_pitched_ms: float = MIN_PITCHED_MS
    min_snr_db: float = MIN_SNR_DB
    noisy_unfinished_p: float = NOISY_UNFINISHED_P

    def tone(self, pitch: Contour | None) -> Tone | None:
        """The contour read with this policy's thresholds."""
        return None if pitch is None else tone(pitch, self.level_low_st, self.risen_st, self.min_pitched_ms,
                                               self.min_snr_db, self.final_rise_st)

    def reads_end_mark(self) -> bool:
        """Whether a cue of this policy reads Whisper's end-mark probability (then the recogniser must score it)."""
        return self.end_mark_min_p > 0 or self.sure_mark_p > 0

    def _veto_p(self, pitch: Contour | None) -> float:
        """The model's veto on finished words: NOISY_UNFINISHED_P where the noise hides the pitch."""
        return self.noisy_unfinished_p if pitch is not None and pitch.snr_db < self.min_snr_db else self.unfinished_p

    def _rule_wait_ms(self, rule: str, end_p: float | None) -> int:
        """The silence finished-looking words wait under the level tone's veto or the opener rule: shorter when
        Whisper was sure of the final mark (sure_mark_p) or, for the level tone, on the middle rung."""
        if end_p is not None and 0 < self.sure_mark_p <= end_p and rule in self.sure_mark_rules:
            return self.sure_mark_silence_ms
        if rule == LEVEL and self.level_silence_ms is not None:
            return self.level_silence_ms
        return self.end_silence_ms

    def silence_needed_ms(self, probability: float | None, words: Verdict | None, words_known: bool,
                          looped: bool = False, pitch: Contour | None = None, cues: frozenset[str] = frozenset(),
                          end_p: float | None = None) -> int:
        """The silence that ends the turn (probability None: the model has not answered yet).

        looped: the transcript ended in Whisper's looped tail (cut before words were judged).
        pitch: how the speech before the pause ended (None: not measured or too little pitched).
        cues: what else the words say (word_cues: 'question', 'answer', 'opener').
        end_p: Whisper's probability that the last sentence ended at its final mark (None: not measured)."""
        if words is Verdict.COMPLETE and self.opener_waits and OPENER in cues:
            return self._rule_wait_ms(OPENER, end_p)
        if words is Verdict.COMPLETE and end_p is not None and end_p < self.end_mark_min_p:
            return self.end_silence_ms
        vetoed = self.level_vetoes and self.tone(pitch) is Tone.LEVEL
        spared = (self.question_ends and QUESTION in cues) or (self.answers_end and ANSWER in cues)
        if words is Verdict.COMPLETE and vetoed and not spared:
            return self._rule_wait_ms(LEVEL, end_p)
        if looped and words is Verdict.COMPLETE:
            if probability is None:
                return self.max_silence_ms  # the model must agree: wait for it
            return self.min_silence_ms if probability >= self.looped_p else self.end_silence_ms
        if words is Verdict.INCOMPLETE:
            return self.max_silence_ms
        if probability is not None and probability >= self.sure_p:
            return self.min_silence_ms
        if not words_known:
            return self.max_silence_ms if self.wait_for_words else self.end_silence_ms
        if words is Verdict.COMPLETE:
            veto_p = self._veto_p(pitch)
            if veto_p <= 0.0:
                return self.min_silence_ms
            if probability is None:
                return self.max_silence_ms  # the model's veto is on: wait for it
            return self.min_silence_ms if probability >= veto_p else self.end_silence_ms
        if probability is not None and probability >= self.finished_p:
            return self.min_silence_ms
        return self.end_silence_ms


QUESTION, OPENER, ANSWER, LEVEL = "question", "opener", "answer", "level"
LOOPED_QUESTION_WORDS = 5


def word_cues(text: str) -> frozenset[str]:
    """What the transcript says beside finished or not: a whole question, a short answer or an opener said alone.

    A question Whisper then starts again counts only with LOOPED_QUESTION_WORDS words ('Do you remember my name?
    Do you remember my'): taking any ('Who is your best? Who is your') cut 2 finished turns of the tuning part
    at a pause inside them; with 5 words, 2 fewer waits and no cut."""
    whole = without_looped_tail(text)
    question = complete_question(whole) and (whole == text or len(last_sentence_words(whole)) >= LOOPED_QUESTION_WORDS)
    found = ((QUESTION, question), (OPENER, only_opener(whole)), (ANSWER, short_answer(whole)))
    return frozenset(name for name, yes in found if yes)


@functools.lru_cache(maxsize=16)
def read_words(text: str) -> tuple[Verdict | None, bool, frozenset[str]]:
    """What a pause transcript says: finished or not, a looped tail, the word cues (read once per transcript:
    the endpointer asks at every silent frame)."""
    return words_verdict(text), looped(text), word_cues(text)


def pause_contour(audio: np.ndarray) -> Contour:
    """The pitch contour at the end of the speech in 16 kHz audio that ends in JUDGE_AT_MS of silence,
    with the speech's level over that silence's."""
    speech, quiet = audio[: max(0, len(audio) - JUDGE_AT_MS * 16)], audio[max(0, len(audio) - JUDGE_AT_MS * 16):]
    return replace(contour(speech), snr_db=snr_db(speech, quiet))


class EndOfTurn:
    """Runs the turn engine on each pause and answers the endpointer's 'how much silence ends this turn?'."""

    def __init__(self, engine: TurnEngine, policy: TurnPolicy, wait: bool = False) -> None:
        self.engine = engine
        self.policy = policy
        self.wait = wait
        """Block for the model's answer (faster-than-real-time playback: as if the model were instant)."""
        self.words: Callable[[], str | None] | None = None
        """The newest pause transcript, or None while it is not ready (the eager transcriber's pause_text)."""
        self._pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="turn-model")
        self._pending: concurrent.futures.Future[float] | None = None
        self.probability: float | None = None
        """The model's answer on the newest pause (None before it)."""
        self.pitch: Contour | None = None
        """How the pitch ended before the newest pause (None before it)."""

    def pause(self, samples: np.ndarray) -> None:
        """A pause reached JUDGE_AT_MS: judge the audio so far (int16 or float, 16 kHz)."""
        audio = samples.astype(np.float32) / 32768.0 if samples.dtype == np.int16 else samples
        self.pitch = pause_contour(audio)
        self.probability = None
        self._pending = self._pool.submit(lambda: self.engine.judge(audio, "").probability)
        if self.wait:
            self.probability = self._pending.result()

    def resume(self) -> None:
        """The person spoke again: the pause's judgement no longer applies."""
        if self._pending is not None:
            self._pending.cancel()
        self._pending, self.probability, self.pitch = None, None, None

    def silence_needed_ms(self) -> int:
        """The silence that ends the turn as things stand."""
        pending = self._pending
        if pending is not None and pending.done() and not pending.cancelled() and self.probability is None:
            self.probability = pending.result()
        if self.words is None:
            return self.policy.silence_needed_ms(self.probability, None, True, pitch=self.pitch)
        text = self.words()
        if text is None:
            return self.policy.silence_needed_ms(self.probability, None, False, pitch=self.pitch)
        verdict, looped_tail, cues = read_words(text)
        return self.policy.silence_needed_ms(self.probability, verdict, True, looped_tail, self.pitch, cues,
                                             getattr(text, "end_p", None))

    def tone(self) -> Tone | None:
        """How the pitch ended before the newest pause, read with the policy's thresholds."""
        return self.policy.tone(self.pitch)

    def close(self) -> None:
        """Stop the worker thread."""
        self._pool.shutdown(wait=False, cancel_futures=True)
