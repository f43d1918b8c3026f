"""Measure the end-of-turn decision on the turn set: delay on finished turns, splits at mid-sentence pauses.

Each file goes through the real endpointer (webrtc VAD, noise gate) with an
observer in place of the decision: at every pause it records, at 200 ms of
silence, the turn model's probability, the eager transcript of the audio so
far, the pitch contour before the pause (prosody, and its cost), how long each
took, and how long the pause really lasted. A TurnPolicy is
then replayed on those pauses: the turn ends at the first pause that lasts
the silence the policy needs. "real" puts the measured model and whisper time
back (before the model answers, the policy has no probability; before whisper,
no words); "ideal" takes both as instant. That replay sweeps the thresholds on
the tuning part of the set only; the held-out part ('held-' items) is reported
apart and never chooses a threshold.
"""

from __future__ import annotations

import itertools
import statistics
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.eager import EARLY_WORDS_MIN_SNR_DB
from botson.ears.end_of_turn import (
    JUDGE_AT_MS,
    SURE_MARK_P,
    UNSURE_SILENCE_MS,
    TurnPolicy,
    pause_contour,
    word_cues,
)
from botson.ears.metrics import percentile
from botson.ears.prosody import Contour
from botson.ears.testset import Item
from botson.ears.turn import Verdict, looped, words_verdict
from botson.ears.turnset import held_out

NEVER_MS = 10**9
TAKE_BACK_WINDOW_MS = 400.0
"""A split whose continuation comes within this long after the decision is taken back before the robot speaks
(conversation/turns/take_back.py): about the decision-to-voice time through the loop (heard_turns)."""
MAX_WAITING_SHARE = 0.4
"""The sweep's margin for the 300 ms median: at most this share of finished turns may wait the unsure silence
(a share near one half passed on the tuning part and failed on the held-out part: 38 of 69 waited)."""


@dataclass
class Pause:
    """One pause the endpointer saw, judged at JUDGE_AT_MS of silence."""

    length_ms: float
    """Silence from the last voiced frame to the next one (or to the end of the file)."""
    final: bool
    """The pause after the last word: the turn really is over."""
    probability: float
    text: str
    model_ms: float
    stt_ms: float
    pitch: Contour | None = None
    """The pitch contour before the pause (None: not measured)."""
    prosody_ms: float = 0.0
    end_p: float | None = None
    """Whisper's probability that the transcript's last sentence ended (stt.Transcript; None: not measured)."""
    early_text: str = ""
    """The transcript of the pause's early snapshot (the loop's quiet cue, before JUDGE_AT_MS; '': none)."""
    early_at_ms: float = 0.0
    """When that snapshot was taken, on the same scale as JUDGE_AT_MS (silence after the last voiced frame)."""
    early_stt_ms: float = 0.0
    early_end_p: float | None = None
    """The early transcript's end_p."""


@dataclass
class Observed:
    """One file's pauses, in order."""

    item: Item
    condition: str
    pauses: list[Pause] = field(default_factory=list)

    @property
    def paused(self) -> bool:
        """The item holds a pause inside its sentence."""
        return len(self.item.phrases_ms) > 1


