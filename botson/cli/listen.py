"""`botson listen`: hear one utterance (or every one) from the mic or a WAV file and print the transcript."""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import json
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson listen`."""
    parser = subparsers.add_parser("listen", help="transcribe speech from the microphone or a WAV file")
    parser.add_argument("--wav", help="read this WAV file instead of the microphone")
    parser.add_argument("--json", action="store_true", help="print one JSON object per utterance")
    parser.add_argument("--all", action="store_true", help="every utterance in the WAV, not just the first")
    parser.add_argument("--realtime", action="store_true", help="play the WAV at real speed (honest timing)")
    parser.add_argument("--stt", choices=["whisper", "google", "openai"], help="recogniser (default: ears.stt)")
    parser.add_argument("--vad", choices=["webrtc", "energy"], help="voice detector (default: ears.vad)")
    parser.add_argument("--end-silence-ms", type=int, help="silence that ends a turn (default: the profile's)")
    parser.add_argument("--mic", help="input device name or index (default: ears.mic)")
    parser.add_argument("--profile", help="profile name or path (its end silence is used)")
    parser.add_argument("--reference", help="with --wav: a WAV of what the robot was playing (same start), "
                        "whose echo is cancelled")
    parser.add_argument("--list-devices", action="store_true", help="list input devices and exit")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Listen and print; 0 when speech was heard, 1 when none was."""
    if args.list_devices:
        return _list_devices()
    return asyncio.run(_listen(args))


def _list_devices() -> int:
    """Print the input devices sounddevice sees."""
    from botson.devices import list_input_devices

    devices = list_input_devices()
    for dev in devices:
        print(f"{dev['index']:>3}  {dev['name']}  ({dev['channels']} ch, {dev['default_rate_hz']} Hz)")
    if not devices:
        print("no input devices found")
    return 0


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Dotted config overrides from the options."""
    pairs = {"ears.stt": args.stt, "ears.vad": args.vad, "ears.end_silence_ms": args.end_silence_ms,
             "ears.mic": args.mic, "profile": args.profile}
    return {key: value for key, value in pairs.items() if value is not None}


async def _listen(args: argparse.Namespace) -> int:
    """Build the ears, then hear one utterance or all of them."""
    from botson.config import load_config
    from botson.ears import make_hearing
    from botson.ears.sources import WavSource
    from botson.profile import load_profile

    config = load_config(getattr(args, "config", None), _overrides(args))
    profile = load_profile(config.profile)
    source = WavSource(args.wav, realtime=args.realtime) if args.wav else None
    ears = config.ears
    fast = bool(args.wav and not args.realtime)
    if fast and not (profile.short_end_silence_ms and ears.turn_engine == "model"):
        ears = dataclasses.replace(ears, eager_transcribe=False)  # no pauses in real time: nothing to gain
    hearing = make_hearing(ears, profile.end_silence_ms, source=source,
                           short_end_silence_ms=profile.short_end_silence_ms, reference=_reference(args))
    if fast:
        _as_if_instant(hearing)
    heard = 0
    try:
        while True:
            result = await _one_utterance(hearing)
            if result is None:
                break
            if args.reference and not result["transcript"].strip():
                continue  # the canceller's residue of the robot's voice: no words, no utterance
            heard += 1
            _print(result, args.json)
            if not (args.all and args.wav):
                break
    finally:
        hearing.source.close()
    if not heard:
        _print({"transcript": "", "no_speech": True}, args.json)
    return 0 if heard else 1


def _as_if_instant(hearing: Any) -> None:
    """Faster than real time, the end-of-turn decision waits for the turn model and the pause transcript."""
    if hearing.endpointer.end_of_turn is not None:
        hearing.endpointer.end_of_turn.wait = True
    if hasattr(hearing.stt, "wait_for_text"):
        hearing.stt.wait_for_text = True


async def _one_utterance(hearing: Any) -> dict[str, Any] | None:
    """Endpoint, then transcribe in a thread; timings from the same clock as the events."""
    from botson.events import now_ms

    utterance = await hearing.endpointer.listen(hearing.source, lambda _event: None)
    if utterance is None:
        return None
    started = now_ms()
    text = await asyncio.to_thread(hearing.stt.transcribe, utterance.audio)
    ready = now_ms()
    return {
        "transcript": text,
        "speech_start_ms": round(utterance.start_audio_ms),
        "speech_end_ms": round(utterance.end_audio_ms),
        "end_detected_ms": round(utterance.end_detected_audio_ms),
        "turn_probability": None if utterance.turn_probability is None else round(utterance.turn_probability, 3),
        "end_tone": utterance.end_tone,
        "recognition_ms": round(ready - started, 1),
        "ready_after_speech_end_ms": round(ready - utterance.speech_end_at_ms, 1),
        "stt": hearing.stt.name,
    }


def _reference(args: argparse.Namespace) -> Any:
    """The --reference WAV as an echo reference on the recording's clock (it starts with it), or None."""
    if not args.reference:
        return None
    if not args.wav:
        from botson.errors import ConfigError

        raise ConfigError("--reference needs --wav (the recording whose echo it cancels)")
    from botson.audio import read_wav
    from botson.ears.echo_reference import EchoReference

    reference = EchoReference()
    reference.write_audio(read_wav(args.reference), at_ms=0.0)
    return reference


def _print(result: dict[str, Any], as_json: bool) -> None:
    """One result as JSON or as a readable line."""
    if as_json:
        print(json.dumps(result))
    elif result.get("no_speech"):
        print("(no speech heard)")
    else:
        print(f"[{result['speech_start_ms']}-{result['speech_end_ms']} ms, recognised in "
              f"{result['recognition_ms']:.0f} ms] {result['transcript']}")
