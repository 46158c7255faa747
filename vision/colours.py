"""Pixel colour classes by one look-up over quantised RGB (5 bits per channel).

A screenshot (H, W, 3) uint8 RGB is reduced to 15-bit colour codes
``(r >> 3) << 10 | (g >> 3) << 5 | (b >> 3)`` and mapped through a 32 768-entry table to a
:class:`Colour` class id: one vectorised pass, no per-pixel Python.

The table is built from hand-tuned rules over each bin's centre colour (measured on the Chrome
Angry Birds screenshots in ``../shared/screenshots``), then *palettes* override single colours:
a palette is a mapping ``(r, g, b) -> Colour``; the simulator's flat-shaded colours are added by
passing its palette to :func:`build_lut` (or registering it in :data:`PALETTES`).

>>> lut = build_lut()
>>> int(lut[code(104, 224, 72)]) == Colour.PIG
True
>>> img = np.zeros((2, 2, 3), np.uint8); img[0, 0] = (224, 144, 32)
>>> classify(img, lut).tolist()
[[11, 7], [7, 7]]
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntEnum
from functools import lru_cache

import numpy as np

from game.cells import Cell


class Colour(IntEnum):
    """Pixel classes; ids 0–12 and 18 are the representation's :class:`game.cells.Cell` ids."""

    BACKGROUND = int(Cell.BACKGROUND)
    GROUND = int(Cell.GROUND)
    HILL = int(Cell.HILL)
    SLING = int(Cell.SLING)  # the slingshot's brown wood (also its platform, shaded wood edges)
    RED = int(Cell.RED)
    YELLOW = int(Cell.YELLOW)
    BLUE = int(Cell.BLUE)
    BLACK = int(Cell.BLACK)  # neutral near-black: black birds, outlines
    WHITE = int(Cell.WHITE)  # neutral near-white: white birds, clouds, trajectory dots
    PIG = int(Cell.PIG)
    ICE = int(Cell.ICE)
    WOOD = int(Cell.WOOD)
    STONE = int(Cell.STONE)
    OTHER = 13
    TNT = int(Cell.TNT)
    GRASS = 20
    SKY = 21  # the sky's own blue that would otherwise read as ice


RGB = tuple[int, int, int]

#: Colours that the rules get wrong, measured on real screenshots (exact bins).
CHROME_PALETTE: dict[RGB, Colour] = {
    (148, 206, 222): Colour.SKY,  # upper sky, flat
    (146, 204, 222): Colour.SKY,
    (169, 215, 229): Colour.SKY,
}

def _blend(high: RGB, low: RGB, steps: int = 128) -> dict[RGB, Colour]:
    """Every colour of a linear sky gradient from ``high`` to ``low`` (as the simulator blends
    its two sky bands), all SKY: without them the blend's bluish rows fall in ice bins."""
    out: dict[RGB, Colour] = {}
    for i in range(steps + 1):
        t = i / steps
        c = tuple(int(round((1 - t) * h + t * lo)) for h, lo in zip(high, low))
        out[c] = Colour.SKY  # type: ignore[index]
    return out


