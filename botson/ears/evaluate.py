"""Measure hearing on the synthetic test set: WER, end-of-speech delay, false cut-offs, recognition time.

For each condition (clean, 20 dB, 10 dB SNR) and each end silence, every
utterance is fed to the endpointer faster than real time. Reported per row:
  end_delay_ms    when the turn was declared over minus the true end of speech
  end_error_ms    where the last voiced frame was found minus the true end
  false_cutoffs   turns that ended inside an internal pause (the person was not done)
  wer             word error rate of the recogniser on the endpointed audio
  recognition_ms  time the recogniser took on the whole utterance
  eager_ready_ms  time from the end decision to the transcript with eager transcription,
                  modelled from recognition_ms: the pause snapshot starts pause_hook_ms (half
                  the end silence) after the last voiced frame, so it has the other half as head start
                  (use --realtime to measure it instead, at real speed)
With --adaptive SHORT,... each transcribed end silence also gets adaptive rows: the
turn ends after SHORT ms of silence when the eager pause transcript reads as a
finished turn. Faster than real time the endpointer waits for that transcript (as
if whisper were instant); end_delay_real_ms then puts whisper's own time back:
an early end comes no sooner than pause_hook_ms + recognition time.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from botson.config import EarsConfig
from botson.ears.metrics import percentile, wer
from botson.ears.testset import CONDITIONS, Item


@dataclass
class Trial:
    """One utterance through the endpointer (and maybe the recogniser)."""

    item: Item
    detected: bool
    end_delay_ms: float = 0.0
    end_error_ms: float = 0.0
    start_error_ms: float = 0.0
    cut_off: bool = False
    ended_early: bool = False
    real_delay_ms: float = 0.0
    exact_snapshot: bool = False
    text: str = ""
    recognition_ms: float | None = None
    ready_ms: float | None = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `botson eval ears`."""
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--dir", help="test set folder (default: $BOTSON_HOME/testsets/ears-v2; built if missing)")
    parser.add_argument("--end-silence-ms", default="300,500,600,700,800,1000",
                        help="end silences to sweep for endpointing, comma-separated")
    parser.add_argument("--transcribe-at", default="800,1000",
                        help="end silences at which to also run the recogniser (comma-separated, or 'none')")
    parser.add_argument("--conditions", default=",".join(CONDITIONS), help="conditions to run")
    parser.add_argument("--vad", choices=["webrtc", "energy"], default="webrtc")
    parser.add_argument("--stt", choices=["whisper", "google", "openai"], default="whisper", help="recogniser")
    parser.add_argument("--whisper-model", default="tiny.en", help="tiny.en, base, or a CTranslate2 folder")
    parser.add_argument("--whisper-window", choices=["short", "full"], default="short",
                        help="encode just the utterance, or faster-whisper's 30 s window")
    parser.add_argument("--limit", type=int, default=0, help="only the first N utterances")
    parser.add_argument("--realtime", action="store_true", help="play in real time and measure eager transcription")
    parser.add_argument("--turns", action="store_true",
                        help="measure the end-of-turn decision on the turn set instead (botson.ears.evaluate_turns)")
    parser.add_argument("--adaptive", default="none",
                        help="short end silences for adaptive-end rows at each --transcribe-at silence "
                             "(comma-separated, or 'none')")


def _ints(text: str) -> list[int]:
    """'300,500' → [300, 500]; 'none' → []."""
    return [] if text.strip() in ("", "none") else [int(v) for v in text.split(",")]


def run(args: argparse.Namespace) -> int:
    """Build (or reuse) the set, run every condition, print the table."""
    from botson.ears.testset import build

    if args.turns:
        from botson.ears.turns_report import run_turns

        return run_turns(args)

    folder, items = build(Path(args.dir) if args.dir else None)
    items = items[: args.limit] if args.limit else items
    results = asyncio.run(_evaluate(args, folder, items))
    print(json.dumps(results, indent=1) if args.json else _table(results, folder, len(items)))
    return 0


