"""`botson run`: the live robot: button (or Enter), mic, speaker, body, and the web page."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
from typing import Any

from botson.cli.common import add_robot_options, config_from_args
from botson.cli.stop import run_stoppable
from botson.errors import DeviceError


def register(subparsers: Any) -> None:
    """Add `botson run`."""
    parser = subparsers.add_parser("run", help="the live robot: press, speak, hear Botson answer")
    add_robot_options(parser)
    parser.add_argument("--trigger", choices=["keyboard", "gpio", "web", "always", "hands-free", "presence"],
                        help="what starts a conversation")
    parser.add_argument("--no-web", action="store_true", help="don't serve the web page")
    parser.set_defaults(func=run)


def check_audio_devices(mic: str, speaker: str) -> None:
    """Refuse to start without a mic or a speaker, naming which is missing and the fix."""
    from botson.devices import audio_devices, find_audio_device

    _, problem = audio_devices()
    missing = [f"{what} '{spec}'" for what, spec, direction in
               (("microphone", mic, "input"), ("speaker", speaker, "output"))
               if find_audio_device(spec, direction) is None]
    if problem or missing:
        detail = problem or f"no {' and no '.join(missing)} found"
        raise DeviceError(f"{detail}; plug one in, check `botson doctor`, or set ears.mic / voice.speaker in "
                          "botson.toml (try `botson chat` or `botson demo` without audio hardware)")


def run(args: argparse.Namespace) -> int:
    """Check devices, build the robot, and run the turn loop until quit."""
    forced = {"trigger.kind": args.trigger} if args.trigger else {}
    config, profile = config_from_args(args, **forced)
    check_audio_devices(config.ears.mic, config.voice.speaker)
    return run_stoppable(_live(args, config, profile))


async def _live(args: argparse.Namespace, config: Any, profile: Any) -> int:
    """The live loop beside the web page."""
    from botson.conversation import build_robot
    from botson.record.sqlite import Recorder
    from botson.trigger import make_trigger

    recorder = Recorder(config.record.sqlite_path())
    robot = build_robot(config, profile, recorder=recorder)
    trigger = make_trigger(config.trigger)
    if config.trigger.kind == "presence":
        from botson.trigger.presence import PresenceTrigger, attach_presence

        assert isinstance(trigger, PresenceTrigger)
        attach_presence(trigger, robot)
    await robot.start()
    web = None if args.no_web else await _start_web(robot, config, trigger)
    print(f"Botson is live: profile {profile.name}, brain {robot.brain.backends[0].name}, "
          f"voice {robot.tts.name}, body {robot.body.name}; log {recorder.path}")
    try:
        await robot.run(trigger)
    finally:
        if web:
            web.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await web
        trigger.close()
        await robot.close()
        recorder.close()
    return 0


async def _start_web(robot: Any, config: Any, trigger: Any) -> asyncio.Task[Any] | None:
    """Serve the web page beside the loop, if the web package is present."""
    try:
        from botson.web.server import serve
    except ImportError:
        return None
    robot.trigger = trigger
    return asyncio.create_task(serve(robot, host=config.web.host, port=config.web.port, trigger=trigger))
