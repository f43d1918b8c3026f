"""End of speech: a VAD state machine (quiet, starting, speaking, stopping) that cuts one utterance.

QUIET waits for a voiced frame. STARTING collects voiced audio until there is
min_speech_ms of it (a click or cough falls back to QUIET). SPEAKING and
STOPPING follow the speech until end_silence_ms of silence ends the turn, or
short_end_silence_ms when turn_finished() says the words so far make a finished
turn (the adaptive end: eager transcription supplies that judgement). on_pause
reports the utterance so far at a pause, on_resume that the person spoke again
after it (that snapshot is stale). The pre-roll keeps the first syllable; max_utterance_ms ends a turn even in steady
noise; no_speech_timeout_ms gives up when nobody speaks. take_back() undoes the end just decided (the person
went on before the robot spoke): the next listen() continues that utterance where it stopped.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.base import FRAME_MS, AudioSource, Utterance
from botson.ears.end_of_turn import JUDGE_AT_MS, EndOfTurn
from botson.ears.quiet import QuietCue
from botson.ears.vad import EnergyVad, VoiceDetector, WebrtcVad, make_vad
from botson.events import (
    Event,
    NoSpeech,
    PauseHeld,
    SpeechEnded,
    SpeechResumed,
    SpeechStarted,
    now_ms,
)

__all__ = ["Endpointer", "EnergyVad", "State", "VoiceDetector", "WebrtcVad", "make_vad"]

QUIET_GATE_AFTER_MS = 400
"""A pause after speech this long is heard through the VAD's stricter gate (NoiseGatedVad.is_speech_after_quiet),
milliseconds: past the end-of-turn decision at 200 ms, inside the waits (the unsure 1.2 s, the 2 s hold)."""
TAIL_MS = 200
"""Silence kept after the last voiced frame, so the recogniser hears the word end."""
START_GAP_MS = 160
"""Silence that makes a burst in STARTING count as noise, not the start of speech."""
HANGOVER_MAX_MS = 200
"""Voiced frames a quiet run may hold after its early snapshot and still be the VAD's hangover (webrtc's
is 100 to 140 ms); more is a soft voice going on, and the snapshot is stale."""
TAKEN_BACK_WAIT_MS = 4000
"""A taken-back end whose words never reach the VAD ends again after this much silence, milliseconds."""
HELD_CUE_MS = 400
"""Silence after which a pause the end-of-turn decision still holds is announced (PauseHeld): by then
a finished turn has usually ended (median 200 to 300 ms), so the robot is waiting through a pause."""


class State(enum.Enum):
    """Where the endpointer is in a turn."""

    QUIET = "quiet"
    STARTING = "starting"
    SPEAKING = "speaking"
    STOPPING = "stopping"


@dataclass
class _Turn:
    """Bookkeeping for one listen() call."""

    state: State = State.QUIET
    position_ms: float = 0.0
    start_ms: float = 0.0
    last_voiced_end_ms: float = 0.0
    last_voiced_at_ms: float = 0.0
    voiced_ms: float = 0.0
    silent_run_ms: float = 0.0
    paused: bool = False
    """on_pause fired in the current silence (a voiced frame now makes that snapshot stale)."""
    quiet_run_ms: float = 0.0
    """Frames in a row that are unvoiced or quiet against the utterance's level (QuietCue)."""
    quiet_voiced_ms: float = 0.0
    """Of those, the ones the VAD still called voiced (its hangover, or a soft voice)."""
    quiet_paused: bool = False
    """The current snapshot was taken in a quiet run before the VAD's silence: quiet voiced frames after it
    are the hangover, not speech (up to HANGOVER_MAX_MS)."""
    judged: bool = False
    """end_of_turn.pause ran in the current silence."""
    held: bool = False
    """PauseHeld was emitted for the current silence."""
    taken_back: bool = False
    """The end decided in this silence was taken back: the turn goes on until the person speaks again."""