class _Observer:
    """Stands in for EndOfTurn: records each pause's judgement and never ends the turn."""

    def __init__(self, model: Any, stt: Any, clock_ms: Any) -> None:
        self.model, self.stt, self.clock_ms = model, stt, clock_ms
        self.seen: list[tuple[float, float, str, float, float, Contour, float, tuple[str, float, float]]] = []
        self.snapshots: list[tuple[float, np.ndarray]] = []
        """The endpointer's pause snapshots since the last voiced frame: (clock, samples)."""
        self.probability: float | None = None
        self.words = None

    def pause(self, samples: np.ndarray) -> None:
        """Judge the audio so far with the model and the recogniser, timing both."""
        start = time.perf_counter()
        probability = self.model.probability(samples.astype(np.float32) / 32768.0)
        model_ms = (time.perf_counter() - start) * 1000
        start = time.perf_counter()
        text, stt_ms = self._transcribe(samples)
        start = time.process_time()
        pitch = pause_contour(samples.astype(np.float32) / 32768.0)
        prosody_ms = (time.process_time() - start) * 1000
        self.seen.append((self.clock_ms(), probability, text, model_ms, stt_ms, pitch, prosody_ms, self._early()))

    def _transcribe(self, samples: np.ndarray) -> tuple[str, float]:
        """The recogniser's raw transcript and how long it took, milliseconds."""
        start = time.perf_counter()
        transcribe = getattr(self.stt, "transcribe_raw", None) or getattr(self.stt, "transcribe", None)
        text = transcribe(Audio(samples, SPEECH_RATE_HZ)) if transcribe is not None else ""
        return text, (time.perf_counter() - start) * 1000

    def _early(self) -> tuple[str, float, float]:
        """This pause's early snapshot (the one before the tail's, taken at this clock): its transcript, when it
        was taken on JUDGE_AT_MS's scale, and the recogniser's time; ('', 0, 0) when there was none."""
        now = self.clock_ms()
        early = [(at, samples) for at, samples in self.snapshots if at < now]
        if not early:
            return "", 0.0, 0.0
        at, samples = early[-1]
        text, stt_ms = self._transcribe(samples)
        return text, JUDGE_AT_MS - (now - at), stt_ms

    def snapshot(self, audio: Audio) -> None:
        """The endpointer's on_pause: keep the snapshot with its clock."""
        self.snapshots.append((self.clock_ms(), audio.samples))

    def spoke_again(self) -> None:
        """The endpointer's on_resume: the pause's snapshots are stale."""
        self.snapshots.clear()

    def resume(self) -> None:
        """Nothing to undo."""

    def silence_needed_ms(self) -> int:
        """Never end: every pause gets observed."""
        return NEVER_MS

    def tone(self) -> None:
        """Not read here: the replay reads each pause's contour."""
        return None


async def observe(folder: Path, item: Item, condition: str, model: Any, stt: Any) -> Observed:
    """Run one file through the endpointer and collect its pauses."""
    from botson.config import EarsConfig
    from botson.ears import make_endpointer
    from botson.ears.sources import WavSource

    source = WavSource(folder / item.files[condition], realtime=False)
    config = EarsConfig(max_utterance_ms=60000)
    endpointer = make_endpointer(config, NEVER_MS)
    endpointer.hook_pauses_early(config.pause_snapshot_ms, config.pause_quiet_db)  # as the turn loop does
    voiced_ends: list[float] = []
    original = endpointer.vad.is_speech
    position = [float(getattr(source, "position_ms", 0.0))]
    observer = _Observer(model, stt, lambda: position[0])
    endpointer.end_of_turn = observer  # type: ignore[assignment]
    endpointer.on_pause, endpointer.on_resume = observer.snapshot, observer.spoke_again

    def tracking(frame: np.ndarray) -> bool:
        voiced = original(frame)
        position[0] += 20.0
        if voiced:
            voiced_ends.append(position[0])
        return voiced

    endpointer.vad.is_speech = tracking  # type: ignore[method-assign]
    await endpointer.listen(source, lambda _event: None)
    return Observed(item, condition, [_pause(item, voiced_ends, seen) for seen in observer.seen])


def _pause(item: Item, voiced_ends: list[float], seen: tuple) -> Pause:
    """A Pause from the observer's record: its real length from the voiced frames around it."""
    at_ms, probability, text, model_ms, stt_ms, pitch, prosody_ms, (early_text, early_at, early_stt_ms) = seen
    last_voiced = at_ms - JUDGE_AT_MS
    later = [v for v in voiced_ends if v > at_ms]
    length = (later[0] - 20 - last_voiced) if later else NEVER_MS
    final = last_voiced >= item.phrases_ms[-1][1] - 150 or not later
    return Pause(length, final, probability, str(text), model_ms, stt_ms, pitch, prosody_ms,
                 getattr(text, "end_p", None), str(early_text), early_at, early_stt_ms,
                 getattr(early_text, "end_p", None))


