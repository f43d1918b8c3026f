"""Splits as the person hears them: turn-set items through the real half-duplex loop, take-back off and on.

`botson eval ears --turns` counts where the ears end a turn; this counts what a
person hears. Each item of the turn set is spoken into a fake sound device on the
wall clock (the person goes on whether or not the robot reads the mic), and the
whole robot answers it: webrtc VAD, the end-of-turn decision, eager whisper, the
speculative reply, the reference model (250 ms to first token, 60 tokens/s), piper,
the simulated body. Per item and mode (the end's take-back off, then on, back to back):

- a paused item is **heard split** when the robot's voice started before the person
  finished the sentence, or the transcript it answered lacks the sentence's last words;
- a finished item gives the end-of-turn delay (the last decision after the last word,
  wall clock) and voice-to-voice; a wait is a delay of 1.1 s or more;
- `taken_back` counts the ends taken back (on a finished item: a false one).

    python -m botson.conversation.heard_turns --condition snr20 --finished-every 3 --json
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import statistics
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from botson.audio import read_wav
from botson.ears.testset import Item
from botson.events import Event, now_ms

LAST_WORDS = 2
"""The sentence's last words, one of which the answered transcript must hold."""
WAIT_MS = 1100.0


@dataclass
class Heard:
    """One item, one mode."""

    id: str
    mode: str
    paused: bool
    transcript: str
    voice_before_end: bool = False
    first_half_only: bool = False
    taken_back: int = 0
    end_delay_ms: float | None = None
    voice_to_voice_ms: float | None = None

    @property
    def split(self) -> bool:
        """What the person hears as being cut off."""
        return self.paused and (self.voice_before_end or self.first_half_only)


def _words(text: str) -> list[str]:
    return re.findall(r"[a-z']+", text.lower())


def first_half_only(item: Item, transcript: str) -> bool:
    """The transcript lacks the sentence's last words and is shorter than the words before the pause and half
    the rest (estimated from the phrases' lengths): Whisper misspelling the last word is not a split."""
    said, heard = _words(item.text), _words(transcript)
    if set(said[-LAST_WORDS:]) & set(heard):
        return False
    if len(item.phrases_ms) < 2:
        return not heard
    (start0, end0), (start1, end1) = item.phrases_ms[0], item.phrases_ms[-1]
    head = round(len(said) * (end0 - start0) / ((end0 - start0) + (end1 - start1)))
    return len(heard) < head + (len(said) - head + 1) // 2


async def hear_one(robot: Any, fake: Any, mic: Any, item: Item, audio: Any, mode: str) -> Heard:
    """Speak the item into the mic, let the robot answer one turn, read what the person heard."""
    events: list[Event] = []
    robot.bus.listen(events.append)
    await robot.new_conversation({"mode": "heard"})
    start_ms = now_ms() + 10.0  # the fake stream takes the audio at its next 20 ms block
    fake.speak_into(audio)
    result = await robot.hear_and_reply()
    robot.bus._listeners.remove(events.append)
    speech_end_ms = start_ms + item.phrases_ms[-1][1]
    voice = [e.at_ms for e in events if e.kind == "audio_started"]
    ends = [e.at_ms for e in events if e.kind == "speech_ended"]
    transcript = result.transcript if result else ""
    heard = Heard(item.id, mode, len(item.phrases_ms) > 1, transcript,
                  taken_back=sum(e.kind == "end_taken_back" for e in events))
    heard.voice_before_end = bool(voice) and voice[0] < speech_end_ms
    heard.first_half_only = first_half_only(item, transcript)
    if ends:
        heard.end_delay_ms = round(ends[-1] - speech_end_ms, 1)
    if voice:
        heard.voice_to_voice_ms = round(voice[0] - speech_end_ms, 1)
    await _drain(mic, start_ms + item.duration_ms)
    return heard


async def _drain(mic: Any, until_ms: float) -> None:
    """Wait for the item's audio to be over, then read the mic up to now (nothing carries into the next item)."""
    await asyncio.sleep(max(0.0, (until_ms - now_ms()) / 1000.0) + 0.1)
    frames = mic.frames()
    try:
        async for _frame in frames:
            if mic.frame_start_ms > now_ms() - 60.0:
                return
    finally:
        await frames.aclose()