class Endpointer:
    """Cuts the next utterance out of an audio source and reports it through events."""

    def __init__(
        self,
        vad: VoiceDetector,
        end_silence_ms: int = 500,
        min_speech_ms: int = 250,
        max_utterance_ms: int = 15000,
        no_speech_timeout_ms: int = 8000,
        pre_roll_ms: int = 300,
        short_end_silence_ms: int = 0,
    ) -> None:
        self.vad = vad
        self.end_silence_ms = end_silence_ms
        self.min_speech_ms = min_speech_ms
        self.max_utterance_ms = max_utterance_ms
        self.no_speech_timeout_ms = no_speech_timeout_ms
        self.pre_roll_ms = pre_roll_ms
        self.short_end_silence_ms = max(TAIL_MS, short_end_silence_ms) if 0 < short_end_silence_ms < end_silence_ms else 0
        """Silence that ends a turn the turn_finished check accepts; 0: always the full end silence."""
        self.turn_finished: Callable[[], bool] | None = None
        """Polled once a frame from short_end_silence_ms of silence on: True ends the turn early."""
        self.ended_early = False
        """True when the last turn ended at the short end silence (for measurement)."""
        self.on_pause: Callable[[Audio], None] | None = None
        """Called with the utterance so far when a pause reaches pause_hook_ms (eager transcription).

        The audio is exactly what listen() returns if the person says nothing more."""
        self.pause_hook_ms = _pause_hook_ms(end_silence_ms, self.short_end_silence_ms)
        """How long a pause must last before on_pause fires: half the end silence, so short
        pauses inside a sentence don't start work that the next words make useless; TAIL_MS
        with an adaptive end, so the transcript is ready by the short end silence."""
        self.on_resume: Callable[[], None] | None = None
        """Called at the first voiced frame after on_pause fired: the pause's audio is no longer the utterance."""
        self.end_of_turn: EndOfTurn | None = None
        """The end-of-turn decision (turn model, words, silence); None: the fixed or words-only end above."""
        self.quiet: QuietCue | None = None
        """With an early pause hook: its snapshot may start at quiet_run_ms, before the VAD's silence."""
        self._last: tuple[_Turn, list[np.ndarray]] | None = None
        """The last utterance's state and frames, kept for take_back()."""
        self._go_on = False
        """take_back() was called: the next listen() continues the last utterance."""

    def take_back(self) -> None:
        """The end just decided is taken back (the person went on): the next listen() continues that utterance,
        its audio and its silence so far, and ends it only after the person has spoken again."""
        self._go_on = self._last is not None

    def hook_pauses_early(self, at_ms: int = TAIL_MS, quiet_drop_db: float = 0.0) -> None:
        """Fire on_pause at at_ms of silence (whole frames, FRAME_MS to TAIL_MS), not half the end silence.

        For the speculative reply and the end-of-turn words: the pause transcript is then ready
        during the end silence, not at its end. Below TAIL_MS a second snapshot follows at TAIL_MS:
        the early one starts the speculative reply, the one at TAIL_MS is the utterance's own audio
        (the final transcript and the end-of-turn words, timed as before). It costs a recogniser run
        on more in-sentence pauses, and one more at each pause that lasts.

        With quiet_drop_db > 0 (and at_ms below TAIL_MS) the early snapshot is taken at_ms into a run of
        frames that are unvoiced or quiet_drop_db below the utterance's level (QuietCue): when the VAD's
        hangover still calls the fading voice speech, that is 100 to 140 ms sooner. It changes no silence
        count: the tail snapshot, the end-of-turn decision and the end of the turn stay the VAD's."""
        self.pause_hook_ms = min(TAIL_MS, max(FRAME_MS, at_ms // FRAME_MS * FRAME_MS))
        self.quiet = QuietCue(quiet_drop_db) if quiet_drop_db > 0 and self.pause_hook_ms < TAIL_MS else None

    async def listen(self, source: AudioSource, emit: Callable[[Event], object], turn: int = 0) -> Utterance | None:
        """Wait for one utterance; emits SpeechStarted then SpeechEnded, or NoSpeech and returns None."""
        base_ms = float(getattr(source, "position_ms", 0.0))
        t, kept = self._start(base_ms)
        pre_roll: deque[np.ndarray] = deque(maxlen=max(1, self.pre_roll_ms // FRAME_MS))
        frames = source.frames()
        try:
            async for frame in frames:
                done = self._step(t, frame, pre_roll, kept, emit, turn)
                t.position_ms += FRAME_MS
                if done:
                    return self._finish(t, kept, emit, turn)
                if t.state is State.QUIET and t.position_ms - base_ms >= self.no_speech_timeout_ms:
                    emit(NoSpeech(turn=turn, reason=f"no speech within {self.no_speech_timeout_ms} ms"))
                    return None
        finally:
            await _aclose(frames)
        if t.state in (State.SPEAKING, State.STOPPING):
            return self._finish(t, kept, emit, turn)
        emit(NoSpeech(turn=turn, reason="the audio source ended before any speech"))
        return None

    def _start(self, base_ms: float) -> tuple[_Turn, list[np.ndarray]]:
        """A new turn's state, or the last one's after take_back() (its silence goes on until the person speaks)."""
        self.ended_early = False
        last, self._last = self._last, None
        if self._go_on and last is not None:
            self._go_on = False
            last[0].taken_back = True
            return last
        self._go_on = False
        if self.quiet is not None:
            self.quiet.reset()
        return _Turn(position_ms=base_ms), []

    def _step(self, t: _Turn, frame: np.ndarray, pre_roll: deque[np.ndarray], kept: list[np.ndarray],
              emit: Callable[[Event], object], turn: int) -> bool:
        """Advance the state machine by one frame; True when the turn is over."""
        voiced = self._voiced(t, frame)
        frame_end_ms = t.position_ms + FRAME_MS
        if t.state is State.QUIET:
            if voiced:
                t.state, t.start_ms, t.voiced_ms, t.silent_run_ms = State.STARTING, t.position_ms, 0.0, 0.0
                kept[:] = list(pre_roll)
            else:
                pre_roll.append(frame)
                return False
        kept.append(frame)
        quiet = self._track_quiet(t, frame, voiced)
        if voiced and t.paused and not (quiet and t.quiet_paused and t.quiet_voiced_ms <= HANGOVER_MAX_MS):
            t.paused = t.quiet_paused = False
            if self.on_resume:
                self.on_resume()
        if voiced and t.judged and self.end_of_turn is not None:
            t.judged = False
            self.end_of_turn.resume()
        if voiced and t.held:
            t.held = False
            emit(SpeechResumed(turn=turn))
        if voiced:
            t.voiced_ms += FRAME_MS
            t.silent_run_ms = 0.0
            t.last_voiced_end_ms, t.last_voiced_at_ms = frame_end_ms, now_ms()
        else:
            t.silent_run_ms += FRAME_MS
        return self._transition(t, voiced, pre_roll, kept, emit, turn)

    def _voiced(self, t: _Turn, frame: np.ndarray) -> bool:
        """The VAD's verdict; in a pause of QUIET_GATE_AFTER_MS or more after speech, its stricter one where it has
        one (NoiseGatedVad.is_speech_after_quiet: a noise frame does not start a long wait's silence again)."""
        if t.state is State.STOPPING and t.silent_run_ms >= QUIET_GATE_AFTER_MS:
            return bool(getattr(self.vad, "is_speech_after_quiet", self.vad.is_speech)(frame))
        return self.vad.is_speech(frame)

    def _transition(self, t: _Turn, voiced: bool, pre_roll: deque[np.ndarray], kept: list[np.ndarray],
                    emit: Callable[[Event], object], turn: int) -> bool:
        """State changes after a frame was counted; True when the turn is over."""
        if t.state is State.STARTING:
            if t.voiced_ms >= self.min_speech_ms:
                t.state = State.SPEAKING
                emit(SpeechStarted(turn=turn, audio_ms=t.start_ms))
            elif t.silent_run_ms >= START_GAP_MS:
                t.state = State.QUIET
                pre_roll.clear()
                pre_roll.extend(kept)
                kept.clear()
            return False
        if t.position_ms + FRAME_MS - t.start_ms >= self.max_utterance_ms:
            return True
        t.state = State.SPEAKING if voiced else State.STOPPING
        if t.taken_back:
            t.taken_back = not voiced
            if t.taken_back:
                return t.silent_run_ms >= TAKEN_BACK_WAIT_MS
        if self.end_of_turn is not None:
            return self._decided_end(t, kept, emit, turn)
        if t.state is State.STOPPING and t.silent_run_ms >= self.end_silence_ms:
            return True
        self._hook_pause(t, kept)
        if t.state is State.STOPPING and self._ends_early(t.silent_run_ms):
            self.ended_early = True
            return True
        return False

    def _track_quiet(self, t: _Turn, frame: np.ndarray, voiced: bool) -> bool:
        """Count the quiet run (see _Turn.quiet_run_ms); True when this frame is quiet (unvoiced without a cue)."""
        quiet = self.quiet.is_quiet(frame, voiced) if self.quiet is not None else not voiced
        if not quiet:
            t.quiet_run_ms = t.quiet_voiced_ms = 0.0
            return False
        t.quiet_run_ms += FRAME_MS
        t.quiet_voiced_ms += FRAME_MS if voiced else 0.0
        return True

    def _hook_pause(self, t: _Turn, kept: list[np.ndarray]) -> None:
        """Hand the utterance so far to on_pause when the pause reaches pause_hook_ms, and again at TAIL_MS
        after an early hook (the utterance's own audio: its transcript is the final one, as before).

        With a quiet cue the early hook fires at pause_hook_ms of quiet frames when the VAD's silence is
        still shorter (its hangover), and stands for the VAD's own early snapshot in that run: a third
        Whisper run at each pause slowed the tail's snapshot (the decision's words) and the first sentence's
        piper on two cores. The tail's snapshot follows as before."""
        if not self.on_pause:
            return
        early = self.pause_hook_ms < TAIL_MS
        if (t.silent_run_ms == self.pause_hook_ms and not t.quiet_paused) or (early and t.silent_run_ms == TAIL_MS):
            t.paused, t.quiet_paused = True, False
        elif self.quiet is not None and t.quiet_run_ms == self.pause_hook_ms and t.silent_run_ms < self.pause_hook_ms:
            t.paused = t.quiet_paused = True
        else:
            return
        self.on_pause(self._audio_so_far(kept, t.silent_run_ms))

    def _decided_end(self, t: _Turn, kept: list[np.ndarray], emit: Callable[[Event], object], turn: int) -> bool:
        """The end_of_turn decision: judged at JUDGE_AT_MS of silence, then its silence ends the turn."""
        assert self.end_of_turn is not None
        self._hook_pause(t, kept)
        if t.state is not State.STOPPING or t.silent_run_ms < JUDGE_AT_MS:
            return False
        if not t.judged:
            t.judged = True
            self.end_of_turn.pause(np.concatenate(kept))
        needed_ms = self.end_of_turn.silence_needed_ms()
        if t.silent_run_ms < needed_ms:
            if not t.held and t.silent_run_ms >= HELD_CUE_MS:
                t.held = True
                emit(PauseHeld(turn=turn, silence_ms=t.silent_run_ms, wait_ms=needed_ms))
            return False
        self.ended_early = needed_ms < self.end_silence_ms
        return True

    def _ends_early(self, silent_run_ms: float) -> bool:
        """True when the short end silence has passed and the words so far make a finished turn."""
        if self.turn_finished is None or not self.short_end_silence_ms:
            return False
        return silent_run_ms >= self.short_end_silence_ms and self.turn_finished()

    @staticmethod
    def _audio_so_far(kept: list[np.ndarray], silent_run_ms: float) -> Audio:
        """The kept frames up to the last voiced one plus TAIL_MS: what _finish would return now."""
        drop = (int(silent_run_ms) - min(int(silent_run_ms), TAIL_MS)) // FRAME_MS
        frames = kept[: len(kept) - drop] if drop > 0 else kept
        return Audio(np.concatenate(frames).astype(np.int16), SPEECH_RATE_HZ)

    def _finish(self, t: _Turn, kept: list[np.ndarray], emit: Callable[[Event], object], turn: int) -> Utterance:
        """Build the utterance (pre-roll, speech, a short tail) and announce the end of speech."""
        detected = now_ms()
        audio = self._audio_so_far(kept, t.silent_run_ms) if kept else Audio.silence(0)
        emit(SpeechEnded(turn=turn, audio_ms=t.last_voiced_end_ms, speech_end_at_ms=t.last_voiced_at_ms))
        probability = self.end_of_turn.probability if self.end_of_turn is not None and t.judged else None
        tone = self.end_of_turn.tone() if self.end_of_turn is not None and t.judged else None
        self._last = (t, kept)
        return Utterance(
            audio=audio,
            start_audio_ms=t.start_ms,
            end_audio_ms=t.last_voiced_end_ms,
            speech_end_at_ms=t.last_voiced_at_ms,
            detected_at_ms=detected,
            end_detected_audio_ms=t.position_ms,
            turn_probability=probability,
            end_tone=tone.value if tone is not None else None,
        )


def _pause_hook_ms(end_silence_ms: int, short_end_silence_ms: int) -> int:
    """When on_pause fires: TAIL_MS with an adaptive end, else half the end silence (whole frames)."""
    if short_end_silence_ms:
        return TAIL_MS
    return max(TAIL_MS, (end_silence_ms // 2) // FRAME_MS * FRAME_MS)


async def _aclose(frames: object) -> None:
    """Finish a source's frame generator so it releases what it holds."""
    aclose = getattr(frames, "aclose", None)
    if aclose is not None:
        await aclose()
