"""`botson demo`: a whole recorded conversation through ears, brain, voice and the simulated body."""

from __future__ import annotations

import argparse
import asyncio
import json
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from botson.cli.common import (
    add_robot_options,
    config_from_args,
    describe_gesture,
    output_folder,
    timing_table,
)
from botson.cli.stop import run_stoppable


def register(subparsers: Any) -> None:
    """Add `botson demo`."""
    parser = subparsers.add_parser("demo", help="play recorded questions through the whole loop, offline")
    add_robot_options(parser)
    parser.add_argument("--out", help="folder for the reply WAV files (default: DATA_DIR/demo/replies)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo conversation and print (or --json) each turn."""
    turns = run_stoppable(_demo(args))  # SIGTERM: the record closes, the process exits 0
    if args.json:
        print(json.dumps({"turns": turns}, indent=2))
    return 0 if turns and all(t["reply"] or t.get("interrupted") for t in turns) else 1  # a cut reply may be ""


async def _demo(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Play each utterance into a fake mic and let the robot answer."""
    from botson.config import data_dir
    from botson.conversation import build_robot
    from botson.conversation.turns.full_duplex import FullDuplex
    from botson.demo import DEMO_UTTERANCES, ensure_utterances, utterance_audio
    from botson.ears.sources import FakeMic
    from botson.record.sqlite import Recorder
    from botson.voice.speakers import RecordingSpeaker

    config, profile = config_from_args(args)
    if config.ears.duplex == "half":  # the fake mic is echo-free: full duplex where the profile allows it
        config = replace(config, ears=replace(config.ears, duplex="auto"))
    out = output_folder(args.out or data_dir() / "demo" / "replies", "--out" if args.out else "reply folder")
    say = (lambda *_: None) if args.json else print
    say(f"Botson demo: profile {profile.name}, body {config.body.uri}; preparing the person's recordings...")
    wavs = ensure_utterances()
    mic = FakeMic(realtime=True, echo_free=True)
    recorder = Recorder(config.record.sqlite_path())
    robot = build_robot(config, profile, source=mic, speaker=RecordingSpeaker(realtime=True),
                        recorder=recorder, out_dir=out)
    await robot.start()
    await robot.new_conversation({"mode": "demo"})
    say(f"brain {robot.brain.backends[0].name}, voice {robot.tts.name}, body {robot.body.name}\n")
    turns: list[dict[str, Any]] = []
    try:
        for wav, said in zip(wavs, DEMO_UTTERANCES, strict=True):
            say(f"person (recorded): {said}")
            mic.play(utterance_audio(wav))
            result = await robot.hear_and_reply()
            if result is None:
                say("  Botson heard nothing.\n")
                continue
            turns.append(result.to_dict())
            say(_describe(result.to_dict()))
        if isinstance(robot.turn_taking, FullDuplex):
            turns += await _interruption(robot, mic, say)
    finally:
        await robot.close()
        recorder.close()
    say(f"Replies written to {out}/ ; turns logged in {config.record.sqlite_path()}")
    return turns


async def _interruption(robot: Any, mic: Any, say: Callable[[str], object]) -> list[dict[str, Any]]:
    """The person asks for a story and cuts into the reply; the robot stops and answers what they said over it."""
    from botson.demo import CUT_IN_AFTER_S, DEMO_INTERRUPTION, ensure_interruption, utterance_audio

    ask, cut_in = ensure_interruption()
    loop, scheduled = asyncio.get_running_loop(), list[asyncio.TimerHandle]()

    def talk_over(event: Any) -> None:
        if event.kind == "audio_started" and not scheduled:
            scheduled.append(loop.call_later(CUT_IN_AFTER_S, mic.play, utterance_audio(cut_in)))

    say(f"person (recorded): {DEMO_INTERRUPTION[0]}")
    robot.bus.listen(talk_over)
    mic.play(utterance_audio(ask))
    results = [await robot.hear_and_reply()]
    if scheduled:  # the words said over the reply (or just after it, if it was shorter) are the next turn
        say(f"person (recorded, over the reply): {DEMO_INTERRUPTION[1]}")
        results.append(await robot.hear_and_reply())
    turns = [r.to_dict() for r in results if r is not None]
    for turn in turns:
        cut = "  (the person talked over this reply: Botson stopped where it was)\n" if turn.get("interrupted") else ""
        say(_describe(turn).replace("\n  sentiment:", f"\n{cut}  sentiment:", 1))
    return turns


def _describe(turn: dict[str, Any]) -> str:
    """One turn for the terminal."""
    return (f"  transcript: {turn['transcript']}\n  Botson:     {turn['reply']}\n"
            f"  sentiment:  {turn['sentiment']}  gesture: {turn['gesture']} ({describe_gesture(turn['gesture'])})\n"
            f"  audio:      {turn['audio_path']}\n{timing_table(turn['timings_ms'])}\n")
