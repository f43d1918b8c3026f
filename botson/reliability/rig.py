"""A whole robot on this machine for fault tests and the soak: the real pipeline, fakes only for devices.

The brain is the fault server (the loopback reference model) with a fallback:
a second, healthy reference model ('backup'), the offline embedded model
('embedded'), or none (the apology). The voice is a real engine, the speaker
records, the body is simulated unless one is given, the record is a real
SQLite file. With audio=True the ears are real too (VAD, whisper) on a fake mic.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from botson.bench.reference_server import ReferenceServer
from botson.body.base import Body
from botson.body.sim import SimBody
from botson.config import load_config
from botson.conversation import Robot, TurnResult, build_robot
from botson.ears.base import AudioSource
from botson.ears.sources import FakeMic
from botson.events import Event, EventBus
from botson.profile import load_profile
from botson.record.sqlite import Recorder, wall_now
from botson.reliability.faults import FaultServer
from botson.voice.speakers import RecordingSpeaker

FALLBACKS = ("backup", "embedded", "none")
MODEL_NAME = "botson-reference"
SPEAKER_KEEP = 20
"""Playbacks the rig's speaker keeps: enough for any test, too few to count in the soak's memory."""


@dataclass
class Rig:
    """The robot, its record and its model servers, with the events of every turn."""

    robot: Robot
    recorder: Recorder
    server: FaultServer
    speaker: RecordingSpeaker
    mic: FakeMic | None = None
    backup: ReferenceServer | None = None
    events: list[Event] = field(default_factory=list)
    closed: bool = False

    async def say(self, text: str) -> TurnResult:
        """One typed turn."""
        return await self.robot.reply_to_text(text)

    async def speak(self, audio: Any) -> TurnResult | None:
        """One spoken turn: the audio goes into the fake mic, then the robot listens and answers."""
        assert self.mic is not None, "this rig was built without ears (audio=False)"
        self.mic.play(audio)
        return await self.robot.hear_and_reply()

    def heard(self, turn: int) -> list[str]:
        """The sentences the person heard start playing in a turn."""
        return [e.text for e in self.events if e.kind == "audio_started" and e.turn == turn]  # type: ignore[attr-defined]

    def errors(self, turn: int | None = None) -> list[str]:
        """StageError messages (of one turn, or all), as the web page and the log show them."""
        return [f"{e.stage}: {e.message}" for e in self.events  # type: ignore[attr-defined]
                if e.kind == "error" and (turn is None or e.turn == turn)]

    async def close(self) -> None:
        """Stop the robot, the record and the servers (once)."""
        if self.closed:
            return
        self.closed = True
        with contextlib.suppress(Exception):
            await self.robot.close()
        self.recorder.close()
        self.server.stop()
        if self.backup:
            self.backup.stop()


def _default_body(bus: EventBus, overrides: dict[str, Any] | None, time_scale: float) -> Body | None:
    """A quick simulated body, unless body.uri is given (then the robot builds that one)."""
    return None if overrides and "body.uri" in overrides else SimBody(bus, seed=1, time_scale=time_scale)


def robot_config(folder: Path, model_url: str, fallback: list[str], voice: str,
                 overrides: dict[str, Any] | None = None) -> Any:
    """botson.toml's values for a rig: the reference model first, a real voice, a log in the folder."""
    values: dict[str, Any] = {"brain.model": f"{model_url}|{MODEL_NAME}", "brain.fallback": fallback,
                              "voice.tts": voice, "record.path": str(folder / "log.sqlite"), "brain.seed": 1}
    return load_config(overrides={**values, **(overrides or {})})


async def start_rig(folder: Path, *, fallback: str = "backup", voice: str = "espeak", audio: bool = False,
                    body: Body | None = None, server: FaultServer | None = None, body_time_scale: float = 0.05,
                    overrides: dict[str, Any] | None = None, out_dir: Path | None = None,
                    source: AudioSource | None = None, wall_clock: Callable[[], datetime] = wall_now) -> Rig:
    """Build and start a rig; the fault server is made (healthy) unless one is given.

    With audio=True the ears hear a FakeMic, or the given source (a SoundDeviceMic on the fake backend)."""
    if fallback not in FALLBACKS:
        raise ValueError(f"fallback {fallback!r}: allowed values are {', '.join(FALLBACKS)}")
    server = server or FaultServer()
    server.start()
    backup = ReferenceServer(ttft_ms=50, tokens_per_s=200).start() if fallback == "backup" else None
    specs = {"backup": [f"{backup.base_url}|backup"] if backup else [], "embedded": ["embedded"], "none": []}
    config = robot_config(folder, server.base_url, specs[fallback], voice, overrides)
    bus = EventBus()
    events: list[Event] = []
    bus.listen(events.append)
    recorder = Recorder(config.record.sqlite_path(), wall_clock)
    speaker = RecordingSpeaker(realtime=False, keep=SPEAKER_KEEP)
    mic = FakeMic(realtime=True) if audio and source is None else None
    robot = build_robot(config, load_profile(config.profile), source=source or mic, speaker=speaker,
                        body=body or _default_body(bus, overrides, body_time_scale), bus=bus,
                        recorder=recorder, with_ears=audio, out_dir=out_dir)
    await robot.start()
    await robot.new_conversation({"mode": "reliability"})
    return Rig(robot, recorder, server, speaker, mic, backup, events)
