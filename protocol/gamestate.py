"""The game states of the AIBirds protocol (reply byte of getState, MID 12)."""

from __future__ import annotations

import enum


class GameState(enum.IntEnum):
    """What the game shows; the value is the byte the server sends.

    >>> GameState(5).name
    'PLAYING'
    """

    UNKNOWN = 0
    MAIN_MENU = 1
    EPISODE_MENU = 2
    LEVEL_SELECTION = 3
    LOADING = 4
    PLAYING = 5
    WON = 6
    LOST = 7
