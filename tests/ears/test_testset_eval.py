"""The hearing test set (a small slice, built for real) and `botson eval ears` on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from botson.audio import read_wav
from botson.cli.main import main
from botson.ears.metrics import percentile, wer, word_errors
from botson.ears.testset import CONDITIONS, Item, build, load_manifest


@pytest.fixture(scope="module")
def small_set(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Item]]:
    """Two texts, each by a piper and an espeak voice, in every condition."""
    return build(tmp_path_factory.mktemp("earsset"), limit=2)


def test_set_has_both_voice_families_and_true_boundaries(small_set: tuple[Path, list[Item]]) -> None:
    folder, items = small_set
    assert len(items) == 4
    assert {i.voice.split("-")[0] for i in items} == {"piper", "espeak"}
    for item in items:
        assert set(item.files) == set(CONDITIONS)
        assert item.speech_start_ms >= 400 and item.duration_ms - item.speech_end_ms >= 2400
        pauses = [b[0] - a[1] for a, b in zip(item.phrases_ms, item.phrases_ms[1:], strict=False)]
        assert all(300 <= p <= 700 for p in pauses)
        assert len(item.phrases_ms) == 1 or pauses


def test_noise_is_at_the_stated_snr(small_set: tuple[Path, list[Item]]) -> None:
    folder, items = small_set
    item = items[0]
    clean = read_wav(folder / item.files["clean"]).samples.astype(np.float64)
    noisy = read_wav(folder / item.files["snr10"]).samples.astype(np.float64)
    a, b = (int(v * 16) for v in item.phrases_ms[0])
    snr_db = 10 * np.log10(np.mean(clean[a:b] ** 2) / np.mean((noisy - clean) ** 2))
    assert 8 <= snr_db <= 12


def test_manifest_round_trips_and_build_is_cached(small_set: tuple[Path, list[Item]]) -> None:
    folder, items = small_set
    assert load_manifest(folder) == items
    stamp = (folder / "manifest.json").stat().st_mtime_ns
    assert build(folder)[1] == items
    assert (folder / "manifest.json").stat().st_mtime_ns == stamp


def test_eval_ears_endpointing_in_every_condition(small_set: tuple[Path, list[Item]],
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    folder, _ = small_set
    assert main(["eval", "ears", "--dir", str(folder), "--json", "--end-silence-ms", "300,1000",
                 "--transcribe-at", "none"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["condition"], r["end_silence_ms"]) for r in rows] == [
        (c, s) for c in CONDITIONS for s in (300, 1000)]
    clean_long = rows[1]
    assert clean_long["detected"] == 4 and clean_long["false_cutoffs"] == 0
    assert 900 <= clean_long["end_delay_ms"]["median"] <= 1200
    assert rows[0]["false_cutoffs"] >= 1, "300 ms end silence cuts inside 300-700 ms pauses"
    assert all("wer" not in r for r in rows)


@pytest.mark.slow
def test_eval_ears_recognition_on_clean_speech(small_set: tuple[Path, list[Item]],
                                               capsys: pytest.CaptureFixture[str]) -> None:
    folder, _ = small_set
    assert main(["eval", "ears", "--dir", str(folder), "--conditions", "clean", "--end-silence-ms", "1000",
                 "--transcribe-at", "1000"]) == 0
    table = capsys.readouterr().out
    row = next(line for line in table.splitlines() if line.startswith("clean"))
    wer_percent = float(row.split("%")[0].split()[-1])
    assert wer_percent < 50


def test_word_error_rate() -> None:
    assert word_errors("hello robot how are you", "Hello, robot! How are you?") == 0
    assert word_errors("hello robot", "hello") == 1
    assert word_errors("a b c", "a x c d") == 2
    assert wer([("a b", "a b"), ("c d", "")]) == 0.5
    assert percentile([1.0, 2.0, 3.0], 50) == 2.0 and percentile([], 95) is None


def test_eval_ears_adaptive_rows(small_set: tuple[Path, list[Item]], capsys: pytest.CaptureFixture[str]) -> None:
    folder, _ = small_set
    assert main(["eval", "ears", "--dir", str(folder), "--json", "--conditions", "clean", "--end-silence-ms",
                 "800", "--transcribe-at", "800", "--adaptive", "400"]) == 0
    fixed, adaptive = json.loads(capsys.readouterr().out)
    assert "short_end_silence_ms" not in fixed and adaptive["short_end_silence_ms"] == 400
    assert adaptive["ended_early"] >= 1, "a finished sentence ends at the short silence"
    assert adaptive["end_delay_ms"]["median"] < fixed["end_delay_ms"]["median"]
    assert "wer" in adaptive and adaptive["end_delay_real_ms"]["median"] is not None
