"""The other half of the library's new gestures in the firmware (see test_library_gestures.py)."""

from __future__ import annotations

import pytest

from .helpers import Board
from .test_library_gestures import LIBRARY, check_one_play

SECOND_HALF = LIBRARY[1::2]


@pytest.mark.parametrize("name", SECOND_HALF)
def test_the_board_plays_the_other_library_gestures_to_their_extremes_and_within_limits(idle_board: Board, name: str) -> None:
    check_one_play(idle_board, name)
