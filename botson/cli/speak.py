"""`botson speak "TEXT"`: say a text with a voice, sentence by sentence, to the speaker or a WAV file."""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson speak`."""
    parser = subparsers.add_parser("speak", help="say a text aloud or into a WAV file")
    parser.add_argument("text", help="what to say ('-' reads standard input)")
    parser.add_argument("--voice", help="piper, espeak, openai, or profile (default: voice.tts)")
    parser.add_argument("--profile", help="profile name or path (its voice and espeak settings)")
    parser.add_argument("--out", help="write the speech to this WAV file instead of playing it")
    parser.add_argument("--speaker", help="output device name or index (default: voice.speaker)")
    parser.add_argument("--json", action="store_true", help="print timings as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Speak, then print what was said and the time to first audio."""
    return asyncio.run(_speak(args))


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Dotted config overrides from the options."""
    pairs = {"voice.tts": args.voice, "voice.speaker": args.speaker, "profile": args.profile}
    return {key: value for key, value in pairs.items() if value is not None}


async def _speak(args: argparse.Namespace) -> int:
    """Build the voice from config and say the text."""
    from botson.config import load_config
    from botson.events import now_ms
    from botson.profile import load_profile
    from botson.voice.speakers import RecordingSpeaker, SoundDeviceSpeaker
    from botson.voice.speech import SentenceVoice
    from botson.voice.tts import make_tts

    text = sys.stdin.read() if args.text == "-" else args.text
    config = load_config(getattr(args, "config", None), _overrides(args))
    profile = load_profile(config.profile)
    load_start = now_ms()
    tts = make_tts(config.voice, profile)
    load_ms = now_ms() - load_start
    speaker = RecordingSpeaker(realtime=False) if args.out else SoundDeviceSpeaker(config.voice.speaker)
    report = await SentenceVoice(tts, speaker).say(text)
    speaker.close()
    if args.out and isinstance(speaker, RecordingSpeaker):
        speaker.save(args.out)
    _print(args, tts.name, load_ms, report)
    return 0


def _print(args: argparse.Namespace, voice: str, load_ms: float, report: Any) -> None:
    """The result as JSON or one readable line."""
    result = {
        "voice": voice, "sentences": len(report.sentences), "audio_ms": round(report.audio_ms),
        "first_audio_ms": None if report.first_audio_ms is None else round(report.first_audio_ms, 1),
        "synth_ms": [round(ms, 1) for ms in report.synth_ms], "load_ms": round(load_ms, 1),
        "out": args.out or "",
    }
    if args.json:
        print(json.dumps(result))
    elif not report.sentences:
        print("(nothing speakable in the text)")
    else:
        where = f" into {args.out}" if args.out else ""
        print(f"{voice}: {len(report.sentences)} sentence(s), {report.audio_ms / 1000:.1f} s of audio{where}; "
              f"first audio after {report.first_audio_ms:.0f} ms")