def end_ms(policy: TurnPolicy, pause: Pause, real: bool) -> float:
    """Silence after which the policy ends the turn at this pause (model and words arrive when measured).

    The words are the tail snapshot's once its transcript is ready; before that, the early snapshot's when it
    is ready and reads as finished, and the speech is clear of the room (the eager transcriber's pause_text)."""
    model_at = JUDGE_AT_MS + (pause.model_ms if real else 0.0)
    words_at = JUDGE_AT_MS + (pause.stt_ms if real else 0.0)
    early_at = pause.early_at_ms + (pause.early_stt_ms if real else 0.0)
    clear = pause.pitch is not None and pause.pitch.snr_db >= EARLY_WORDS_MIN_SNR_DB
    early = clear and bool(pause.early_text) and words_verdict(pause.early_text) is Verdict.COMPLETE \
        and early_at < words_at
    moments = sorted({float(JUDGE_AT_MS), model_at, words_at} | ({max(early_at, float(JUDGE_AT_MS))} if early
                                                                 else set())) + [float(NEVER_MS)]
    for begin, finish in zip(moments, moments[1:], strict=False):
        text, end_p = ((pause.text, pause.end_p) if begin >= words_at else
                       (pause.early_text, pause.early_end_p) if early and begin >= early_at else (None, None))
        knows_words = text is not None
        verdict, loop, cues = (words_verdict(text), looped(text), word_cues(text)) if text is not None else \
            (None, False, frozenset())
        needed = policy.silence_needed_ms(pause.probability if begin >= model_at else None,
                                          verdict, knows_words, loop, pause.pitch, cues, end_p)
        if max(begin, needed) < finish:
            return max(begin, float(needed))
    return float(NEVER_MS)


@dataclass
class Outcome:
    """One file under one policy."""

    split: bool
    """Ended at a pause that was not the end."""
    delay_ms: float | None
    """Silence after the last word before the end was declared (None when split)."""
    gap_ms: float = 0.0
    """When split: from the decision to the person going on, milliseconds."""


def replay(policy: TurnPolicy, observed: Observed, real: bool = True) -> Outcome:
    """Where the policy would have ended this file's turn."""
    for pause in observed.pauses:
        ends = end_ms(policy, pause, real)
        if ends <= pause.length_ms:
            return Outcome(split=not pause.final, delay_ms=ends if pause.final else None, gap_ms=pause.length_ms - ends)
    return Outcome(split=False, delay_ms=None)


def score(policy: TurnPolicy, observed: list[Observed], real: bool = True) -> dict[str, Any]:
    """Splits and delays of a policy over the set."""
    outcomes = [(o, replay(policy, o, real)) for o in observed]
    finished = [out.delay_ms for o, out in outcomes if not o.paused and out.delay_ms is not None]
    every_end = [out.delay_ms for _o, out in outcomes if out.delay_ms is not None]
    return {
        "split_paused": sum(out.split for o, out in outcomes if o.paused),
        "split_after_take_back": sum(out.split and out.gap_ms > TAKE_BACK_WINDOW_MS for o, out in outcomes if o.paused),
        "paused": sum(o.paused for o in observed),
        "cut_finished": sum(out.split for o, out in outcomes if not o.paused),
        "finished": sum(not o.paused for o in observed),
        "finished_delay_ms": median_p95(finished),
        "all_delay_ms": median_p95(every_end),
    }


def median_p95(values: list[float]) -> dict[str, float | None]:
    """Median and p95."""
    if not values:
        return {"median": None, "p95": None}
    p95 = percentile(values, 95)
    return {"median": round(statistics.median(values), 1), "p95": None if p95 is None else round(p95, 1)}


