"""The cell types of a representation R: one table for vision, the planner and the strategy.

A **representation** is an (H, W, 3) uint8 image in the encoding of *Behind The Corner*
(``../shared/btc/README.md``): channel 0 is a :class:`Cell` id, channels 1–2 the outward unit
normal of an obstacle edge scaled by 127 and stored as ``(n_x + 127, n_y + 127)`` in image
coordinates (screen px, y down); ``(0, 0)`` means "no edge here".

>>> Cell.PIG, int(Cell.TNT), Cell(11).name
(<Cell.PIG: 9>, 18, 'WOOD')
>>> MATERIAL_CELLS["stone"], BIRD_CELLS["blue"]
(<Cell.STONE: 12>, <Cell.BLUE: 6>)
>>> Cell.SLING in FLIGHT_FREE, Cell.WOOD in BLOCKS
(True, True)
"""

from __future__ import annotations

from enum import IntEnum


class Cell(IntEnum):
    """Type id of a representation pixel (channel 0)."""

    BACKGROUND = 0
    GROUND = 1
    HILL = 2
    SLING = 3
    RED = 4
    YELLOW = 5
    BLUE = 6
    BLACK = 7
    WHITE = 8
    PIG = 9
    ICE = 10
    WOOD = 11
    STONE = 12
    TNT = 18


#: Bird type name → its cell id.
BIRD_CELLS: dict[str, Cell] = {
    "red": Cell.RED, "yellow": Cell.YELLOW, "blue": Cell.BLUE, "black": Cell.BLACK,
    "white": Cell.WHITE,
}
#: Block material name → its cell id.
MATERIAL_CELLS: dict[str, Cell] = {"ice": Cell.ICE, "wood": Cell.WOOD, "stone": Cell.STONE}
#: Block materials (the destructible structure), without TNT.
BLOCKS: tuple[Cell, ...] = (Cell.ICE, Cell.WOOD, Cell.STONE)
#: Cells a flying bird passes through: background, the sling and the birds on or near it (the
#: launch point sits on sling and bird pixels, so they must not count as obstacles).
FLIGHT_FREE: tuple[Cell, ...] = (
    Cell.BACKGROUND, Cell.SLING, Cell.RED, Cell.YELLOW, Cell.BLUE, Cell.BLACK, Cell.WHITE,
)
#: Lower-case names, for logs and JSON.
CELL_NAMES: dict[int, str] = {int(c): c.name.lower() for c in Cell}
