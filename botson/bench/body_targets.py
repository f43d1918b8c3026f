"""Measure the body's targets from issue 15: the gesture's end against the audio's, and the OLED face's cost.

    python -m botson.bench.body_targets gap [--body firmware-sim://]   # gesture end - audio end, ms, timed off/on
    python -m botson.bench.body_targets oled    # OLED face frames/s and % of one core (luma's dummy device)
    python -m botson.bench.body_targets screen  # the same for the full-screen face at 800x480

Real engines (espeak, the simulated body at real time, a speaker paced in real
time); medians over 3 seeds or runs. Share the machine with nothing else for
numbers you mean to publish.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import resource
import statistics
import tempfile
import time
from pathlib import Path

REPLIES = {
    "short+dance": '{"Sentiment": "dance", "Response": "Yes!"}',
    "short+sad": '{"Sentiment": "sad", "Response": "Oh no, I am sorry."}',
    "long+greeting": '{"Sentiment": "greeting", "Response": "Hello there, my friend. It is good to see you again '
                     'today. I hope the trip was easy. Tell me all about it."}',
}


async def gap_ms(raw: str, timed: bool, seed: int, body_uri: str = "sim://") -> float:
    """One reply on a body (sim:// or firmware-sim://): the last GestureDone minus the last AudioEnded, ms."""
    from botson.body.factory import make_body
    from botson.brain.brain import Brain
    from botson.brain.scripted import ScriptedBackend
    from botson.config import BodyConfig, Config, VoiceConfig
    from botson.conversation import Robot
    from botson.events import AudioEnded, EventBus, GestureDone
    from botson.profile import load_profile
    from botson.voice.speakers import RecordingSpeaker
    from botson.voice.tts import make_tts

    bus = EventBus()
    events: list[object] = []
    bus.listen(events.append)
    profile = load_profile("botson")
    config = dataclasses.replace(Config(), body=BodyConfig(timed_to_speech=timed, seed=seed))
    robot = Robot(config, profile, Brain(profile, [ScriptedBackend().say(raw)]),
                  make_tts(VoiceConfig(tts="espeak"), load_profile("paper")), RecordingSpeaker(realtime=True),
                  make_body(body_uri, bus, seed), bus, out_dir=Path(tempfile.mkdtemp()))
    await robot.start()
    await robot.reply_to_text("x")
    await robot.close()
    audio_end = max(e.at_ms for e in events if isinstance(e, AudioEnded))
    return max(e.at_ms for e in events if isinstance(e, GestureDone)) - audio_end


async def measure_gap(body_uri: str) -> None:
    """Print the gap for each reply, timed_to_speech off and on."""
    for timed in (False, True):
        for name, raw in REPLIES.items():
            gaps = [await gap_ms(raw, timed, seed, body_uri) for seed in (1, 2, 3)]
            print(f"{body_uri} timed_to_speech={timed} {name}: gesture end - audio end {[round(g) for g in gaps]} ms, "
                  f"median {statistics.median(gaps):.0f}")


async def face_run(fps: float, size: tuple[int, int] = (128, 64), mode: str = "1",
                   seconds: float = 5.0) -> tuple[float, float]:
    """(frames/s, % of one core) of the face on luma's dummy device of `size` and `mode` while speaking."""
    from luma.core.device import dummy

    from botson.events import AudioStarted, EventBus, SentimentKnown
    from botson.face.display import DisplayFace

    bus = EventBus()
    face = DisplayFace(bus, dummy(width=size[0], height=size[1], mode=mode), fps=fps)
    bus.emit(SentimentKnown(sentiment="happy"))
    bus.emit(AudioStarted(text="x"))
    before, started = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
    await face.start()
    await asyncio.sleep(seconds)
    await face.close()
    after, wall_s = resource.getrusage(resource.RUSAGE_SELF), time.monotonic() - started
    cpu_s = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return face.frames() / wall_s, 100 * cpu_s / wall_s


async def measure_face(what: str) -> None:
    """Print the OLED's (128x64, one bit) or the screen's (800x480, colour) face rate and CPU, medians of 3 runs."""
    size, mode = ((128, 64), "1") if what == "oled" else ((800, 480), "RGB")
    for fps in (15.0, 30.0):
        rows = [await face_run(fps, size, mode) for _ in range(3)]
        print(f"{what} face {size[0]}x{size[1]} at {fps:g} fps: {statistics.median(r[0] for r in rows):.1f} frames/s, "
              f"{statistics.median(r[1] for r in rows):.1f} % of one core (dummy device: drawing only, no display write)")


def main() -> int:
    """gap | oled | screen."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("gap", "oled", "screen"))
    parser.add_argument("--body", default="sim://", help="gap: the body, sim:// or firmware-sim:// (simavr)")
    args = parser.parse_args()
    asyncio.run(measure_gap(args.body) if args.what == "gap" else measure_face(args.what))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
