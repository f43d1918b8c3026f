"""The paper's fixture through `botson study report`: exactly the paper's figures, plus tests, charts and CSV."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from scipy import stats

from botson.cli.main import main
from botson.study.analysis import analyse
from botson.study.data import load_csv_dir, load_data, write_raw_csv
from botson.study.export import export_all
from botson.study.fixture import paper_fixture
from botson.study.load import load_study
from botson.study.stats import rank_sum, signed_rank

from .conftest import FIXTURE_DATA, PAPER_STUDY

PAPER_FIGURES = {"helpful_voice": "4.33", "helpful_botson": "2.83", "trust_preference": "3.00",
                 "gestures_engagement": "3.17", "comfort": "3.67"}


@pytest.fixture(scope="module")
def report_out(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, Path]:
    """Run the report command on the fixture once; its stdout and output folder."""
    out = tmp_path_factory.mktemp("report")
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["study", "report", str(PAPER_STUDY), "--data", str(FIXTURE_DATA), "--out", str(out)])
    assert code == 0
    return buffer.getvalue(), out


def test_report_prints_exactly_the_papers_figures(report_out: tuple[str, Path]) -> None:
    text, _ = report_out
    rows: dict[str, str] = {}
    for line in text.splitlines():
        words = line.split()
        if words and words[0] in PAPER_FIGURES:
            rows.setdefault(words[0], words[1])
    assert rows == PAPER_FIGURES
    assert "more_fun: botson 3/6" in text
    assert "orders botson -> voice-only: 3, voice-only -> botson: 3" in text


def test_report_writes_html_figures_and_csv(report_out: tuple[str, Path]) -> None:
    _, out = report_out
    page = (out / "report.html").read_text()
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) == 5 and "objective-measures.png" in pngs
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'src="{name}"' in page
    assert "<script" not in page and "<link" not in page and "http" not in page  # self-contained
    assert "rank-biserial" in page and "4.33" in page
    with (out / "survey_wide.csv").open() as handle:
        wide = list(csv.DictReader(handle))
    assert [r["participant"] for r in wide] == ["P01", "P02", "P03", "P04", "P05", "P06"]
    assert sum(int(r["helpful_voice"]) for r in wide) == 26
    with (out / "survey_long.csv").open() as handle:
        long = list(csv.DictReader(handle))
    assert len([r for r in long if r["item"] == "comfort"]) == 6


def test_paired_test_matches_scipy_and_effect_size_by_hand() -> None:
    analysis = analyse(load_study(PAPER_STUDY), load_data(FIXTURE_DATA))
    pair = analysis.pairs[0]
    voice = [pair.first.values[p] for p in analysis.participants]
    botson = [pair.second.values[p] for p in analysis.participants]
    expected = stats.wilcoxon(voice, botson, method="approx")  # tied differences: no exact p
    assert pair.test is not None and pair.test.method == "approx"
    assert pair.test.p == pytest.approx(expected.pvalue)
    assert pair.test.r_rank_biserial == 1.0  # every participant rated the voice-only agent higher


def test_rank_biserial_by_hand() -> None:
    test = signed_rank([1, -2, 3, 4])
    assert test is not None and test.method == "exact"
    assert test.r_rank_biserial == pytest.approx((1 + 3 + 4 - 2) / 10)
    split = rank_sum([1, 2, 3], [4, 5, 6])
    assert split is not None and split.r_rank_biserial == -1.0
    assert signed_rank([0, 0]) is None


def test_objective_measures_from_the_turn_logs() -> None:
    analysis = analyse(load_study(PAPER_STUDY), load_data(FIXTURE_DATA))
    botson, voice = analysis.measures
    assert botson.gestures == botson.turns > 0
    assert voice.gestures == 0
    assert botson.latency_ms.mean > voice.latency_ms.mean > 0
    assert 1 < voice.turns_per_minute < 5


def test_fixture_files_are_the_generator_output(tmp_path: Path) -> None:
    write_raw_csv(paper_fixture(), tmp_path)
    for name in ("conversations.csv", "turns.csv", "survey_answers.csv"):
        assert (tmp_path / name).read_text() == (FIXTURE_DATA / name).read_text(), name


def test_export_reads_back_to_the_same_analysis(tmp_path: Path) -> None:
    study = load_study(PAPER_STUDY)
    export_all(study, load_data(FIXTURE_DATA), tmp_path)
    again = analyse(study, load_csv_dir(tmp_path))
    assert {k: r.stats.mean for k, r in again.items.items()} == \
        {k: r.stats.mean for k, r in analyse(study, load_data(FIXTURE_DATA)).items.items()}


def test_report_without_data_says_what_to_do(tmp_path: Path, capsys) -> None:
    assert main(["study", "report", str(PAPER_STUDY), "--data", str(tmp_path)]) == 2
    assert "no study data" in capsys.readouterr().err


def test_export_command_writes_wide_long_and_raw_csv(tmp_path: Path, capsys) -> None:
    out = tmp_path / "export"
    assert main(["study", "export", str(PAPER_STUDY), "--data", str(FIXTURE_DATA), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.glob("*.csv"))
    assert names == ["conversation_measures.csv", "conversations.csv", "survey_answers.csv",
                     "survey_long.csv", "survey_wide.csv", "turns.csv"]
    with (out / "conversation_measures.csv").open() as handle:
        measures = list(csv.DictReader(handle))
    assert len(measures) == 12 and {m["condition"] for m in measures} == {"botson", "voice-only"}
    assert "wrote" in capsys.readouterr().out


def test_three_conditions_get_kruskal_wallis_order_effects(paper_text: str, write_study, tmp_path: Path) -> None:
    from botson.study.data import Dataset
    from botson.study.report import summary_lines, write_report

    extra = '\n[[conditions]]\nname = "random-gestures"\nbody = "sim://"\ngesture_mode = "random"\n'
    text = paper_text.replace("[counterbalancing]", extra + "\n[counterbalancing]")
    text = text.replace('method = "balanced"', 'method = "latin-square"')
    text = text.replace('orders = [["botson", "voice-only"], ["voice-only", "botson"]]\n', "")
    study = load_study(write_study(text))
    people = [f"P{n:02d}" for n in range(1, 7)]
    answers = [{"study": "paper-pilot", "participant": p, "item": "comfort", "value": str(1 + n % 5), "at": ""}
               for n, p in enumerate(people)]
    analysis = analyse(study, Dataset(answers=answers))
    effect = next(e for e in analysis.order_effects if e.item.id == "comfort")
    assert len(effect.groups) == 3 and effect.test is not None
    assert any("Kruskal-Wallis H=" in line for line in summary_lines(analysis))
    page = write_report(analysis, [], tmp_path).read_text()
    assert "random-gestures" in page and "objective-measures.png" not in page  # no turns logged: no chart
