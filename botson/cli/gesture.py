"""`botson gesture list|play|time`: the host gesture library, played on any body by URI."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from botson.errors import DeviceError


def register(subparsers: Any) -> None:
    """Add `botson gesture` and its sub-commands."""
    parser = subparsers.add_parser("gesture", help="list, play and time the body's gestures")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    verbs.add_parser("list", help="the gesture library, validated against the joint limits").set_defaults(func=run_list)
    play = verbs.add_parser("play", help="play one gesture on a body")
    play.add_argument("name", help="greeting, happy, sad, serious, dance, a letter a..e, or a gesture .json file")
    _body_options(play)
    play.set_defaults(func=run_play)
    check = verbs.add_parser("check", help="check a gesture file (library or composed) against the body's limits")
    check.add_argument("file", help="a gesture .json file: the library format, or composed keyframes")
    check.add_argument("--json", action="store_true", help="print the verdict as JSON (exit 1 when refused)")
    check.set_defaults(func=run_check)
    compose = verbs.add_parser("compose", help="ask the configured model for a gesture for a line of text")
    compose.add_argument("text", nargs="?", default="", help="the line to gesture to")
    compose.add_argument("--measure", action="store_true",
                         help="compose for the built-in set of lines and count accepted/slowed/clamped/refused")
    compose.add_argument("--play", action="store_true", help="play the gesture on --body (a refused one is not played)")
    compose.add_argument("--model", help="brain model (default: botson.toml's brain.model)")
    _body_options(compose)
    compose.set_defaults(func=run_compose)
    timing = verbs.add_parser("time", help="play every gesture and compare its duration with its table")
    _body_options(timing)
    timing.add_argument("--plays", type=int, default=1, help="plays per gesture (seeds seed, seed+1, ...)")
    timing.set_defaults(func=run_time)


def _body_options(parser: argparse.ArgumentParser) -> None:
    """--body, --seed, --stream, --json."""
    parser.add_argument("--body", help="body URI (default: botson.toml's body.uri): sim://, serial:///dev/ttyACM0, serial://auto, firmware-sim://")
    parser.add_argument("--seed", type=int, default=None, help="randomization seed 0..65535 (default: random)")
    parser.add_argument("--stream", action="store_true", help="stream the host's keyframes even for built-in gestures")
    parser.add_argument("--json", action="store_true", help="print JSON")


def run_list(args: argparse.Namespace) -> int:
    """Print each gesture: letter, name, duration range over seeds, what it does."""
    from botson.body.gesture import duration_ms
    from botson.body.library import bundled

    for gesture in sorted(bundled().values(), key=lambda g: (not g.letter, g.letter, g.name)):
        seconds = [duration_ms(gesture.keyframes(seed)) / 1000 for seed in range(50)]
        print(f"{gesture.letter or '-'}  {gesture.name:<10} {min(seconds):.1f}-{max(seconds):.1f} s  {gesture.about}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Print the verdict on a gesture file: exit 0 when it can be played, else one line naming the problem."""
    from botson.body.check import check_file
    from botson.body.gesture import GestureError

    verdict = check_file(args.file)
    if args.json:
        print(json.dumps(verdict.as_dict()))
        return 0 if verdict.playable else 1
    if not verdict.playable:
        raise GestureError(verdict.problem)
    notes = f" ({'; '.join(verdict.notes)})" if verdict.notes else ""
    print(f"{verdict.name}: {verdict.verdict}, {len(verdict.frames)} frames, {verdict.total_ms} ms{notes}")
    return 0


def run_compose(args: argparse.Namespace) -> int:
    """Print the model's gesture for TEXT and its verdict (--play: and play it), or --measure the set."""
    import asyncio

    from botson.brain.factory import make_backends
    from botson.config import load_config
    from botson.errors import ConfigError

    if not args.text and not args.measure:
        raise ConfigError("gesture compose: give a line of text, or --measure")
    overrides = {"brain.model": args.model} if args.model else {}
    backends = make_backends(load_config(getattr(args, "config", None), overrides).brain)
    try:
        return asyncio.run(_measure(backends) if args.measure else _compose(args, backends))
    finally:
        for backend in backends:
            backend.close()


async def _measure(backends: list[Any]) -> int:
    """Print the verdict counts over the built-in lines (JSON)."""
    from botson.brain.compose import measure

    print(json.dumps(await measure(backends)))
    return 0


async def _compose(args: argparse.Namespace, backends: list[Any]) -> int:
    """Compose, print, and play if asked; exit 1 when the gesture was refused."""
    from botson.brain.compose import compose

    composed = await compose(backends, args.text)
    verdict = composed.verdict
    if args.json:
        print(json.dumps(composed.as_dict()))
    else:
        what = verdict.problem if not verdict.playable else f"{len(verdict.frames)} frames, {verdict.total_ms} ms"
        print(f"{verdict.verdict}: {what}")
        for frame in verdict.frames:
            print(f"  {frame.ms:>5} ms  " + " ".join(f"{a:>3}" for a in frame.angles))
    if args.play and verdict.playable:
        return await _play_verdict(args, verdict)
    return 0 if verdict.playable else 1