async def _evaluate(args: argparse.Namespace, folder: Path, items: list[Item]) -> list[dict[str, Any]]:
    """Every (condition, end silence) row."""
    config = EarsConfig(vad=args.vad, stt=args.stt, whisper_model=args.whisper_model,
                        whisper_short_input=args.whisper_window == "short", turn_engine="words")
    # --adaptive rows measure the words-only rule; the turn model's decision is measured by --turns.
    transcribe_at = _ints(args.transcribe_at)
    stt = _load_stt(config) if transcribe_at else None
    rows = []
    for condition in args.conditions.split(","):
        for silence_ms, short_ms in _settings(args, transcribe_at):
            with_stt = stt if silence_ms in transcribe_at else None
            trials = [await _trial(folder, item, condition, (silence_ms, short_ms), config, with_stt, args.realtime)
                      for item in items]
            rows.append(_summary(condition, silence_ms, trials, short_ms))
    return rows


def _settings(args: argparse.Namespace, transcribe_at: list[int]) -> list[tuple[int, int]]:
    """(end silence, short end silence or 0) of every row, fixed rows first."""
    fixed = [(ms, 0) for ms in sorted(set(_ints(args.end_silence_ms) + transcribe_at))]
    adaptive = [(ms, short) for ms in sorted(transcribe_at) for short in _ints(args.adaptive) if short < ms]
    return fixed + adaptive


def _load_stt(config: EarsConfig) -> Any:
    """The recogniser, warmed up so the first utterance's time is not a load time."""
    from botson.audio import Audio
    from botson.ears.stt import make_stt

    stt = make_stt(config)
    stt.transcribe(Audio.silence(1000))
    return stt


async def _trial(folder: Path, item: Item, condition: str, silences_ms: tuple[int, int], config: EarsConfig,
                 stt: Any, realtime: bool) -> Trial:
    """Endpoint one file (end silence, adaptive short silence or 0); transcribe when a recogniser is given."""
    from botson.ears.sources import WavSource

    silence_ms, short_ms = silences_ms
    source = WavSource(folder / item.files[condition], realtime=realtime)
    endpointer = _endpointer(config, silence_ms, short_ms)
    snapshots: list[int] = []
    endpointer.on_pause = lambda audio: snapshots.append(len(audio.samples))
    timed = _Timed(stt) if stt is not None else None
    eager = _eager(timed, endpointer, not realtime) if (timed and (realtime or short_ms)) else None
    utterance = await endpointer.listen(source, lambda _event: None)
    if utterance is None:
        return Trial(item, detected=False)
    trial = Trial(
        item, detected=True, end_delay_ms=source.position_ms - item.speech_end_ms,
        end_error_ms=utterance.end_audio_ms - item.speech_end_ms,
        start_error_ms=utterance.start_audio_ms - item.speech_start_ms,
        cut_off=utterance.end_audio_ms < item.phrases_ms[-1][0], ended_early=endpointer.ended_early,
        exact_snapshot=bool(snapshots) and snapshots[-1] == len(utterance.audio.samples),
    )
    trial.real_delay_ms = _real_delay_ms(trial, endpointer, timed, len(utterance.audio.samples), realtime)
    if stt is not None:
        await _recognise(trial, eager or stt, utterance, silence_ms - endpointer.pause_hook_ms,
                         realtime and eager is not None)
    return trial


class _Timed:
    """A recogniser that remembers how long each audio length took (ms), for the adaptive end's real delay."""

    def __init__(self, stt: Any) -> None:
        self.stt = stt
        self.name = stt.name
        self.took_ms: dict[int, float] = {}

    def transcribe(self, audio: Any) -> str:
        """Transcribe and time it."""
        from botson.events import now_ms

        start = now_ms()
        text: str = self.stt.transcribe(audio)
        self.took_ms[len(audio.samples)] = now_ms() - start
        return text


def _real_delay_ms(trial: Trial, endpointer: Any, timed: _Timed | None, samples: int, realtime: bool) -> float:
    """The end delay with whisper's time put back: an early end waits for the pause transcript."""
    if realtime or not trial.ended_early or timed is None or samples not in timed.took_ms:
        return trial.end_delay_ms
    silence_ms = trial.end_delay_ms - trial.end_error_ms
    ready_ms = endpointer.pause_hook_ms + timed.took_ms[samples]
    return trial.end_error_ms + min(float(endpointer.end_silence_ms), max(silence_ms, ready_ms))


def _endpointer(config: EarsConfig, silence_ms: int, short_ms: int = 0) -> Any:
    """The endpointer under test."""
    from botson.ears import make_endpointer

    return make_endpointer(EarsConfig(**{**config.__dict__, "end_silence_ms": silence_ms}), silence_ms, short_ms)


