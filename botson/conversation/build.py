"""Build a Robot from config: every organ made once (models load here), any of them overridable."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from botson.body.base import Body
from botson.brain.brain import Brain
from botson.config import Config
from botson.conversation.robot import GESTURE_MODES, Ears, Robot
from botson.conversation.turns.choose import turn_taking_for
from botson.ears.base import AudioSource
from botson.events import EventBus
from botson.profile import Profile
from botson.record.sqlite import Recorder
from botson.voice.base import Speaker


def build_robot(config: Config, profile: Profile, *, source: AudioSource | None = None,
                speaker: Speaker | None = None, body: Body | None = None, bus: EventBus | None = None,
                recorder: Recorder | None = None, gesture_mode: str = "sentiment",
                out_dir: Path | None = None, with_ears: bool = True, brain: Brain | None = None) -> Robot:
    """Build every organ from config (models load here, once); pass an organ to override it."""
    from botson.body.factory import make_body
    from botson.voice.speakers import make_speaker
    from botson.voice.tts import make_tts

    if gesture_mode not in GESTURE_MODES:
        raise ValueError(f"gesture_mode {gesture_mode!r}: allowed values are {', '.join(GESTURE_MODES)}")
    bus = bus or EventBus()
    if recorder:
        recorder.attach(bus)
    reference = _echo_reference(config, profile, source, speaker) if with_ears else None
    ears = _build_ears(config, profile, source, reference) if with_ears else None
    turn_taking = turn_taking_for(config, profile, ears.source if ears else None)
    if brain is None:
        from botson.brain.factory import make_brain

        brain = make_brain(config, profile)
    from botson.brain.factory import realtime_settings
    from botson.conversation.turns.realtime import realtime_factory

    realtime = realtime_settings(config) if with_ears else None
    robot = Robot(
        config=config, profile=profile, brain=brain, tts=make_tts(config.voice, profile),
        speaker=speaker or make_speaker(config.voice, reference=reference), body=body or make_body(config.body.uri, bus),
        bus=bus, recorder=recorder, ears=ears, gesture_mode=gesture_mode,  # type: ignore[arg-type]
        out_dir=out_dir, turn_taking=realtime_factory(realtime) if realtime else turn_taking,
    )
    from botson.face.factory import make_face

    robot.face = make_face(config.face, bus)
    robot.eyes = _build_eyes(config, robot)
    from botson.conversation.glance import make_glance

    robot.glance = make_glance(robot)
    return robot


def _build_eyes(config: Config, robot: Robot) -> object | None:
    """The eyes when eyes.camera is set (off by default); the brain gets what they saw at the end of each turn."""
    if not config.eyes.camera:
        return None
    from botson.eyes.eyes import Eyes

    eyes = Eyes(config.eyes, robot.bus, robot.body)
    robot.brain.sight, robot.brain.vision = eyes.sight, config.brain.vision
    return eyes


def _echo_reference(config: Config, profile: Profile, source: AudioSource | None, speaker: Speaker | None) -> Any:
    """Where the speaker tells the ears what it plays (echo cancelling), when both are built here and
    full duplex may be wanted; None otherwise (a given mic or speaker is taken as it is, the paper's
    profile keeps its half-duplex ears)."""
    from botson.conversation.turns.half_duplex import SEQUENTIAL_PROFILES

    if source is not None or speaker is not None or config.ears.duplex == "half" or profile.name in SEQUENTIAL_PROFILES:
        return None
    from botson.ears.echo_reference import EchoReference

    return EchoReference()


def _build_ears(config: Config, profile: Profile, source: AudioSource | None, reference: Any = None) -> Ears:
    """Mic (or the given source), endpointer with the profile's end silence, and recogniser.

    The ears' own factory links eager transcription in (ears.eager_transcribe): the
    utterance is transcribed during the end silence, so the text is ready when it ends;
    with the profile's short_end_silence_ms a turn that reads as finished ends sooner.
    """
    from botson.ears import make_hearing

    hearing = make_hearing(config.ears, profile.end_silence_ms, source=source,
                           short_end_silence_ms=profile.short_end_silence_ms,
                           reference=reference, duplex=reference is not None)
    return Ears(source=hearing.source, endpointer=hearing.endpointer, stt=hearing.stt)
