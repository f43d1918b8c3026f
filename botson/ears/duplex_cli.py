"""Duplex: barge-in and self-hearing over echo gains and delays (`botson eval duplex`'s options and runs).

Through the real turn loop by default (botson.conversation.duplex_eval), at the ears level with --ears-only
(botson.ears.duplex_eval), or each canceller's double-talk loss with --double-talk (botson.ears.double_talk).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys

from botson.config import EarsConfig, VoiceConfig
from botson.ears.bargein import PAUSE_AFTER_MS
from botson.ears.base import SpeechToText
from botson.ears.duplex_eval import evaluate_condition, table
from botson.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `botson eval duplex`."""
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--gains", default="0.25,0.5,1.0", help="echo gains to sweep (1.0: as loud as the person)")
    parser.add_argument("--delays-ms", default="20,80", help="speaker-to-mic delays to sweep, milliseconds")
    parser.add_argument("--turns", type=int, default=20, help="turns per condition (each run quiet and with a barge-in)")
    parser.add_argument("--wer-turns", type=int, default=5, help="barge-in turns per condition whose words are recognised")
    parser.add_argument("--min-speech-ms", type=int, default=EarsConfig().barge_in_min_speech_ms,
                        help="speech that counts as a barge-in (ears.barge_in_min_speech_ms)")
    parser.add_argument("--pause-after-ms", type=int, default=PAUSE_AFTER_MS,
                        help="ears-only: pitched speech that pauses the voice (the detector's PAUSE)")
    parser.add_argument("--robot-stops", action="store_true",
                        help="fade the reply out at the detection, as the turn loop does (else it talks on)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--echo-cancel", default=EarsConfig().echo_cancel,
                        help="ears.echo_cancel engines to compare, comma-separated (webrtc+speex, webrtc, speex)")
    parser.add_argument("--ears-only", action="store_true",
                        help="frame-level sweep of room -> canceller -> detector, faster than real time (no turn loop)")
    parser.add_argument("--double-talk", action="store_true",
                        help="how much of the person each canceller keeps while the robot talks over them, dB")
    parser.add_argument("--runs", type=int, default=3, help="runs per condition, seeds --seed, --seed+1, ... (medians are reported)")
    parser.add_argument("--barge-ins", type=int, default=5, help="turn loop: turns where the person cuts in, per run")
    parser.add_argument("--quiet", type=int, default=3, help="turn loop: turns where the person only listens, per run")
    parser.add_argument("--noises", type=int, default=3, help="turn loop: turns with a cough, a door or a short word")
    parser.add_argument("--speaker-rate-hz", type=int, default=22050, help="turn loop: the fake speaker's rate")


def run(args: argparse.Namespace) -> int:
    """Run every condition and print the table (or JSON)."""
    from botson.ears.stt import make_stt

    if args.double_talk:
        return run_double_talk(args)
    if not args.ears_only:
        return run_loop(args, make_stt(EarsConfig()))

    from botson.conversation.duplex_eval import median_rows

    stt = make_stt(EarsConfig()) if args.wer_turns > 0 else None
    runs = []
    for run_index in range(args.runs):
        runs.append([asyncio.run(evaluate_condition(gain, delay_ms, args.turns, args.wer_turns, stt, args.min_speech_ms,
                                                    args.seed + run_index, args.robot_stops, args.pause_after_ms,
                                                    engine))
                     for engine, gain, delay_ms in _conditions(args)])
    medians = median_rows(runs, heard_key="heard_while_talking")
    print(json.dumps({"medians": medians, "runs": runs}, indent=1) if args.json else table(medians))
    return 0


def run_double_talk(args: argparse.Namespace) -> int:
    """How much of the person each canceller keeps while the robot talks (botson.ears.double_talk), per run."""
    from botson.ears.double_talk import double_talk, double_talk_table

    engines = sorted({part for engine, _, _ in _conditions(args) for part in engine.split("+")}, reverse=True)
    rows = [double_talk(engine, gain, delay_ms, args.turns, args.seed + run_index)
            for engine in engines for gain in _floats(args.gains) for delay_ms in _floats(args.delays_ms)
            for run_index in range(args.runs)]
    print(json.dumps(rows, indent=1) if args.json else double_talk_table(rows))
    return 0


def run_loop(args: argparse.Namespace, stt: SpeechToText) -> int:
    """Every (gain, delay) through the turn loop, --runs times each; print the medians."""
    from botson.conversation import duplex_eval as loop
    from botson.profile import load_profile
    from botson.voice.tts import make_tts

    tts = make_tts(VoiceConfig(), load_profile("botson"))
    plan = loop.plan_turns(args.barge_ins, args.quiet, args.noises)
    runs = []
    for run_index in range(args.runs):
        rows = []
        for engine, gain, delay_ms in _conditions(args):
            rows.append(asyncio.run(loop.evaluate_condition(gain, delay_ms, plan, stt, tts, args.speaker_rate_hz,
                                                            args.seed + run_index, engine)))
            print(f"botson eval duplex: run {run_index + 1}/{args.runs}, {engine}, gain {gain}, delay {delay_ms:.0f} ms: "
                  f"{rows[-1]['missed_barge_ins']} missed, {rows[-1]['self_interruptions']} self-interruptions",
                  file=sys.stderr, flush=True)
        runs.append(rows)
    medians = loop.median_rows(runs)
    print(json.dumps({"medians": medians, "runs": runs}, indent=1) if args.json else loop.loop_table(medians))
    return 0


def _conditions(args: argparse.Namespace) -> list[tuple[str, float, float]]:
    """Every (echo canceller, gain, delay) to run; an unknown canceller is refused in one line."""
    from botson.ears.echo import ECHO_ENGINES

    engines = [e.strip() for e in args.echo_cancel.split(",") if e.strip()]
    for engine in engines:
        if engine not in ECHO_ENGINES or engine == "none":
            raise ConfigError(f"botson eval duplex --echo-cancel {engine!r}: allowed values are "
                              f"{', '.join(e for e in ECHO_ENGINES if e != 'none')}")
    return [(e, g, d) for e in engines for g in _floats(args.gains) for d in _floats(args.delays_ms)]


def _floats(text: str) -> list[float]:
    """'0.5,1' -> [0.5, 1.0]."""
    return [float(v) for v in text.split(",") if v.strip()]
