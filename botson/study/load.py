"""Read a study file and refuse its errors with the file and line: `paper-pilot.toml:23: ...`."""

from __future__ import annotations

import dataclasses
import re
import tomllib
import typing
from pathlib import Path
from typing import Any

from botson.errors import ConfigError
from botson.study.lines import LineIndex
from botson.study.lines import Path as KeyPath
from botson.study.model import (
    GESTURE_MODES,
    ITEM_KINDS,
    METHODS,
    Condition,
    Counterbalancing,
    Study,
    StudyError,
    SurveyItem,
    Task,
)
from botson.study.orders import balance_problem, default_orders, order_problem, split_problem

SECTIONS = ("study", "task", "conditions", "counterbalancing", "survey")
STUDY_KEYS = ("name", "title", "participant_pattern", "keep_audio", "data_dir", "keep_frames")


class _Reader:
    """Validates one parsed study file, turning each problem into a StudyError at its line."""

    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.lines = LineIndex(text)

    def fail(self, where: KeyPath, message: str) -> StudyError:
        """An error naming the file and the line of `where`."""
        line = self.lines.line(where)
        return StudyError(f"{self.path.name}:{line}: {message}" if line else f"{self.path.name}: {message}")

    def build(self, cls: type, table: Any, where: KeyPath) -> Any:
        """A dataclass from a table: unknown keys, missing keys and wrong types name their line."""
        if not isinstance(table, dict):
            raise self.fail(where, f"'{_dotted(where)}' must be a table")
        hints = typing.get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.name not in ("path",)}
        for key in table:
            if key not in fields:
                raise self.fail((*where, key), f"unknown key '{key}' in [{_dotted(where)}]; "
                                f"allowed keys are {', '.join(fields)}")
        for name, f in fields.items():
            if name not in table and f.default is dataclasses.MISSING:
                raise self.fail(where, f"[{_dotted(where)}] needs '{name}'")
        values = {k: self.coerce(v, hints[k], (*where, k)) for k, v in table.items()}
        return cls(**values)

    def coerce(self, value: Any, kind: Any, where: KeyPath) -> Any:
        """One value checked against its field's type."""
        if typing.get_origin(kind) is tuple:
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise self.fail(where, f"{where[-1]} must be a list of strings")
            return tuple(value)
        if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        if kind is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if kind in (str, bool) and isinstance(value, kind):
            return value
        raise self.fail(where, f"{where[-1]} = {value!r}: expected {getattr(kind, '__name__', kind)}")

    def choice(self, value: str, allowed: tuple[str, ...] | list[str], where: KeyPath, what: str) -> None:
        """Refuse a value outside its allowed list."""
        if value not in allowed:
            raise self.fail(where, f"{what} '{value}' is not allowed; allowed: {', '.join(allowed)}")


def _dotted(where: KeyPath) -> str:
    """A path as TOML spells a table name."""
    return ".".join(str(p) for p in where if isinstance(p, str))


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every error names its line."""
    file = Path(path).expanduser()
    if not file.is_file():
        raise StudyError(f"study file {file} not found")
    text = file.read_text(encoding="utf-8")
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{file.name}: not valid TOML ({exc})") from None
    return _read(_Reader(file, text), file, table)


def _read(r: _Reader, file: Path, table: dict[str, Any]) -> Study:
    """The Study from a parsed file, section by section."""
    for key in table:
        if key not in SECTIONS:
            raise r.fail((key,), f"unknown section '{key}'; allowed: {', '.join(SECTIONS)}")
    head = _study_table(r, table.get("study", {}))
    conditions = _conditions(r, table.get("conditions"))
    names = [c.name for c in conditions]
    task = r.build(Task, table.get("task", {}), ("task",))
    if task.time_limit_s <= 0:
        raise r.fail(("task", "time_limit_s"), "time_limit_s must be more than 0 seconds")
    balance = _counterbalancing(r, table.get("counterbalancing", {}), names)
    items = _items(r, table.get("survey", {}), names)
    return Study(task=task, conditions=conditions, counterbalancing=balance, items=items,
                 path=file.resolve(), **head)


def _study_table(r: _Reader, table: Any) -> dict[str, Any]:
    """The [study] table's values."""
    if not isinstance(table, dict) or "name" not in table:
        raise r.fail(("study",), "[study] needs a name")
    for key in table:
        if key not in STUDY_KEYS:
            raise r.fail(("study", key), f"unknown key '{key}' in [study]; allowed keys are {', '.join(STUDY_KEYS)}")
    head = {k: table[k] for k in STUDY_KEYS if k in table}
    head.setdefault("title", head["name"])
    if not re.fullmatch(r"[A-Za-z0-9_\-]+", str(head["name"])):
        raise r.fail(("study", "name"), "name may hold letters, digits, '-' and '_' only")
    try:
        re.compile(head.get("participant_pattern", r"P\d+"))
    except re.error as exc:
        raise r.fail(("study", "participant_pattern"), f"participant_pattern is not a valid regex ({exc})") from None
    if " " in head.get("participant_pattern", ""):
        raise r.fail(("study", "participant_pattern"), "participant_pattern may not allow spaces (no names)")
    return head


