"""`botson study run`: one participant's session, condition by condition, each timed, then the survey.

Every turn is committed by the Recorder when it ends and every answer when it is
given, so a crash or a kill loses nothing already said.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from botson.errors import DeviceError
from botson.study.console import Console, ask_item
from botson.study.model import Condition, ParticipantError, Study, StudyError
from botson.study.script import ParticipantScript, ScriptLine
from botson.study.store import AnswerStore, database_path

END_WORD = "/end"
"""Typed by the experimenter to end a condition early in --text mode."""
POLL_S = 0.5
"""How often typed input looks at the timer (so Ctrl-C and the time limit end it promptly), seconds."""
WAV_TAIL_SILENCE_MS = 1500
"""Silence queued after a scripted WAV so the endpointer hears the end of speech."""


@dataclass
class SessionSummary:
    """What a session stored."""

    participant: str
    order: tuple[str, ...]
    turns: dict[str, int] = field(default_factory=dict)
    """Turns per condition."""
    answers: int = 0


@dataclass
class Session:
    """One participant's run through a study."""

    study: Study
    participant: str
    db_path: Path
    script: ParticipantScript | None = None
    typed: bool = False
    config_path: str | None = None
    survey_port: int = 0
    """Live sessions: serve the survey as a web form on 127.0.0.1:port (0: in the terminal)."""
    resume: bool = False
    """Continue a broken-off session: skip conditions already logged and items already answered."""
    speaker_device: str = ""
    """Overrides voice.speaker ('none' records instead of playing)."""
    console: Console = field(default_factory=Console)
    _press_needed: bool = True
    """Voice mode: wait for a press before listening (at the start, and after nobody spoke)."""

    def say(self, text: str) -> None:
        """A line for the experimenter."""
        self.console.write(text)

    @property
    def live(self) -> bool:
        """True when a person (not a script) is there."""
        return self.script is None

    async def run(self) -> SessionSummary:
        """Conditions in this participant's order, then the survey."""
        from botson.record.sqlite import Recorder

        order = self.study.order_for(self.participant)
        recorder = Recorder(self.db_path)
        store = AnswerStore(self.db_path)
        summary = SessionSummary(self.participant, order)
        try:
            logged = self._logged_conditions(recorder) if self.resume else self._refuse_existing(recorder, store)
            self._announce(order)
            for position, name in enumerate(order, start=1):
                if name in logged:
                    self.say(f"\ncondition {position}/{len(order)}: {name} was already run ({logged[name]} turns "
                             "logged, kept as they are); skipped")
                    continue
                condition = self.study.condition(name)
                summary.turns[name] = await self._run_condition(condition, position, order, recorder)
            summary.answers = await self._run_survey(store)
        finally:
            store.close()
            recorder.close()
        self.say(f"done: {self.participant}: {sum(summary.turns.values())} turns and {summary.answers} answers "
                 f"stored in {self.db_path}")
        return summary

    def _logged_conditions(self, recorder: Any) -> dict[str, int]:
        """Conditions this participant already has a conversation in, with their logged turns."""
        found = recorder.conversations(study=self.study.name, participant=self.participant)
        return {c["tags"].get("condition", ""): len(recorder.turns(c["id"])) for c in found}

    def _refuse_existing(self, recorder: Any, store: AnswerStore) -> dict[str, int]:
        """Never mix two sessions under one ID (unless resuming); nothing is logged yet."""
        found = recorder.conversations(study=self.study.name, participant=self.participant)
        if found or store.answers(self.study.name, self.participant):
            raise ParticipantError(
                f"{self.participant} already has data in study {self.study.name} ({len(found)} conversations); "
                f"--resume to finish it, a new ID, or `botson study withdraw {self.study.path.name} "
                f"--participant {self.participant}` to start over")
        return {}

    def _announce(self, order: tuple[str, ...]) -> None:
        """Tell the experimenter the order and the task."""
        orders = self.study.counterbalancing.orders
        self.say(f"{self.study.title}\nparticipant {self.participant}: condition order {' -> '.join(order)} "
                 f"(order {orders.index(order) + 1} of {len(orders)}, {self.study.counterbalancing.method})")
        self.say(f"task: {self.study.task.description} ({self.study.task.time_limit_s:g} s per condition)")

    async def _run_condition(self, condition: Condition, position: int, order: tuple[str, ...],
                             recorder: Any) -> int:
        """Start this condition's agent, run turns until the time limit or an early end; turns done."""
        self.say(f"\ncondition {position}/{len(order)}: {condition.name} ({condition.label or condition.name}); "
                 f"body {condition.body}, gestures {condition.gesture_mode}")
        robot, mic = self._build_robot(condition, recorder)
        await robot.start()
        if self.live:
            await self.console.read_line("agent ready: press Enter to start the timer... ")
        tags = {"study": self.study.name, "participant": self.participant, "condition": condition.name,
                "position": str(position), "order": ">".join(order)}
        await robot.new_conversation(tags)
        timer = Timer(self.study.task.time_limit_s)
        turns = 0
        try:
            with self._end_on_interrupt(timer):
                async for text, wav in self._inputs(condition, timer):
                    quiet_ms = int(timer.left_s() * 1000) if condition.hands_free else None
                    result = await self._turn(robot, mic, text, wav, quiet_ms)
                    self._press_needed = result is None
                    turns += 1 if result is not None else 0
                    if result is not None:
                        self.say(f"  [{timer.left_text()}] you: {result.transcript}\n"
                                 f"  {condition.name} [{result.sentiment}; {result.gesture or 'no gesture'}]: {result.reply}")
        finally:
            await robot.close()
        self.say(f"condition {condition.name} ended after {timer.elapsed_s():.0f} s, {turns} turns")
        return turns

    def _build_robot(self, condition: Condition, recorder: Any) -> tuple[Any, Any]:
        """The condition's agent: its config overrides, a fake mic for scripted WAVs, the study's audio rule."""
        from botson.config import load_config
        from botson.conversation import build_robot
        from botson.ears.sources import FakeMic
        from botson.profile import load_profile
        from botson.voice.speakers import RecordingSpeaker

        overrides = condition.config_overrides()
        if self.speaker_device:
            overrides["voice.speaker"] = self.speaker_device
        config = load_config(self.config_path, overrides)
        profile = load_profile(config.profile)
        needs_ears = not self.typed and (self.script is None or self.script.needs_ears)
        mic = FakeMic(realtime=False) if self.script and needs_ears else None
        speaker = RecordingSpeaker(realtime=self.script.realtime) if self.script else None
        audio_dir = self.db_path.parent / "audio" / self.participant if self.study.keep_audio else None
        try:
            robot = build_robot(config, profile, source=mic, speaker=speaker, recorder=recorder,
                                gesture_mode=condition.gesture_mode, with_ears=needs_ears,
                                brain=make_brain(config, profile), out_dir=audio_dir)
        except DeviceError as exc:  # the generic hint names --out, which `study run` doesn't have
            raise DeviceError(str(exc).replace("use --out FILE.wav", "pass --speaker none to record the voices "
                                               "instead")) from None
        if robot.eyes is not None and self.study.keep_frames:  # only a study file may keep frames
            robot.eyes.frames_dir = self.db_path.parent / "frames" / self.participant
        return robot, mic

    async def _inputs(self, condition: Condition, timer: Timer) -> AsyncIterator[tuple[str, Path | None]]:
        """What the participant says next: (text, None), (None-ish, wav) or ('', None) to listen on the mic."""
        if self.script is not None:
            for line in self.script.lines.get(condition.name, []):
                if not await _pause(line, timer):
                    return
                yield line.text, line.wav
            return
        prompt = "you> "
        while not timer.over():
            if not self.typed:
                if self._press_needed and not condition.hands_free and not await self._wait_press(timer):
                    return
                yield "", None
                continue
            typed = await self.console.read_line(prompt, timeout_s=min(POLL_S, timer.left_s()))
            prompt = ""
            if typed is None and not self.console.at_eof:
                continue  # nothing yet: look at the timer again (Ctrl-C or time up)
            if typed is None or typed.strip() == END_WORD or timer.over():
                return
            if typed.strip():
                yield typed.strip(), None
                prompt = "you> "

    async def _wait_press(self, timer: Timer) -> bool:
        """Voice mode, as in the paper: the participant presses (Enter) to talk; False if time ran out."""
        self.say("  press Enter, then speak (after a silence, press again)")
        while not timer.over():
            line = await self.console.read_line(timeout_s=min(POLL_S, timer.left_s()))
            if line is not None and line.strip() == END_WORD:
                return False
            if line is not None:
                self._press_needed = False
                return True
            if self.console.at_eof:
                return False
        return False

    async def _turn(self, robot: Any, mic: Any, text: str, wav: Path | None, quiet_ms: int | None = None) -> Any:
        """One turn from typed text, a scripted WAV, or the mic (hands-free: quiet_ms of waiting, silently)."""
        if wav is not None and mic is not None:
            mic.play_wav(wav)
            mic.silence(WAV_TAIL_SILENCE_MS)
            return await robot.hear_and_reply()
        if text:
            return await robot.reply_to_text(text)
        return await robot.hear_and_reply(quiet_ms)

    @contextlib.contextmanager
    def _end_on_interrupt(self, timer: Timer) -> Any:
        """Live sessions: Ctrl-C ends the current condition (after its turn), not the whole program."""
        loop = asyncio.get_running_loop()
        installed = False
        if self.live:
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                loop.add_signal_handler(signal.SIGINT, timer.interrupt)
                installed = True
                self.say(f"  (Ctrl-C ends this condition early{'; or type ' + END_WORD if self.typed else ''})")
        try:
            yield
        finally:
            if installed:
                loop.remove_signal_handler(signal.SIGINT)

    async def _run_survey(self, store: AnswerStore) -> int:
        """Every item in turn, each answer validated (re-asked when bad) and committed at once."""
        self.say("\nsurvey (the participant answers now)")
        count = 0
        answered = store.answers(self.study.name, self.participant)
        if self.live and self.survey_port:
            return await self._web_survey(store, answered)
        for item in self.study.items:
            if item.id in answered:
                continue
            try:
                value = await ask_item(item, self._answer_source(item.id), self.say)
            except EOFError as exc:
                if item.kind == "open":
                    continue
                raise StudyError(f"{exc}; the script or the terminal gave no valid answer") from None
            if item.kind == "open" and not value:
                continue  # a skipped open question stores nothing
            store.save(self.study.name, self.participant, item.id, value)
            count += 1
        return count

    async def _web_survey(self, store: AnswerStore, answered: dict[str, str]) -> int:
        """The survey on a local web form; each valid answer is committed when submitted."""
        from botson.study.webform import SurveyForm, serve_until_done

        form = SurveyForm(self.study, self.participant,
                          lambda item, value: store.save(self.study.name, self.participant, item, value), answered)
        await serve_until_done(form, self.survey_port, self.say)
        return len(form.given) - len(answered)

    def _answer_source(self, item_id: str) -> Any:
        """A callable giving the next try for this item: the script's, else the terminal's."""
        if self.script is None:
            return lambda prompt: self.console.read_line(prompt)
        tries = list(self.script.answers.get(item_id, []))

        def scripted(prompt: str) -> str | None:
            answer = tries.pop(0) if tries else None
            self.say(f"{prompt}{answer if answer is not None else '(no answer)'}")
            return answer

        return scripted


