"""`botson sim`: the whole robot with a simulated body, watched and driven from the web page."""

from __future__ import annotations

import argparse
from typing import Any

from botson.cli.stop import run_stoppable


def register(subparsers: Any) -> None:
    """Add `botson sim`."""
    parser = subparsers.add_parser("sim", help="simulated robot on a local web page (no hardware needed)")
    parser.add_argument("--profile", help="profile name (botson, paper) or path to a profile .toml")
    parser.add_argument("--model", help="brain model: embedded, openai:gpt-4o, ...")
    parser.add_argument("--host", help="address to serve on (default web.host, 127.0.0.1); others need a token")
    parser.add_argument("--port", type=int, help="port to serve on (default web.port, 8765; 0 picks a free one)")
    parser.add_argument("--no-open", action="store_true", help="don't open a browser")
    parser.add_argument("--out", help="folder for the reply WAV files (default: DATA_DIR/sim/replies)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the simulated robot, serve its page, and run until Ctrl-C."""
    from botson.cli.common import config_from_args

    forced: dict[str, Any] = {"body.uri": "sim://"}
    if args.port is not None:
        forced["web.port"] = args.port  # validated like web.port
    config, profile = config_from_args(args, **forced)
    run_stoppable(_sim(args, config, profile))
    return 0


def has_microphone(spec: str) -> bool:
    """True when an input device matching ears.mic is present."""
    from botson.devices import find_audio_device

    return find_audio_device(spec, "input") is not None


async def _sim(args: argparse.Namespace, config: Any, profile: Any) -> None:
    """The robot (sim body, voice to files, the mic if there is one) and its page."""
    from botson.cli.common import output_folder
    from botson.config import data_dir
    from botson.conversation import build_robot
    from botson.record.sqlite import Recorder
    from botson.voice.speakers import RecordingSpeaker
    from botson.web.server import WebServer

    out = output_folder(args.out or data_dir() / "sim" / "replies", "--out" if args.out else "reply folder")
    recorder = Recorder(config.record.sqlite_path())
    mic = has_microphone(config.ears.mic)
    robot = build_robot(config, profile, speaker=RecordingSpeaker(realtime=True), recorder=recorder,
                        out_dir=out, with_ears=mic)
    host = args.host or config.web.host
    port = config.web.port
    server = WebServer(robot, host, port)
    await robot.start()
    await server.start()
    print(f"Botson sim: profile {profile.name}, brain {robot.brain.backends[0].name}, voice {robot.tts.name}, "
          f"body {robot.body.name}, mic {'yes' if mic else 'none (type on the page)'}; replies in {out}")
    print(f"botson: the page is at {server.url}", flush=True)
    if not args.no_open:
        _open_browser(server.url)
    try:
        await server.wait()
    finally:
        await server.stop()
        await robot.close()
        recorder.close()


def _open_browser(url: str) -> None:
    """Open the page in the default browser, if there is one (never fails the command)."""
    import webbrowser

    try:
        webbrowser.open(url)
    except webbrowser.Error:
        print("botson: no browser found; open the address above yourself")