def _eager(stt: Any, endpointer: Any, wait_for_text: bool = False) -> Any:
    """An eager transcriber on the endpointer (keeps the measuring hook too)."""
    from botson.ears.eager import EagerTranscriber

    measuring = endpointer.on_pause
    eager = EagerTranscriber(stt, wait_for_text=wait_for_text).attach(endpointer)

    def both(audio: Any) -> None:
        measuring(audio)
        eager.on_pause(audio)

    endpointer.on_pause = both
    return eager


async def _recognise(trial: Trial, stt: Any, utterance: Any, head_start_ms: float, measured: bool) -> None:
    """Transcribe; record recognition time and the (modelled or measured) eager ready time."""
    from botson.events import now_ms

    start = now_ms()
    trial.text = await asyncio.to_thread(stt.transcribe, utterance.audio)
    trial.recognition_ms = now_ms() - start
    if measured:
        trial.ready_ms = trial.recognition_ms
    elif trial.exact_snapshot:
        trial.ready_ms = max(0.0, trial.recognition_ms - head_start_ms)
    else:
        trial.ready_ms = trial.recognition_ms


def _stats(values: list[float]) -> dict[str, float | None]:
    """Median and p95, rounded."""
    median = statistics.median(values) if values else None
    p95 = percentile(values, 95)
    return {"median": None if median is None else round(median, 1), "p95": None if p95 is None else round(p95, 1)}


def _summary(condition: str, silence_ms: int, trials: list[Trial], short_ms: int = 0) -> dict[str, Any]:
    """One row of the report (short_ms: the adaptive end's short silence, 0 for a fixed end)."""
    heard = [t for t in trials if t.detected]
    transcribed = [t for t in heard if t.recognition_ms is not None]
    multi = [t for t in heard if len(t.item.phrases_ms) > 1]
    row: dict[str, Any] = {
        "condition": condition, "end_silence_ms": silence_ms, "utterances": len(trials),
        "detected": len(heard), "false_cutoffs": sum(t.cut_off for t in heard), "with_pauses": len(multi),
        "end_delay_ms": _stats([t.end_delay_ms for t in heard]),
        "end_error_ms": _stats([t.end_error_ms for t in heard]),
        "start_error_ms": _stats([t.start_error_ms for t in heard]),
    }
    if short_ms:
        row["short_end_silence_ms"] = short_ms
        row["ended_early"] = sum(t.ended_early for t in heard)
        row["end_delay_real_ms"] = _stats([t.real_delay_ms for t in heard])
    if transcribed:
        pairs = [(t.item.text, t.text) for t in transcribed] + [(t.item.text, "") for t in trials if not t.detected]
        row["wer"] = round(wer(pairs), 3)
        row["recognition_ms"] = _stats([t.recognition_ms for t in transcribed if t.recognition_ms is not None])
        row["eager_ready_ms"] = _stats([t.ready_ms for t in transcribed if t.ready_ms is not None])
    return row


def _fmt(stats: dict[str, float | None] | None) -> str:
    """'median / p95' or '-'."""
    if not stats or stats["median"] is None:
        return "-"
    return f"{stats['median']:.0f} / {stats['p95']:.0f}"


def _table(rows: list[dict[str, Any]], folder: Path, count: int) -> str:
    """A readable table, one row per condition and end silence."""
    head = (f"hearing test set: {count} utterances from {folder}\n"
            f"{'condition':<9} {'silence':>7} {'heard':>6} {'cut-offs':>9} {'end delay ms':>14} "
            f"{'WER':>6} {'recognition ms':>15} {'eager ready ms':>15} {'adaptive: early, real delay':>28}")
    lines = [head, "             (delays and times: median / p95)"]
    for r in rows:
        wer_text = f"{100 * r['wer']:.1f}%" if "wer" in r else "-"
        silence = f"{r['short_end_silence_ms']}/{r['end_silence_ms']}" if "short_end_silence_ms" in r \
            else str(r["end_silence_ms"])
        adaptive = f"{r['ended_early']:>3}  {_fmt(r['end_delay_real_ms'])}" if "ended_early" in r else "-"
        lines.append(
            f"{r['condition']:<9} {silence:>7} {r['detected']:>3}/{r['utterances']:<2} "
            f"{r['false_cutoffs']:>4}/{r['with_pauses']:<4} {_fmt(r['end_delay_ms']):>14} {wer_text:>6} "
            f"{_fmt(r.get('recognition_ms')):>15} {_fmt(r.get('eager_ready_ms')):>15} {adaptive:>28}")
    return "\n".join(lines)
