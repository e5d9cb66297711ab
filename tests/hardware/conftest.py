import pytest

from hw_helpers import MOUNTING


@pytest.fixture
def vboard():
    """A virtual board with the torso held in the air and a non-trivial mounting."""
    from realant_edu.hardware.virtual_board import VirtualBoard

    board = VirtualBoard(mounting=MOUNTING, hold_torso=True)
    board.start()
    yield board
    board.stop()


@pytest.fixture
def driver(vboard):
    from realant_edu.hardware.driver import Board

    b = Board(vboard.port, MOUNTING)
    yield b
    b.close()