#: The simulator's flat colours (simulator/render.py ``PALETTE``, copied so that vision does not
#: import the simulator; tests/test_vision_simulator.py checks the two agree), after the blend
#: of its two sky bands.
SIMULATOR_PALETTE: dict[RGB, Colour] = {
    **_blend((148, 206, 222), (224, 240, 253)),
    (148, 206, 222): Colour.SKY,          # sky_high
    (224, 240, 253): Colour.BACKGROUND,   # sky_low
    (56, 104, 24): Colour.GRASS,          # grass
    (21, 32, 83): Colour.GROUND,          # ground
    (10, 19, 57): Colour.GROUND,          # ground_deep
    (62, 40, 22): Colour.HILL,            # hill
    (40, 26, 14): Colour.HILL,            # hill_edge
    (224, 146, 40): Colour.WOOD,          # wood
    (168, 100, 30): Colour.WOOD,          # wood_edge
    (120, 205, 246): Colour.ICE,          # ice
    (86, 168, 222): Colour.ICE,           # ice_edge
    (156, 156, 156): Colour.STONE,        # stone
    (104, 104, 104): Colour.STONE,        # stone_edge
    (190, 70, 40): Colour.TNT,            # tnt
    (90, 30, 16): Colour.TNT,             # tnt_edge
    (111, 219, 59): Colour.PIG,           # pig
    (56, 132, 20): Colour.PIG,            # pig_edge
    (206, 10, 42): Colour.RED,            # red
    (248, 224, 36): Colour.YELLOW,        # yellow
    (100, 172, 206): Colour.BLUE,         # blue
    (22, 22, 22): Colour.BLACK,           # black
    (236, 233, 206): Colour.WHITE,        # white
    (250, 250, 236): Colour.WHITE,        # egg
    (176, 126, 62): Colour.SLING,         # sling
    (72, 38, 16): Colour.HILL,            # sling_dark (the leather bands; dark like outlines)
    (255, 255, 255): Colour.WHITE,        # trajectory
}

#: Every exact colour of the simulator's game look (``simulator/render_sprites.py`` ``GAME``,
#: copied because vision does not import the simulator; tests/test_vision_simulator.py checks
#: the two agree). The rules classify all of them as intended, so no palette overrides them:
#: the renders test the same colour model as the real screenshots.
RENDER_COLOURS: tuple[RGB, ...] = (
    (148, 206, 222), (160, 210, 224), (172, 216, 226), (186, 222, 230), (198, 228, 236),
    (206, 232, 242), (212, 236, 248), (216, 238, 252), (206, 222, 246),
    (48, 104, 16), (64, 124, 22), (96, 160, 32), (21, 32, 83), (10, 19, 57), (34, 50, 104),
    (62, 40, 22), (40, 26, 14), (86, 58, 34),
    (226, 145, 38), (210, 127, 30), (251, 190, 60), (170, 90, 16),
    (144, 216, 250), (110, 204, 248), (176, 228, 252), (72, 168, 232),
    (160, 160, 160), (130, 130, 130), (184, 184, 184), (96, 96, 96),
    (194, 123, 64), (214, 148, 84), (104, 60, 28), (56, 40, 36), (232, 48, 40), (248, 248, 248),
    (109, 226, 73), (90, 196, 56), (63, 128, 16), (165, 233, 0), (120, 190, 20), (40, 90, 10),
    (255, 255, 255), (20, 20, 20),
    (214, 0, 45), (232, 208, 176), (240, 176, 8), (240, 216, 32), (156, 140, 20), (240, 144, 16),
    (96, 168, 192), (24, 24, 24), (48, 16, 8), (236, 236, 210), (240, 236, 144), (248, 184, 72),
    (250, 250, 236), (72, 24, 16),
    (166, 112, 53), (202, 151, 94), (127, 65, 32), (147, 90, 44), (72, 36, 16),
)

#: the rendered sling's wood colours (its outline and leather bands are dark like the hills)
RENDER_SLING_WOOD: tuple[RGB, ...] = ((166, 112, 53), (202, 151, 94), (127, 65, 32),
                                      (147, 90, 44))

#: Registered palettes by name; :func:`build_lut` applies the ones named, in order.
PALETTES: dict[str, Mapping[RGB, Colour]] = {"chrome": CHROME_PALETTE,
                                             "simulator": SIMULATOR_PALETTE}

#: The palettes every analysis uses unless told otherwise.
DEFAULT_PALETTES: tuple[str, ...] = ("chrome", "simulator")