class Timer:
    """A condition's time limit, which the experimenter can end early."""

    def __init__(self, limit_s: float) -> None:
        self.limit_s = limit_s
        self.started_s = asyncio.get_running_loop().time()
        self._ended = False

    def elapsed_s(self) -> float:
        """Seconds since the start."""
        return asyncio.get_running_loop().time() - self.started_s

    def left_s(self) -> float:
        """Seconds left (0 once over)."""
        return 0.0 if self._ended else max(0.0, self.limit_s - self.elapsed_s())

    def over(self) -> bool:
        """True when time is up or the experimenter ended the condition."""
        return self.left_s() <= 0

    def end(self) -> None:
        """End now (the experimenter's early stop)."""
        self._ended = True

    def interrupt(self) -> None:
        """Ctrl-C: end now, and start a fresh line after the ^C."""
        print(flush=True)
        self.end()

    def left_text(self) -> str:
        """Time left as m:ss."""
        left = int(self.left_s())
        return f"{left // 60}:{left % 60:02d} left"


async def _pause(line: ScriptLine, timer: Timer) -> bool:
    """Wait a scripted line's pause; False if the time limit comes first."""
    if line.pause_s >= timer.left_s():
        return False
    if line.pause_s > 0:
        await asyncio.sleep(line.pause_s)
    return not timer.over()


