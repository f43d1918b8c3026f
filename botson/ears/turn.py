"""Is the person's turn over? One verdict (COMPLETE or INCOMPLETE, with a probability) from several engines.

Engines: `silence` (the paper's rule: any pause long enough ends the turn),
`words` (the eager transcript's punctuation and last word) and `model` (Smart
Turn v3.2, an audio model of intonation and rhythm shipped in the pipecat-ai
wheel; only its ONNX file is used, with this project's own features and one
onnxruntime call). end_of_turn.EndOfTurn combines them into one decision.
"""

from __future__ import annotations

import enum
import functools
import importlib.util
import re
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from botson.ears.transcript import (
    MIN_FINISHED_WORDS,
    OPEN_ENDINGS,
    SHORT_ANSWERS,
    without_looped_tail,
)
from botson.errors import ConfigError, ModelMissingError

TURN_ENGINES = ("silence", "words", "model")
SMART_TURN_PACKAGE = "pipecat.audio.turn.smart_turn.data"
SMART_TURN_FILE = "smart-turn-v3.2-cpu.onnx"


class Verdict(enum.Enum):
    """An engine's reading of the turn so far."""

    COMPLETE = "complete"
    INCOMPLETE = "incomplete"


@dataclass(frozen=True)
class TurnJudgement:
    """A verdict and how sure the engine is that the turn is complete."""

    verdict: Verdict
    probability: float
    """Probability that the turn is complete, 0 to 1."""

    @classmethod
    def from_probability(cls, probability: float, threshold: float = 0.5) -> TurnJudgement:
        """COMPLETE above the threshold."""
        return cls(Verdict.COMPLETE if probability > threshold else Verdict.INCOMPLETE, probability)


class TurnEngine(Protocol):
    """Judges a pause from the audio so far (16 kHz float) and the transcript so far ('' if none yet)."""

    name: str

    def judge(self, samples: np.ndarray, text: str) -> TurnJudgement:
        """The verdict on the turn as it stands."""
        ...


class SilenceTurn:
    """The paper's rule: every pause is an end; only its length matters."""

    name = "silence"

    def judge(self, samples: np.ndarray, text: str) -> TurnJudgement:
        """Always COMPLETE."""
        return TurnJudgement(Verdict.COMPLETE, 1.0)


def words_verdict(text: str) -> Verdict | None:
    """INCOMPLETE for '...', ',' or an open last word, COMPLETE for . ? ! after 2+ words or a short answer, else None.

    An open word before '?' counts too: Whisper writes 'What do you know about?' at a pause inside
    the question far more often than a person asks 'Where are you from?' (which then waits longer).
    A tail where Whisper starts the transcript again and breaks off is not the person's: it is left out."""
    text = without_looped_tail(text).strip()
    words = re.findall(r"[a-z0-9']+", text.lower())
    if not words:
        return None
    if text.endswith(("..", "\u2026", ",", "-")) or words[-1] in OPEN_ENDINGS:
        return Verdict.INCOMPLETE
    if text.endswith((".", "?", "!")) and len(words) >= MIN_FINISHED_WORDS:
        return Verdict.COMPLETE
    if len(words) == 1 and words[0] in SHORT_ANSWERS:
        return Verdict.COMPLETE
    return None


def looped(text: str) -> bool:
    """True when the transcript ends in Whisper's looped tail: its words say less than they seem.

    Measured on the turn set, the loop comes at a finished turn's end (13 times) and at a pause inside
    a sentence (7, where Whisper first wrote the fragment as a sentence): the end-of-turn decision then
    ends the turn quickly only when the turn model is sure too (TurnPolicy.looped_p)."""
    return without_looped_tail(text) != text


class WordsTurn:
    """Reads the eager transcript: Whisper writes '...' and ends on 'and', 'the', 'um' when a thought is open."""

    name = "words"

    def judge(self, samples: np.ndarray, text: str) -> TurnJudgement:
        """1.0 when the words read finished, 0.0 when they promise more, 0.5 when they say neither."""
        verdict = words_verdict(text)
        return TurnJudgement(verdict or Verdict.INCOMPLETE, {Verdict.COMPLETE: 1.0, Verdict.INCOMPLETE: 0.0,
                                                             None: 0.5}[verdict])


def smart_turn_path() -> Path:
    """The Smart Turn v3.2 ONNX file inside the installed pipecat-ai wheel, found without importing pipecat."""
    try:
        spec = importlib.util.find_spec("pipecat")
    except (ImportError, ValueError):
        spec = None
    folders = list(spec.submodule_search_locations or []) if spec else []
    for folder in folders:
        path = Path(folder, *SMART_TURN_PACKAGE.split(".")[1:], SMART_TURN_FILE)
        if path.is_file():
            return path
    raise ModelMissingError(f"ears.turn_engine = 'model' needs {SMART_TURN_FILE}: "
                            "pip install --no-deps pipecat-ai (scripts/setup.sh does)")


class SmartTurnModel:
    """Smart Turn v3.2: the last 8 s as Whisper log-mel features, one onnxruntime call, P(turn complete)."""

    name = "model"

    def __init__(self, path: Path | None = None, threads: int = 1) -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        self._session: Any = ort.InferenceSession(str(path or smart_turn_path()), options,
                                                  providers=["CPUExecutionProvider"])
        self._input = self._session.get_inputs()[0].name
        self._lock = threading.Lock()

    def probability(self, samples: np.ndarray) -> float:
        """P(the turn is complete) for 16 kHz float audio ending now."""
        from botson.ears.melspec import turn_features

        features = turn_features(samples)
        with self._lock:
            out = self._session.run(None, {self._input: features})
        return float(np.asarray(out[0]).reshape(-1)[0])

    def judge(self, samples: np.ndarray, text: str) -> TurnJudgement:
        """COMPLETE above 0.5, as the model was trained."""
        return TurnJudgement.from_probability(self.probability(samples))


@functools.cache
def shared_smart_turn() -> SmartTurnModel:
    """One Smart Turn session per process (it is thread-safe behind its lock; loading takes 0.1 to 0.3 s)."""
    return SmartTurnModel()


def make_turn_engine(name: str) -> TurnEngine:
    """The turn engine named by ears.turn_engine."""
    if name == "model":
        return shared_smart_turn()
    if name == "words":
        return WordsTurn()
    if name == "silence":
        return SilenceTurn()
    raise ConfigError(f"ears.turn_engine = {name!r}: allowed values are {', '.join(TURN_ENGINES)}")