def code(r: int, g: int, b: int) -> int:
    """15-bit colour code of one RGB colour (5 bits per channel)."""
    return ((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3)


def _rules() -> np.ndarray:
    """Class of every 15-bit bin from its centre colour; shape (32768,), uint8."""
    idx = np.arange(1 << 15)
    r = ((idx >> 10) & 31) * 8 + 4
    g = ((idx >> 5) & 31) * 8 + 4
    b = (idx & 31) * 8 + 4
    v = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    span = v - mn
    sat = span / np.maximum(v, 1)
    out = np.full(idx.shape, Colour.OTHER, np.uint8)
    done = np.zeros(idx.shape, bool)

    def put(mask: np.ndarray, cls: Colour) -> None:
        nonlocal done
        sel = mask & ~done
        out[sel] = cls
        done |= sel

    # order matters: the first rule that matches a bin wins
    put((g >= 176) & (g - r >= 40) & (g - b >= 70), Colour.PIG)
    put((r >= 200) & (g >= 192) & (b < 110) & (r - b >= 120) & (g <= r + 8), Colour.YELLOW)
    put((r >= 140) & (g < 80) & (b < 100) & (r - g >= 100), Colour.RED)
    put((span <= 14) & (v < 56), Colour.BLACK)
    # white birds are neutral or creamy; the sky near the horizon is bluish white
    cream = (r >= 216) & (g >= 216) & (b >= 176) & (r - b >= 16) & (np.abs(r - g) <= 12)
    put(((span <= 10) & (mn >= 236) & (r >= b)) | cream, Colour.WHITE)
    put((b >= 224) & (b - r >= 72) & (g >= 150), Colour.ICE)
    put((b >= 150) & (b <= 215) & (b - r >= 60) & (g >= 140) & (g <= 190) & (b - g >= 10),
        Colour.BLUE)
    put((b >= 40) & (b - r >= 30) & (b - g >= 24) & (v <= 150), Colour.GROUND)
    put((g > r + 16) & (g > b + 24) & (v <= 200), Colour.GRASS)
    # orange wood: bright and saturated; the sling's wood is duller (below)
    put((r >= 150) & (sat >= 0.76) & (r - g >= 40) & (g - b >= 40) & (r > g), Colour.WOOD)
    put((sat >= 0.5) & (v >= 88) & (v <= 215) & (r - g >= 24) & (g - b >= 16) & (r - b >= 60),
        Colour.SLING)
    put((v >= 24) & (v <= 96) & (r >= g) & (g >= b) & (r - b >= 12), Colour.HILL)
    put((span <= 26) & (v >= 88) & (v <= 210), Colour.STONE)
    put((v >= 200) & (sat < 0.25), Colour.BACKGROUND)
    return out


@lru_cache(maxsize=8)
def _lut_cached(names: tuple[str, ...]) -> np.ndarray:
    lut = _rules()
    for name in names:
        for (r, g, b), cls in PALETTES[name].items():
            lut[code(r, g, b)] = cls
    lut.setflags(write=False)
    return lut


def build_lut(palettes: tuple[str, ...] = DEFAULT_PALETTES,
              extra: Mapping[RGB, Colour] | None = None) -> np.ndarray:
    """The (32768,) uint8 class table: rules, then the named palettes, then ``extra``."""
    lut = _lut_cached(tuple(palettes))
    if extra:
        lut = lut.copy()
        for (r, g, b), cls in extra.items():
            lut[code(r, g, b)] = cls
    return lut


def in_classes(classes: np.ndarray, wanted: tuple[int, ...]) -> np.ndarray:
    """(H, W) bool: pixels of an (H, W) uint8 class map whose class is in ``wanted`` (one
    256-entry table look-up; much faster than ``np.isin`` on whole images).

    >>> in_classes(np.array([[9, 10], [11, 9]], np.uint8), (Colour.PIG,)).tolist()
    [[True, False], [False, True]]
    """
    table = np.zeros(256, bool)
    table[list(wanted)] = True
    return np.take(table, classes)


def classify(image: np.ndarray, lut: np.ndarray | None = None) -> np.ndarray:
    """Class id of every pixel: (H, W, 3) uint8 RGB -> (H, W) uint8 :class:`Colour` ids."""
    if lut is None:
        lut = build_lut()
    q = np.right_shift(image, 3).astype(np.uint16)
    codes = q[..., 0] << 10  # in place from here: fewer temporaries, measurably faster
    codes |= q[..., 1] << 5
    codes |= q[..., 2]
    return lut[codes]
