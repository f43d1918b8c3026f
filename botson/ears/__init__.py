"""The ears: audio sources, the endpointer that hears the end of a turn, and speech-to-text."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

from botson.config import EarsConfig
from botson.ears.base import AudioSource, SpeechToText
from botson.ears.echo_reference import EchoReference
from botson.ears.endpoint import Endpointer

if TYPE_CHECKING:
    from botson.ears.end_of_turn import EndOfTurn

ONEDNN_CACHE_PRIMITIVES = "16"
"""oneDNN (in CTranslate2 on x86) keeps every compiled primitive, per input shape, up to 1,024 of them.
Whisper's short windows give each utterance its own shape, so a hands-free robot grew by about 0.5 MB an
utterance (50-90 MB in a 10-minute noise soak); 16 keeps the recent ones (flat at +16 MB). A value already
set in the environment wins. The Pi's aarch64 CTranslate2 has no oneDNN."""
os.environ.setdefault("ONEDNN_PRIMITIVE_CACHE_CAPACITY", ONEDNN_CACHE_PRIMITIVES)


def make_source(config: EarsConfig, wav: str | None = None, realtime: bool = True) -> AudioSource:
    """A WAV source when wav is given, else the microphone named by ears.mic."""
    from botson.ears.sources import SoundDeviceMic, WavSource

    if wav:
        return WavSource(wav, realtime=realtime)
    return SoundDeviceMic(config.mic)


def make_endpointer(config: EarsConfig, end_silence_ms: int, short_end_silence_ms: int = 0) -> Endpointer:
    """The endpointer from the ears section; the given silences are used where the ears' own are 0."""
    from botson.ears.vad import make_vad

    endpointer = Endpointer(
        make_vad(config), end_silence_ms=config.end_silence_ms or end_silence_ms,
        min_speech_ms=config.min_speech_ms, max_utterance_ms=config.max_utterance_ms,
        no_speech_timeout_ms=config.no_speech_timeout_ms, pre_roll_ms=config.pre_roll_ms,
        short_end_silence_ms=adaptive_short_ms(config, short_end_silence_ms),
    )
    if endpointer.short_end_silence_ms and config.turn_engine == "model":
        endpointer.end_of_turn = make_end_of_turn(config, endpointer)
        endpointer.hook_pauses_early(config.pause_snapshot_ms)
    return endpointer


def make_end_of_turn(config: EarsConfig, endpointer: Endpointer, wait: bool = False) -> EndOfTurn:
    """The turn model's decision: the endpointer's short silence when finished, 1.2 s when unsure, 2 s when not."""
    from botson.ears.end_of_turn import UNSURE_SILENCE_MS, EndOfTurn, TurnPolicy
    from botson.ears.turn import make_turn_engine

    unsure_ms = config.unsure_end_silence_ms or max(endpointer.end_silence_ms, UNSURE_SILENCE_MS)
    policy = TurnPolicy(min_silence_ms=endpointer.short_end_silence_ms, end_silence_ms=unsure_ms,
                        max_silence_ms=max(config.max_end_silence_ms, unsure_ms), end_mark_min_p=config.end_mark_min_p,
                        sure_mark_p=config.sure_mark_p)
    return EndOfTurn(make_turn_engine(config.turn_engine), policy, wait=wait)


def adaptive_short_ms(config: EarsConfig, short_end_silence_ms: int) -> int:
    """The short end silence of the adaptive end, or 0 when it is off (or eager transcription is)."""
    if not (config.adaptive_end and config.eager_transcribe):
        return 0
    return config.short_end_silence_ms or short_end_silence_ms


@dataclass
class Hearing:
    """A source, an endpointer and a recogniser wired together (eager transcription linked in).

    With an echo canceller and a reference the source is an EchoCancelledSource and
    full_duplex is True: the turn loop may leave the mic open while Botson speaks.
    Otherwise full_duplex is False (half-duplex: mute the mic while speaking)."""

    source: AudioSource
    endpointer: Endpointer
    stt: SpeechToText
    reference: EchoReference | None = None

    @property
    def full_duplex(self) -> bool:
        """True while the robot's echo is being cancelled (and its reference is on time)."""
        return bool(getattr(self.source, "full_duplex", False))


def make_hearing(config: EarsConfig, end_silence_ms: int, source: AudioSource | None = None,
                 wav: str | None = None, stt: SpeechToText | None = None,
                 short_end_silence_ms: int = 0, reference: EchoReference | None = None,
                 duplex: bool = False) -> Hearing:
    """Everything the ears need, from config: the endpointer feeds pauses to the eager transcriber.

    reference: what the speaker plays (give the same one to the speaker); with it and
    ears.echo_cancel the source's frames have the robot's echo removed. duplex: the caller
    wants full duplex, so a missing reference is reported too."""
    from botson.ears.eager import EagerTranscriber
    from botson.ears.stt import make_stt

    endpointer = make_endpointer(config, end_silence_ms, short_end_silence_ms)
    policy = getattr(endpointer.end_of_turn, "policy", None)
    recogniser = stt or make_stt(config, score_end_mark=policy is not None and policy.reads_end_mark())
    if config.eager_transcribe:
        recogniser = EagerTranscriber(recogniser).attach(endpointer)
    heard = source or make_source(config, wav)
    if reference is not None or duplex:
        heard = with_echo_cancel(config, heard, reference)
    return Hearing(heard, endpointer, recogniser, reference)


def with_echo_cancel(config: EarsConfig, source: AudioSource, reference: EchoReference | None) -> AudioSource:
    """The source behind the configured echo canceller, or the source alone (said once, in one line)."""
    from botson.ears.echo import (
        EchoCancelledSource,
        echo_canceller,
        half_duplex_notice,
        words_canceller,
    )

    canceller, reason = echo_canceller(config.echo_cancel)
    if canceller is not None and reference is None:
        reason = "no echo reference (the speaker's output is not available to the ears)"
    if canceller is None or reference is None:
        say_once(half_duplex_notice(reason))
        return source
    words, note = words_canceller(config.echo_cancel)
    if note:
        say_once(f"botson: {note}")
    return EchoCancelledSource(source, canceller, reference, on_fallback=lambda why: say_once(half_duplex_notice(why)),
                               words=words)


_SAID: set[str] = set()


def say_once(line: str) -> None:
    """Print a notice to stderr the first time it comes up in this process."""
    if line not in _SAID:
        _SAID.add(line)
        print(line, file=sys.stderr)