def sweep(observed: list[Observed], base: TurnPolicy) -> list[tuple[TurnPolicy, dict[str, Any]]]:
    """Threshold combinations on the tuning part: at most MAX_WAITING_SHARE of finished turns waiting the unsure
    silence (instant engines) first, then the fewest splits and cut turns, then the lowest real median."""
    tuning = [o for o in observed if not held_out(o.item.id)]
    rows = []
    tones = [(True, low, pitched, risen) for low in (-1.0, -0.75, -0.5, -0.25) for pitched in (300, 400, 500)
             for risen in (3.0, 4.0, 99.0)] + [(False, 0.0, 0, 0.0)]
    noise = ((0.0, 0.0), (15.0, 0.0), (15.0, 0.5))
    """(speech-to-noise ratio under which the pitch is not read, the model's veto there)"""
    cues = [(q, o, rise) for q in (True, False) for o in (True, False) for rise in (4.5, float("inf"))]
    """(a whole question ends quickly, an opener waits, the final rise that reads risen)"""
    for unfinished_p, looped_p, (vetoes, low, pitched, risen), (snr_db, noisy_p), (question, opener, rise) in \
            itertools.product((0.0, 0.5), (0.8, 0.9), tones, noise, cues):
        policy = replace(base, unfinished_p=unfinished_p, looped_p=looped_p, level_vetoes=vetoes, level_low_st=low,
                         min_pitched_ms=pitched, risen_st=risen, min_snr_db=snr_db, noisy_unfinished_p=noisy_p,
                         question_ends=question, opener_waits=opener, final_rise_st=rise)
        real, ideal = score(policy, tuning), score(policy, tuning, real=False)
        waiting = sum((replay(policy, o, real=False).delay_ms or 0) >= policy.end_silence_ms
                      for o in tuning if not o.paused)
        rows.append((policy, {**real, "ideal_finished_median_ms": ideal["finished_delay_ms"]["median"],
                              "finished_waiting_share": round(waiting / max(1, real["finished"]), 3)}))
    return sorted(rows, key=lambda r: (r[1]["finished_waiting_share"] > MAX_WAITING_SHARE,
                                       r[1]["split_paused"] + r[1]["cut_finished"],
                                       r[1]["finished_delay_ms"]["median"] or NEVER_MS))


POLICIES = {
    "silence 800 ms": TurnPolicy(sure_p=2.0, finished_p=2.0, unfinished_p=-1.0, wait_for_words=False,
                                 level_vetoes=False),
    "words": TurnPolicy(sure_p=2.0, finished_p=2.0, unfinished_p=0.0, end_silence_ms=UNSURE_SILENCE_MS,
                        level_vetoes=False),
    "model": TurnPolicy(sure_p=2.0, finished_p=0.5, unfinished_p=0.0, level_vetoes=False),
    "model + words (s4)": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS, unfinished_p=0.5, level_vetoes=False),
    "words + tone (s5)": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS, question_ends=False, opener_waits=False,
                                    answers_end=False),
    "words + tone + questions, openers (default)": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS),
    "default + final rise 4.5 st": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS, final_rise_st=4.5),
    "default, 15 dB gate": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS, min_snr_db=15.0),
    "default, unsure 900 ms": TurnPolicy(end_silence_ms=900),
    "default + sure end mark (s8, ears.sure_mark_p)": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS,
                                                                sure_mark_p=SURE_MARK_P),
}
"""What is compared (the 'model' row reads the probability alone: the words are ignored by a policy that
treats them as unknown, see model_only). 's4' is session 4's default: the model vetoes below 0.5; 's5' session
5's: the level pitch vetoes every finished-looking transcript, questions and openers ('Thank you.') alike."""
DEFAULT_POLICY = "words + tone + questions, openers (default)"
BEFORE_POLICY = "words + tone (s5)"
PARTS = ("tune", "held", "all")
"""The tuning part, the held-out part (never used to choose a threshold), both."""


def model_only(observed: list[Observed]) -> list[Observed]:
    """The same pauses with no words and no pitch, so only the model's probability decides."""
    return [replace(o, pauses=[replace(p, text="", stt_ms=0.0, pitch=None, early_text="") for p in o.pauses])
            for o in observed]


def in_part(observed: list[Observed], part: str) -> list[Observed]:
    """The tuning part, the held-out part or all."""
    return [o for o in observed if part == "all" or held_out(o.item.id) == (part == "held")]


async def observe_set(args: Any) -> list[Observed]:
    """Every item of the turn set in every condition asked for."""
    from botson.config import EarsConfig
    from botson.ears.stt import make_stt
    from botson.ears.turn import SmartTurnModel
    from botson.ears.turnset import CONDITIONS, build

    folder, items = build(Path(args.dir) if args.dir else None)
    items = items[: args.limit] if args.limit else items
    model = SmartTurnModel()
    stt = make_stt(EarsConfig(whisper_model=args.whisper_model, whisper_short_input=args.whisper_window == "short"))
    stt.score_end_mark = True  # type: ignore[attr-defined]  # the end-mark cue is replayed (evaluate_end_mark)
    conditions = [c for c in args.conditions.split(",") if c in CONDITIONS]
    return [await observe(folder, item, c, model, stt) for c in conditions for item in items]
