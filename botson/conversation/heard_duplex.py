"""Splits as the person hears them in full duplex: turn-set items through the real loop in a room, with the rejoin.

heard_turns' sibling for `ears.duplex = "full"`. The fake sound device puts the real mic
and speaker classes in a simulated room (ears/room.py: the robot's voice reaches the mic
with delay, reverberation and an echo gain); the robot hears through the echo canceller
(webrtc+speex), the barge-in detector and the end-of-turn decision, answers with the
reference model (250 ms to first token, 60 tokens/s) and piper. Each item is said on the
wall clock (the person goes on whether or not the robot speaks). Per item:

- paused: `not split` (the first answer had the whole sentence and the voice waited for its
  end), `joined before the voice` (the person went on before the first word: the reply was
  cut unheard and the words joined), `rejoined` (the robot said heard_ms of a reply, stopped,
  and answered the whole sentence), `split, not repaired` (a reply to the first half, or the
  continuation answered as a new turn), or `... words lost` (joined, but the answer's
  transcript lacks the sentence's last words);
- finished: the person says something new (a duplex_script interruption) --follow-after-ms
  after their last word, past the rejoin window: `new turn` (it is answered alone), `false
  rejoin` (joined with the finished sentence by the rejoin, TurnRejoined), `false join` (joined
  by the no-word rule: the person heard no word of the reply, after the voice had started or
  before), `follow-up lost`. The summary counts the new turns whose first reply was cut before
  a word (the no-word rule's window kept them apart: finished_unheard_new_turns).

    python -m botson.conversation.heard_duplex --condition clean --finished-every 3 --json
    python -m botson.conversation.heard_duplex --words   # the two ways to make a rejoined turn's words
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import statistics
import sys
from collections.abc import Coroutine
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16, read_wav
from botson.conversation.heard_turns import (
    LAST_WORDS,
    _words,
    choose_items,
    first_half_only,
    item_parser,
)
from botson.ears.duplex_script import INTERRUPTIONS, LEVEL_DB, person_phrase
from botson.ears.testset import Item
from botson.events import Event, now_ms

QUESTION = "Hello robot, tell me something nice."
ITEM_TIMEOUT_S = 90.0
"""An item that takes longer is reported as timed out (the loop's stacks go to stderr) and the run goes on."""


@dataclass
class DuplexHeard:
    """One item's outcome (see the module doc)."""

    id: str
    paused: bool
    outcome: str
    first: str = ""
    """The first turn's transcript."""
    answered: str = ""
    """The transcript the robot answered in the end (the rejoined one, or the follow-up's turn)."""
    wrong_reply_ms: float | None = None
    """From the reply's first audio to the reply_interrupted event (the voice had faded before), milliseconds."""
    after_end_ms: float | None = None
    """A rejoin: from the person's last word (the VAD's) to their going on, milliseconds."""
    heard_ms: float | None = None
    """A rejoin: the reply's audio that went out before its fade (TurnRejoined.heard_ms), milliseconds."""
    barged: bool = False
    """The robot's reply was cut (a barge-in)."""
    unheard: bool = False
    """The first reply was cut before the person heard a word of it."""
    full_duplex: bool = True
    """The robot was still in full duplex after the item (False: the echo stage gave up, the mic is muted)."""


def speech_level(item: Item, audio: Audio, level_db: float = LEVEL_DB) -> Audio:
    """The item scaled so that its phrases (not its silence) have the duplex script's speech level."""
    samples = audio.resampled(SPEECH_RATE_HZ).samples.astype(np.float64)
    speech = np.concatenate([samples[int(a * 16): int(b * 16)] for a, b in item.phrases_ms])
    rms = float(np.sqrt(np.mean(speech**2))) or 1.0
    return Audio(float_to_int16(samples * (32768.0 * 10 ** (level_db / 20)) / rms / 32768.0), SPEECH_RATE_HZ)


def _first_at(events: list[Event], kind: str) -> float | None:
    return next((e.at_ms for e in events if e.kind == kind), None)


def paused_outcome(item: Item, first: Any, second: Any, events: list[Event], speech_end_ms: float) -> DuplexHeard:
    """A paused item's outcome from the two turns (second: after a cut reply) and the events."""
    row = DuplexHeard(item.id, True, "", first.transcript if first else "", barged=bool(first and first.interrupted))
    events = [e for e in events if first is not None and e.turn == first.turn]  # the first turn's: the wrong reply
    voice_at, cut_at = _first_at(events, "audio_started"), _first_at(events, "reply_interrupted")
    if voice_at is not None and cut_at is not None:
        row.wrong_reply_ms = round(cut_at - voice_at, 1)
    rejoined = next((e for e in events if e.kind == "turn_rejoined"), None)
    if rejoined is not None:
        row.after_end_ms, row.heard_ms = rejoined.after_end_ms, rejoined.heard_ms  # type: ignore[attr-defined]
    if first is None or not first.interrupted:
        row.answered = row.first
        early = voice_at is not None and voice_at < speech_end_ms
        row.outcome = "split, not repaired" if early or first_half_only(item, row.first) else "not split"
        return row
    row.answered = second.transcript if second else ""
    joined = first.rejoined or not first.reply
    kind = "rejoined" if first.rejoined or voice_at is not None else "joined before the voice"
    lost = first_half_only(item, row.answered) or not set(_words(item.text)[:LAST_WORDS]) & set(_words(row.answered))
    row.outcome = ("split, not repaired" if not joined else f"{kind}, words lost" if lost else kind)
    return row


def finished_outcome(item: Item, follow: str, first: Any, second: Any, events: list[Event]) -> DuplexHeard:
    """A finished item followed by something new: answered alone (new turn), joined by the rejoin (false rejoin)
    or by the no-word rule (false join), or lost."""
    row = DuplexHeard(item.id, False, "", first.transcript if first else "", second.transcript if second else "",
                      barged=bool(first and first.interrupted), unheard=bool(first and first.interrupted
                                                                             and not first.reply))
    events = [e for e in events if first is not None and e.turn == first.turn]
    voice_at, cut_at = _first_at(events, "audio_started"), _first_at(events, "reply_interrupted")
    if voice_at is not None and cut_at is not None:
        row.wrong_reply_ms = round(cut_at - voice_at, 1)  # here: the reply heard before the new words cut it
    rejoined = next((e for e in events if e.kind == "turn_rejoined"), None)
    if rejoined is not None:
        row.after_end_ms = rejoined.after_end_ms  # type: ignore[attr-defined]
    own = set(_words(item.text)) - set(_words(follow))
    joined = len(own & set(_words(row.answered))) >= max(1, len(own) // 2)  # one word may be the follow-up misheard
    if rejoined is not None:
        row.outcome = "false rejoin"
    elif joined:
        row.outcome = "false join"
    elif second is None or not set(_words(follow)) & set(_words(row.answered)):
        row.outcome = "follow-up lost"
    else:
        row.outcome = "new turn"
    return row


class DuplexRoom:
    """A full-duplex robot (bench config) whose real mic and speaker classes sit in a simulated room."""

    def __init__(self, args: argparse.Namespace, base_url: str) -> None:
        from botson.bench.brains import bench_config, make_bench_brain
        from botson.config import load_config
        from botson.conversation import build_robot
        from botson.ears import with_echo_cancel
        from botson.ears.echo_reference import EchoReference
        from botson.ears.fake_sounddevice import FakeSoundDevice
        from botson.ears.room import Room, RoomAcoustics
        from botson.ears.sources import SoundDeviceMic
        from botson.profile import load_profile
        from botson.voice.speakers import SoundDeviceSpeaker

        config = bench_config(load_config(None), "reference", base_url)
        config = replace(config, ears=replace(config.ears, duplex="full", **json.loads(args.policy or "{}")))
        self.config, profile = config, load_profile(config.profile)
        self.fake = FakeSoundDevice()
        self.fake.add_device("room mic", inputs=1, default_rate_hz=48000)
        self.fake.add_device("robot speaker", outputs=1, default_rate_hz=22050, rates_hz=(22050,))
        self.room = self.fake.place_in_room(Room(RoomAcoustics(delay_ms=30, gain=args.echo_gain, seed=1)))
        reference = EchoReference()
        source = with_echo_cancel(config.ears, SoundDeviceMic("room mic", backend=self.fake), reference)
        self.robot = build_robot(config, profile, source=source,
                                 speaker=SoundDeviceSpeaker("robot speaker", backend=self.fake, reference=reference),
                                 brain=make_bench_brain(config, profile))
        self.events: list[Event] = []
        self.robot.bus.listen(self.events.append)

    async def say(self, audio: Audio) -> float:
        """The person says it now; the wall-clock time (now_ms) at which its first sample reaches the mic."""
        at_ms = now_ms()
        self.fake.speak_into(audio)
        return at_ms

    async def drain(self, until_ms: float) -> None:
        """Wait for the person's audio and the echo to be over, then read the ears' source up to now."""
        await asyncio.sleep(max(0.0, (until_ms - now_ms()) / 1000.0) + 0.4)
        assert self.robot.ears is not None
        source = self.robot.ears.source
        async with contextlib.aclosing(source.frames()) as frames:  # type: ignore[type-var]
            async for _frame in frames:
                if getattr(source, "frame_start_ms", 0.0) > now_ms() - 60.0:
                    return

    async def warm_up(self) -> None:
        """A first exchange teaches the echo canceller the room (not counted)."""
        from botson.ears.duplex_script import at_level
        from botson.ears.testset import trim_silence
        from botson.voice.tts import EspeakTTS

        await self.robot.new_conversation({"mode": "heard-duplex"})
        start = await self.say(at_level(trim_silence(EspeakTTS("en-us", 165, 50).synthesize(QUESTION))))
        await self.robot.hear_and_reply(no_speech_ms=8000)
        await self.drain(start + 8000.0)


async def hear_paused(lr: DuplexRoom, item: Item, audio: Audio) -> DuplexHeard:
    """Say a paused item; one turn, and after a cut reply the next (the joined or the new one)."""
    robot, mark = lr.robot, len(lr.events)
    await robot.new_conversation({"mode": "heard-duplex"})
    start = await lr.say(audio)
    first = await robot.hear_and_reply()
    second = await robot.hear_and_reply(no_speech_ms=3000) if first is not None and first.interrupted else None
    row = paused_outcome(item, first, second, lr.events[mark:], start + item.speech_end_ms)
    await lr.drain(start + item.duration_ms)
    return row


async def hear_finished(lr: DuplexRoom, item: Item, audio: Audio, index: int, follow_after_ms: float) -> DuplexHeard:
    """Say a finished item, then something new follow_after_ms after its last word; the two turns."""
    robot, loop = lr.robot, asyncio.get_running_loop()
    await robot.new_conversation({"mode": "heard-duplex"})
    follow = person_phrase(index)
    start = await lr.say(audio)
    delay_s = (item.speech_end_ms + follow_after_ms) / 1000.0
    loop.call_later(delay_s, lr.fake.speak_into, follow)
    mark = len(lr.events)
    first = await robot.hear_and_reply()
    second = await robot.hear_and_reply(no_speech_ms=int(delay_s * 1000) + 3000)
    row = finished_outcome(item, INTERRUPTIONS[index % len(INTERRUPTIONS)], first, second, lr.events[mark:])
    await lr.drain(start + delay_s * 1000.0 + follow.duration_ms)
    return row


def summary(rows: list[DuplexHeard]) -> dict[str, Any]:
    """Counts per outcome; the wrong reply heard before a rejoin; false rejoins on finished items."""
    paused = [r for r in rows if r.paused]
    finished = [r for r in rows if not r.paused]
    rejoined = [r for r in paused if r.outcome.startswith("rejoined")]
    heard = [r.heard_ms for r in rejoined if r.heard_ms is not None]
    cut = [r.wrong_reply_ms for r in rejoined if r.wrong_reply_ms is not None]
    after = [r.after_end_ms for r in rejoined if r.after_end_ms is not None]
    outcomes = sorted({r.outcome for r in rows})
    return {"paused": len(paused), "finished": len(finished),
            "outcomes": {o: sum(r.outcome == o for r in rows) for o in outcomes},
            "heard_split_not_repaired": sum(r.outcome == "split, not repaired" for r in paused),
            "rejoined": len(rejoined),
            "rejoin_heard_ms": {"median": statistics.median(heard), "max": max(heard)} if heard else None,
            "rejoin_voice_to_cut_ms": {"median": statistics.median(cut), "max": max(cut)} if cut else None,
            "rejoin_after_end_ms": {"min": min(after), "max": max(after)} if after else None,
            "finished_new_turns": sum(r.outcome == "new turn" for r in finished),
            "finished_false_rejoins": sum(r.outcome == "false rejoin" for r in finished),
            "finished_false_joins": sum(r.outcome == "false join" for r in finished),
            "finished_unheard_new_turns": sum(r.outcome == "new turn" and r.unheard for r in finished),
            "half_duplex_rows": sum(not r.full_duplex for r in rows)}


async def _within(hearing: Coroutine[Any, Any, DuplexHeard], timeout_s: float, timed_out: DuplexHeard) -> DuplexHeard:
    """The item's row, or timed_out (the loop's tasks' stacks on stderr, to see where it waited)."""
    task = asyncio.ensure_future(hearing)
    done, _ = await asyncio.wait({task}, timeout=timeout_s)
    if task in done:
        return task.result()
    for other in asyncio.all_tasks():
        other.print_stack(limit=6, file=sys.stderr)
    task.cancel()
    await asyncio.gather(task, return_exceptions=True)
    return timed_out


async def _fresh_room(args: argparse.Namespace, base_url: str, old: DuplexRoom | None = None) -> DuplexRoom:
    """A new robot in a new room, started and warmed up (after an item timed out, or the echo stage gave up: the
    rest would be heard half duplex); the old one is closed, as far as it lets itself be."""
    if old is not None:
        await asyncio.wait({asyncio.ensure_future(old.robot.close())}, timeout=15.0)
    lr = DuplexRoom(args, base_url)
    await lr.robot.start()
    await lr.warm_up()
    return lr


async def run(args: argparse.Namespace) -> dict[str, Any]:
    """One robot in one room (a new one after an item that timed out); a warm-up, then every chosen item."""
    from botson.bench.reference_server import ReferenceServer

    folder, chosen = choose_items(args)
    server = ReferenceServer(250.0, 60.0).start()
    lr = await _fresh_room(args, server.base_url)
    follow_after_ms = args.follow_after_ms or lr.config.ears.rejoin_within_ms + 1000.0
    rows: list[DuplexHeard] = []
    try:
        for index, item in list(enumerate(chosen))[args.skip:]:
            audio = speech_level(item, read_wav(folder / item.files[args.condition]))
            hearing = (hear_paused(lr, item, audio) if len(item.phrases_ms) > 1
                       else hear_finished(lr, item, audio, index, follow_after_ms))
            row = await _within(hearing, ITEM_TIMEOUT_S, DuplexHeard(item.id, len(item.phrases_ms) > 1, "timed out"))
            row.full_duplex = not lr.robot.turn_taking.mutes_mic
            rows.append(row)
            if args.progress:
                print(json.dumps(asdict(row)), flush=True)
            if row.outcome == "timed out" or not row.full_duplex:
                lr = await _fresh_room(args, server.base_url, lr)
    finally:
        await lr.robot.close()
        server.stop()
    return {"condition": args.condition, "items": len(chosen), "echo_gain": args.echo_gain,
            "follow_after_ms": follow_after_ms, "policy": args.policy, "summary": summary(rows),
            "rows": [asdict(r) for r in rows]}


def words(args: argparse.Namespace) -> dict[str, Any]:
    """Each paused item cut at its pause (the first half with 200 ms of its pause, the rest with 300 ms before
    it): word error of the two transcripts joined against the two audios transcribed as one."""
    from botson.config import load_config
    from botson.ears.metrics import wer
    from botson.ears.stt import make_stt
    from botson.ears.turnset import build

    folder, items = build(Path(args.dir) if args.dir else None)
    stt = make_stt(load_config(None).ears)
    text_pairs, audio_pairs = [], []
    for item in [i for i in items if len(i.phrases_ms) > 1]:
        audio = read_wav(folder / item.files[args.condition]).resampled(SPEECH_RATE_HZ)
        cut_a, cut_b = int((item.phrases_ms[0][1] + 200) * 16), int((item.phrases_ms[1][0] - 300) * 16)
        first, rest = Audio(audio.samples[:cut_a], SPEECH_RATE_HZ), Audio(audio.samples[cut_b:], SPEECH_RATE_HZ)
        joined_text = f"{stt.transcribe(first)} {stt.transcribe(rest)}"
        joined_audio = stt.transcribe(Audio.concat([first, rest]))
        text_pairs.append((item.text, joined_text))
        audio_pairs.append((item.text, joined_audio))
    return {"condition": args.condition, "items": len(text_pairs),
            "wer_text_joined": round(wer(text_pairs), 4), "wer_audio_joined": round(wer(audio_pairs), 4)}


def main(argv: list[str] | None = None) -> int:
    """Command line: the items chosen, a JSON report."""
    parser = item_parser(__doc__.splitlines()[0], "clean")
    parser.add_argument("--skip", type=int, default=0, help="start at the Nth chosen item (resume a run)")
    parser.add_argument("--echo-gain", type=float, default=0.5, help="the robot's echo at the mic (1.0: as loud)")
    parser.add_argument("--follow-after-ms", type=float, default=0.0,
                        help="finished items: the new words this long after the last word (0: the window + 1 s)")
    parser.add_argument("--policy", default="", help='ears config overrides as JSON, e.g. {"rejoin_within_ms": 0}')
    parser.add_argument("--words", action="store_true", help="only compare the two ways to join the words")
    parser.add_argument("--progress", action="store_true", help="print each row as it is heard")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.words:
        print(json.dumps(words(args), indent=1))
        return 0
    report = asyncio.run(run(args))
    print(json.dumps(report, indent=1) if args.json else json.dumps(report["summary"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