def make_brain(config: Any, profile: Any) -> Any:
    """The brain for a condition: the brain package's factory, or the embedded model until it exists."""
    factory: Any = None
    with contextlib.suppress(ImportError):
        from botson.brain.factory import make_brain as factory
    if factory is not None:
        return factory(config, profile)
    if config.brain.model != "embedded":
        raise StudyError(f"model '{config.brain.model}' needs botson.brain.factory; use model = \"embedded\"")
    from botson.brain.brain import Brain
    from botson.brain.embedded import EmbeddedBackend

    b = config.brain
    return Brain(profile, [EmbeddedBackend(context_tokens=b.context_tokens, threads=b.threads,
                                           temperature=b.temperature, seed=b.seed)])


def run_session_cli(args: argparse.Namespace) -> int:
    """`botson study run STUDY --participant P07 [--script FILE] [--text] [--data DIR]`."""
    from botson.study.load import load_study
    from botson.study.script import load_script

    study = load_study(args.study)
    participant = study.check_participant(args.participant)
    script = load_script(args.script, study) if args.script else None
    session = Session(study, participant, database_path(study, args.data), script=script,
                      typed=bool(args.text), config_path=getattr(args, "config", None),
                      speaker_device=getattr(args, "speaker", None) or "", resume=bool(args.resume),
                      survey_port=int(args.survey_port) if args.survey == "web" else 0)
    from botson.cli.stop import run_stoppable

    run_stoppable(session.run())  # SIGTERM: the condition's robot closes, the turn in progress is kept as interrupted
    return 0
