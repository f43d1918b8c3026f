"""`botson study validate|run|report|export|withdraw`: define, run and analyse a user study."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson study` and its verbs."""
    parser = subparsers.add_parser("study", help="run and analyse a user study (validate, run, report, export, withdraw)")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    _add(verbs, "validate", "check a study file and show its design", _validate)
    run = _add(verbs, "run", "run one participant's session", _run)
    run.add_argument("--participant", required=True, help="pseudonymous ID, e.g. P07")
    run.add_argument("--script", help="scripted participant (TOML/JSON): lines per condition and survey answers")
    run.add_argument("--text", action="store_true", help="the participant types instead of speaking")
    run.add_argument("--resume", action="store_true",
                     help="finish a broken-off session: skip conditions already logged and answers already given")
    run.add_argument("--data", help="data folder (default: the study file's data_dir)")
    run.add_argument("--survey", choices=("terminal", "web"), default="terminal",
                     help="where the participant answers the survey (web: a form on 127.0.0.1)")
    run.add_argument("--survey-port", type=int, default=8766, help="port of the web survey form")
    run.add_argument("--speaker", help="output device for the agents' voices; 'none' records instead of playing")
    report = _add(verbs, "report", "write the HTML report, figures and CSVs", _report)
    report.add_argument("--data", help="data folder: a study.sqlite or an export's CSVs (default: data_dir)")
    report.add_argument("--out", help="report folder (default: DATA/report)")
    export = _add(verbs, "export", "write the study's data as CSV for R or SPSS", _export)
    export.add_argument("--data", help="data folder (default: the study file's data_dir)")
    export.add_argument("--out", required=True, help="folder for the CSV files")
    withdraw = _add(verbs, "withdraw", "delete one participant's data (withdrawal of consent)", _withdraw)
    withdraw.add_argument("--participant", required=True, help="pseudonymous ID, e.g. P03")
    withdraw.add_argument("--data", help="data folder (default: the study file's data_dir)")
    from botson.cli.legibility import add_verbs as add_legibility_verbs

    add_legibility_verbs(verbs)


def _add(verbs: Any, name: str, help_text: str, func: Any) -> argparse.ArgumentParser:
    """One verb with the STUDY argument."""
    parser: argparse.ArgumentParser = verbs.add_parser(name, help=help_text)
    parser.add_argument("study", metavar="STUDY", help="the study file (TOML)")
    parser.set_defaults(func=func)
    return parser


def _validate(args: argparse.Namespace) -> int:
    """Print the design of a valid study file (errors exit non-zero naming the line)."""
    from botson.study.load import load_study
    from botson.study.summary import design_lines

    study = load_study(args.study)
    print("\n".join(design_lines(study)))
    return 0


def _run(args: argparse.Namespace) -> int:
    """Run one participant: conditions in their order, each with its timer, then the survey."""
    from botson.study.session import run_session_cli

    return run_session_cli(args)


def _report(args: argparse.Namespace) -> int:
    """Analyse the study's data and write the report."""
    from botson.cli.common import output_folder
    from botson.study.report import report_cli

    if args.out:
        output_folder(args.out)
    return report_cli(args)


def _export(args: argparse.Namespace) -> int:
    """Write the study's data as CSV."""
    from botson.cli.common import output_folder
    from botson.study.export import export_cli

    output_folder(args.out)
    return export_cli(args)


def _withdraw(args: argparse.Namespace) -> int:
    """Delete one participant's data."""
    from botson.study.store import withdraw_cli

    return withdraw_cli(args)