CONDITION_TRIGGERS = ("button", "hands-free")
"""How a condition's conversation starts (left out: botson.toml's trigger)."""
CONDITION_DUPLEX = ("half", "full", "auto")
"""Whether the participant can interrupt the agent ('' keeps botson.toml's ears.duplex)."""
CONDITION_FACES = ("none", "web", "oled", "screen")
"""The robot's face in a condition (face.kind; '' keeps botson.toml's)."""


def _conditions(r: _Reader, rows: Any) -> tuple[Condition, ...]:
    """The [[conditions]]: at least one, unique names, known gesture modes."""
    if not isinstance(rows, list) or not rows:
        raise r.fail(("conditions",), "a study needs at least one [[conditions]] table")
    conditions = tuple(r.build(Condition, row, ("conditions", i)) for i, row in enumerate(rows))
    seen: set[str] = set()
    for i, c in enumerate(conditions):
        if c.name in seen:
            raise r.fail(("conditions", i, "name"), f"condition '{c.name}' is defined twice")
        seen.add(c.name)
        r.choice(c.gesture_mode, GESTURE_MODES, ("conditions", i, "gesture_mode"), "gesture_mode")
        if c.trigger:
            r.choice(c.trigger, CONDITION_TRIGGERS, ("conditions", i, "trigger"), "trigger")
        if c.duplex:
            r.choice(c.duplex, CONDITION_DUPLEX, ("conditions", i, "duplex"), "duplex")
        if c.face:
            r.choice(c.face, CONDITION_FACES, ("conditions", i, "face"), "face")
        _check_agent(r, c, ("conditions", i))
        _check_body(r, c.body, ("conditions", i, "body"))
    return conditions


def _check_body(r: _Reader, uri: str, where: KeyPath) -> None:
    """The body URI is one make_body accepts (checked offline: no port is opened)."""
    from botson.body.factory import check_uri

    if "://" not in uri:
        raise r.fail(where, f"body = '{uri}': expected a URI like sim://, none://, serial:///dev/ttyACM0")
    try:
        check_uri(uri)
    except ConfigError as exc:
        raise r.fail(where, str(exc).replace("body.uri = ", "body = ", 1)) from None


def _check_agent(r: _Reader, c: Condition, where: KeyPath) -> None:
    """The condition's profile loads and its voice is one Botson has."""
    from botson.profile import VOICES, load_profile

    try:
        load_profile(c.profile)
    except ConfigError as exc:
        raise r.fail((*where, "profile"), str(exc)) from None
    if c.voice:
        r.choice(c.voice, VOICES, (*where, "voice"), "voice")
    if c.model and c.model != "embedded":
        _check_model(r, c.model, (*where, "model"))


def _check_model(r: _Reader, model: str, where: KeyPath) -> None:
    """The model is one of the forms the brain knows (checked offline: nothing is contacted)."""
    from dataclasses import replace

    from botson.brain.factory import is_realtime, remote_settings
    from botson.config import BrainConfig

    if is_realtime(model):
        return
    try:
        remote_settings(replace(BrainConfig(), azure_endpoint="https://endpoint.invalid"), model, "model")
    except ConfigError as exc:
        raise r.fail(where, str(exc)) from None