def summary(rows: list[Heard], mode: str) -> dict[str, Any]:
    """Heard splits on paused items; delays, waits and false take-backs on finished ones."""
    paused = [r for r in rows if r.mode == mode and r.paused]
    finished = [r for r in rows if r.mode == mode and not r.paused]
    delays = [r.end_delay_ms for r in finished if r.end_delay_ms is not None]
    v2v = [r.voice_to_voice_ms for r in finished if r.voice_to_voice_ms is not None]
    return {"paused": len(paused), "heard_split": sum(r.split for r in paused),
            "voice_before_end": sum(r.voice_before_end for r in paused),
            "first_half_only": sum(r.first_half_only for r in paused),
            "taken_back_on_paused": sum(r.taken_back > 0 for r in paused),
            "finished": len(finished), "finished_waits": sum(d >= WAIT_MS for d in delays),
            "finished_taken_back": sum(r.taken_back > 0 for r in finished),
            "finished_wrong_transcript": sum(r.first_half_only for r in finished),
            "end_delay_median_ms": statistics.median(delays) if delays else None,
            "voice_to_voice_median_ms": statistics.median(v2v) if v2v else None}


def choose_items(args: argparse.Namespace) -> tuple[Path, list[Item]]:
    """The turn set's folder and the items asked for: the paused ones (--paused-filter), every Nth finished one
    (--finished-every), at most --limit."""
    from botson.ears.turnset import build

    folder, items = build(Path(args.dir) if args.dir else None)
    finished = [i for i in items if len(i.phrases_ms) == 1][:: args.finished_every] if args.finished_every else []
    chosen = [i for i in items if len(i.phrases_ms) > 1 and args.paused_filter in i.id] + finished
    return folder, chosen[: args.limit] if args.limit else chosen


async def run(args: argparse.Namespace) -> dict[str, Any]:
    """Build the robot once on a fake sound device and the reference model; every item in every mode."""
    from botson.bench.brains import bench_config, make_bench_brain
    from botson.bench.reference_server import ReferenceServer
    from botson.config import load_config
    from botson.conversation import build_robot
    from botson.conversation.turns.half_duplex import can_take_back
    from botson.ears.fake_sounddevice import FakeSoundDevice
    from botson.ears.sources import SoundDeviceMic
    from botson.profile import load_profile
    from botson.voice.speakers import RecordingSpeaker

    folder, chosen = choose_items(args)
    server = ReferenceServer(250.0, 60.0).start()
    fake = FakeSoundDevice()
    fake.add_device("mic", inputs=1, rates_hz=(16000,), default_rate_hz=16000)
    mic = SoundDeviceMic("default", backend=fake)
    config = bench_config(load_config(None), "reference", server.base_url)
    if args.policy:
        config = replace(config, ears=replace(config.ears, **json.loads(args.policy)))
    profile = load_profile(config.profile)
    robot = build_robot(config, profile, source=mic, speaker=RecordingSpeaker(realtime=False),
                        brain=make_bench_brain(config, profile))
    rows: list[Heard] = []
    try:
        await robot.start()
        take_back = can_take_back(robot)
        for item in chosen:
            audio = read_wav(folder / item.files[args.condition])
            for mode in args.modes.split(","):
                robot.turn_taking.take_back = take_back if mode == "on" else None  # type: ignore[attr-defined]
                rows.append(await hear_one(robot, fake, mic, item, audio, mode))
    finally:
        await robot.close()
        server.stop()
    return {"condition": args.condition, "items": len(chosen),
            "summary": {mode: summary(rows, mode) for mode in args.modes.split(",")},
            "rows": [asdict(r) | {"split": r.split} for r in rows]}


def item_parser(description: str, condition: str) -> argparse.ArgumentParser:
    """The options that choose the turn-set items (shared with heard_duplex): folder, condition, filter, limit."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--dir", default="", help="turn set folder (default: $BOTSON_HOME/testsets/turns-v4)")
    parser.add_argument("--condition", default=condition, choices=("clean", "snr20", "snr10"))
    parser.add_argument("--paused-filter", default="", help="only paused items whose id holds this")
    parser.add_argument("--finished-every", type=int, default=3, help="every Nth finished item (0: none)")
    parser.add_argument("--limit", type=int, default=0)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Command line: the items chosen, both modes, a JSON report."""
    parser = item_parser(__doc__.splitlines()[0], "snr20")
    parser.add_argument("--modes", default="off,on", help="take-back off, on, or both (the order they run)")
    parser.add_argument("--policy", default="", help='ears config overrides as JSON, e.g. {"pause_quiet_db": 0}')
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    report = asyncio.run(run(args))
    print(json.dumps(report, indent=1) if args.json else json.dumps(report["summary"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
