"""Line numbers for TOML paths: tables, arrays of tables, keys, and nothing inside multi-line strings."""

from __future__ import annotations

from botson.study.lines import LineIndex

TEXT = '''[study]
name = "x"
note = """
fake = 1
[[conditions]]
"""

[[conditions]]
name = "a"

[[conditions]]
name = "b"
orders = [
  ["a", "b"],
]
'''


def test_keys_and_array_elements_have_their_lines() -> None:
    index = LineIndex(TEXT)
    assert index.line(("study", "name")) == 2
    assert index.line(("conditions", 0, "name")) == 9
    assert index.line(("conditions", 1, "name")) == 12
    assert index.line(("conditions", 1, "orders")) == 13


def test_text_inside_multiline_strings_is_not_a_key() -> None:
    index = LineIndex(TEXT)
    assert index.line(("study", "fake")) == 1  # falls back to the [study] header
    assert index.line(("conditions", 0)) == 8


def test_missing_paths_fall_back_to_the_nearest_table_or_zero() -> None:
    index = LineIndex(TEXT)
    assert index.line(("conditions", 1, "profile")) == 11
    assert index.line(("survey", "items", 0)) == 0
