"""Fixtures: the real firmware running in simavr, and a line link to it over its pty."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from .helpers import Board, require_sim, start_board


@pytest.fixture(scope="session")
def board() -> Iterator[Board]:
    """One simulated board shared by the tests (state is reset with Board.settle)."""
    require_sim()
    sim, link, banner = start_board()
    yield Board(sim, link, banner)
    link.close()
    sim.__exit__(None, None, None)


@pytest.fixture()
def idle_board(board: Board) -> Board:
    """The shared board, idle at rest."""
    board.settle()
    return board
