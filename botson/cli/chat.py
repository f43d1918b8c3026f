"""`botson chat`: talk to Botson by typing; the gesture is shown in words."""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from typing import Any

from botson.cli.common import add_robot_options, config_from_args, describe_gesture, output_folder
from botson.cli.stop import run_stoppable


def register(subparsers: Any) -> None:
    """Add `botson chat`."""
    parser = subparsers.add_parser("chat", help="text conversation in the terminal (one utterance per line)")
    add_robot_options(parser)
    parser.add_argument("--out", help="folder for the reply WAV files (default: none written)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the chat until end of input or 'quit'."""
    return run_stoppable(_chat(args))


async def _chat(args: argparse.Namespace) -> int:
    """Build a text-only robot and loop over lines of input."""
    from botson.conversation import build_robot
    from botson.record.sqlite import Recorder
    from botson.voice.speakers import RecordingSpeaker

    config, profile = config_from_args(args)
    interactive = sys.stdin.isatty() and not args.json
    recorder = Recorder(config.record.sqlite_path())
    robot = build_robot(config, profile, speaker=RecordingSpeaker(realtime=False), recorder=recorder,
                        with_ears=False, out_dir=output_folder(args.out) if args.out else None)
    await robot.start()
    await robot.new_conversation({"mode": "chat"})
    if interactive:
        print(f"Botson ({profile.name} profile, {robot.brain.backends[0].name}). Type 'quit' to leave.")
    try:
        while (line := await _read_line("you> " if interactive else "")) is not None:
            text = line.strip()
            if text.lower() in ("quit", "exit", "bye!"):
                break
            if not text:
                continue
            result = await robot.reply_to_text(text)
            if args.json:
                print(json.dumps(result.to_dict()), flush=True)
            else:
                print(f"Botson [{result.sentiment}; {describe_gesture(result.gesture)}]: {result.reply}", flush=True)
    finally:
        await robot.close()
        recorder.close()
    return 0


async def _read_line(prompt: str) -> str | None:
    """One line from stdin without blocking the event loop; None at end of input."""
    if prompt:
        print(prompt, end="", flush=True)
    line = await asyncio.to_thread(sys.stdin.readline)
    return line if line else None