def _counterbalancing(r: _Reader, table: Any, names: list[str]) -> Counterbalancing:
    """The orders: given or made by the method, each a permutation, balanced when balance is asked."""
    if not isinstance(table, dict):
        raise r.fail(("counterbalancing",), "[counterbalancing] must be a table")
    method = table.get("method", "balanced")
    r.choice(method, METHODS, ("counterbalancing", "method"), "method")
    raw = table.get("orders")
    orders = default_orders(method, names) if raw is None else _orders(r, raw, names)
    where = ("counterbalancing", "orders")
    if method != "fixed" and (problem := balance_problem(orders, names)):
        raise r.fail(where, f"{problem} (method = '{method}' asks for balance)")
    participants = table.get("participants", 0)
    if not isinstance(participants, int) or participants < 0:
        raise r.fail(("counterbalancing", "participants"), "participants must be a whole number")
    if method != "fixed" and (problem := split_problem(participants, orders)):
        raise r.fail(("counterbalancing", "participants"), problem)
    unknown = set(table) - {"method", "orders", "participants"}
    if unknown:
        raise r.fail(("counterbalancing", sorted(unknown)[0]), f"unknown key '{sorted(unknown)[0]}' in "
                     "[counterbalancing]; allowed keys are method, orders, participants")
    return Counterbalancing(method=method, orders=tuple(orders), participants=participants)


def _orders(r: _Reader, raw: Any, names: list[str]) -> list[tuple[str, ...]]:
    """Explicit orders: a list of lists of condition names."""
    where = ("counterbalancing", "orders")
    if not isinstance(raw, list) or not raw or not all(isinstance(o, list) for o in raw):
        raise r.fail(where, "orders must be a list of condition lists, e.g. [[\"a\", \"b\"], [\"b\", \"a\"]]")
    for order in raw:
        if problem := order_problem(tuple(order), names):
            raise r.fail(where, problem)
    return [tuple(o) for o in raw]


def _items(r: _Reader, survey: Any, names: list[str]) -> tuple[SurveyItem, ...]:
    """The [[survey.items]], each checked for its kind."""
    rows = survey.get("items", []) if isinstance(survey, dict) else None
    if not isinstance(rows, list):
        raise r.fail(("survey",), "[[survey.items]] must be an array of tables")
    items = tuple(r.build(SurveyItem, row, ("survey", "items", i)) for i, row in enumerate(rows))
    seen: set[str] = set()
    for i, item in enumerate(items):
        where: KeyPath = ("survey", "items", i)
        if item.id in seen:
            raise r.fail((*where, "id"), f"survey item '{item.id}' is defined twice")
        seen.add(item.id)
        _check_item(r, item, where, names)
    _check_pairs(r, items)
    return items


def _check_item(r: _Reader, item: SurveyItem, where: KeyPath, names: list[str]) -> None:
    """One item's kind, scale, anchors and condition references."""
    r.choice(item.kind, ITEM_KINDS, (*where, "kind"), "kind")
    for key in ("condition", "low", "high"):
        value = getattr(item, key)
        if value and value not in names:
            raise r.fail((*where, key), f"condition '{value}' is not defined; defined: {', '.join(names)}")
    if item.scaled:
        if not 2 <= item.points <= 11:
            raise r.fail((*where, "points"), "points must be from 2 to 11")
        if len(item.anchors) not in (2, item.points):
            raise r.fail((*where, "anchors") if item.anchors else where,
                         f"{item.kind} item '{item.id}' needs anchors: the labels of 1 and {item.points} "
                         f"(or one per point), e.g. anchors = [\"Not at all\", \"Very much\"]")
    if item.kind == "preference" and not (item.low and item.high and item.low != item.high):
        raise r.fail(where, f"preference item '{item.id}' needs low and high: the two conditions 1 and "
                     f"{item.points} stand for (e.g. low = \"voice-only\", high = \"botson\")")
    if item.kind == "choice" and len(item.options) < 2:
        raise r.fail(where, f"choice item '{item.id}' needs at least two options")


def _check_pairs(r: _Reader, items: tuple[SurveyItem, ...]) -> None:
    """Paired items come two by two, on the same scale, rating different conditions."""
    groups: dict[str, list[int]] = {}
    for i, item in enumerate(items):
        if item.pair:
            groups.setdefault(item.pair, []).append(i)
    for pair, members in groups.items():
        first = items[members[0]]
        if len(members) != 2:
            raise r.fail(("survey", "items", members[-1], "pair"),
                         f"pair '{pair}' has {len(members)} items; a paired comparison needs exactly two")
        second = items[members[1]]
        if not (first.scaled and second.scaled and first.points == second.points):
            raise r.fail(("survey", "items", members[1], "pair"), f"pair '{pair}': both items need the same 1..N scale")
        if not first.condition or first.condition == second.condition:
            raise r.fail(("survey", "items", members[1], "pair"),
                         f"pair '{pair}': each item rates a different condition (set condition on both)")