async def _play_verdict(args: argparse.Namespace, verdict: Any) -> int:
    """Play a checked gesture on --body and wait for it."""
    from botson.body.perform import perform

    body, bus, _ = _open_body(args)
    await _started(body, bus)
    try:
        played = await perform(body, verdict, fallback="")
        return 0 if played and await body.wait_idle(verdict.total_ms / 1000 + 30) else 1
    finally:
        await body.close()


def _open_body(args: argparse.Namespace) -> tuple[Any, Any, str]:
    """The body, its bus and a gesture name, from --body/--config and NAME (which may be a file)."""
    from botson.body.factory import make_body
    from botson.body.library import bundled, load_gesture
    from botson.config import load_config
    from botson.events import EventBus

    overrides = {"body.uri": args.body} if args.body else {}
    uri = load_config(getattr(args, "config", None), overrides).body.uri
    bus = EventBus()
    body = make_body(uri, bus)
    name = getattr(args, "name", "") or ""
    library = dict(bundled())
    if name.endswith(".json") and _composed(name):
        args.composed = name
    elif name.endswith(".json"):
        gesture = load_gesture(name)
        library[gesture.name] = gesture
        name, args.stream = gesture.name, True
    if hasattr(body, "library"):
        body.library = library
    if args.stream and hasattr(body, "stream_builtins"):
        body.stream_builtins = True
    return body, bus, name


async def _started(body: Any, bus: Any) -> None:
    """Start the body or raise DeviceError with the reason it gave."""
    from botson.events import StageError

    problems: list[str] = []
    bus.listen(lambda e: problems.append(e.message) if isinstance(e, StageError) else None)
    await body.start()
    if not body.available:
        await body.close()
        reason = problems[0] if problems else "voice only, it plays nothing; use --body sim:// or serial://auto"
        reason = reason.removesuffix("; going on voice-only")  # the robot goes on; this one-shot command stops
        raise DeviceError(f"body {body.name}: {reason}")


def run_play(args: argparse.Namespace) -> int:
    """Play one gesture and report its timing."""
    import asyncio

    return asyncio.run(_play(args))


def _composed(path: str) -> bool:
    """True for a gesture file of composed keyframes rather than the library format."""
    from botson.body.library import read_json

    table = read_json(Path(path))
    return not (isinstance(table, dict) and "moves" in table)


async def play_composed(body: Any, path: str, as_json: bool) -> int:
    """Check a composed gesture file and play what the check allows (refused: one line, exit 2)."""
    from botson.body.check import check_file
    from botson.body.gesture import GestureError
    from botson.body.perform import perform

    verdict = check_file(path)
    if not verdict.playable:
        raise GestureError(verdict.problem)
    played = await perform(body, verdict, fallback="")
    finished = bool(played) and await body.wait_idle(verdict.total_ms / 1000 + 30)
    row = {**verdict.as_dict(), "body": body.name, "finished": finished}
    print(json.dumps(row) if as_json else f"{verdict.name} on {body.name}: {verdict.verdict}, "
          f"{verdict.total_ms} ms, {'played' if finished else 'did not finish'}")
    return 0 if finished else 1


async def _play(args: argparse.Namespace) -> int:
    """Start, play, wait, print, close."""
    from botson.body.sim import next_seed
    from botson.body.timing import time_play

    body, bus, name = _open_body(args)
    await _started(body, bus)
    if getattr(args, "composed", None):
        try:
            return await play_composed(body, args.composed, args.json)
        finally:
            await body.close()
    try:
        seed = args.seed if args.seed is not None else next_seed(None, 0)
        timing = await time_play(body, bus, name, seed)
    finally:
        await body.close()
    _print([timing], args.json, body.name)
    return 0 if timing.wall_ms is not None else 1


def run_time(args: argparse.Namespace) -> int:
    """Play every built-in gesture and print table vs measured durations."""
    import asyncio

    return asyncio.run(_time(args))


async def _time(args: argparse.Namespace) -> int:
    """Time args.plays plays of each of the five gestures."""
    from botson.body.gesture import BUILT_IN
    from botson.body.timing import time_play

    body, bus, _ = _open_body(args)
    await _started(body, bus)
    base = args.seed if args.seed is not None else 1
    try:
        timings = [await time_play(body, bus, name, base + k) for name in BUILT_IN for k in range(args.plays)]
    finally:
        await body.close()
    _print(timings, args.json, body.name)
    return 0 if all(t.wall_ms is not None for t in timings) else 1


def _print(timings: list[Any], as_json: bool, body_name: str) -> None:
    """One line per play: table, wall and (firmware-sim) simulated durations."""
    if as_json:
        print(json.dumps([{**t.__dict__, "body": body_name} for t in timings]))
        return
    for t in timings:
        wall = f"{t.wall_ms:.0f} ms" if t.wall_ms is not None else "did not finish"
        simulated = f", simulated {t.simulated_ms:.0f} ms" if t.simulated_ms is not None else ""
        table = f"{t.table_ms:.0f} ms" if t.table_ms is not None else "the firmware's"
        print(f"{t.gesture:<9} seed {t.seed:<5} on {body_name}: table {table}, measured {wall}{simulated}")
