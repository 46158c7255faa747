"""The game states of the AIBirds protocol (reply byte of getState, MID 12)."""

from __future__ import annotations

import enum


class GameState(enum.IntEnum):
    """What the game shows; the value is the byte the server sends.

    0-7 are the original AIBirds states; 8-13 are the SAIL-ON / Science Birds additions
    (named as in the organisers' Python client), sent only by Science Birds servers.

    >>> GameState(5).name, GameState(13).name
    ('PLAYING', 'EVALUATION_TERMINATED')
    """

    UNKNOWN = 0
    MAIN_MENU = 1
    EPISODE_MENU = 2
    LEVEL_SELECTION = 3
    LOADING = 4
    PLAYING = 5
    WON = 6
    LOST = 7
    NEWTESTSET = 8
    NEWTRAININGSET = 9
    RESUMETRAINING = 10
    NEWTRIAL = 11
    REQUESTNOVELTYLIKELIHOOD = 12
    EVALUATION_TERMINATED = 13


#: The highest state byte of each server family: a higher byte is a stream out of step.
MAX_STATE_AIBIRDS = GameState.LOST
MAX_STATE_SCIENCEBIRDS = GameState.EVALUATION_TERMINATED
