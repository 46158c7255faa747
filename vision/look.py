"""Which game drew a screenshot: the Chrome game, Science Birds, or the simulator's renders.

The looks differ where it matters to vision: the earth (the Chrome game's is dark blue,
Science Birds' dark green), the TNT crate, and the rendered sling's exact geometry. The look is
chosen per screenshot from cheap evidence on every 8th pixel:

* a simulator render is made of a known set of exact colours (``vision.colours.RENDER_COLOURS``
  for the game look, ``SIMULATOR_PALETTE`` for the flat look): above the earth, almost every
  pixel is one of them;
* otherwise the earth band at the bottom decides: green over blue is Science Birds.

>>> img = np.zeros((480, 840, 3), np.uint8); img[:] = (150, 200, 230); img[400:] = (10, 19, 57)
>>> detect_look(img).value
'chrome'
>>> img[400:] = (14, 32, 16)
>>> detect_look(img).value
'science_birds'
"""

from __future__ import annotations

from enum import Enum
from functools import lru_cache

import numpy as np

from vision.colours import RENDER_COLOURS, SIMULATOR_PALETTE


class Look(Enum):
    """The game a screenshot comes from."""

    CHROME = "chrome"
    SCIENCE_BIRDS = "science_birds"
    RENDER = "render"  # the simulator's game look (simulator/render.py, style "game")
    FLAT = "flat"  # the simulator's flat debug look (style "flat")


#: share of sampled pixels that must be exact palette colours for a render
RENDER_SHARE = 0.9


def _packed(rgb: np.ndarray) -> np.ndarray:
    px = rgb.reshape(-1, 3).astype(np.int32)
    return (px[:, 0] << 16) | (px[:, 1] << 8) | px[:, 2]


@lru_cache(maxsize=2)
def _palette_tables(name: str) -> np.ndarray:
    """(K, 32768) int32: the exact colours (packed RGB) of a palette by their 15-bit colour
    code, -1 where none; a bin holding several palette colours spreads them over the K rows.
    Exact-colour membership is then K table look-ups instead of a sort."""
    colours = RENDER_COLOURS if name == "render" else tuple(SIMULATOR_PALETTE)
    packed = np.unique(_packed(np.array(colours, np.uint8)))
    rows: list[np.ndarray] = []
    for p in packed.tolist():
        c = _code15(np.array([p]))[0]
        for row in rows:
            if row[c] < 0:
                row[c] = p
                break
        else:
            row = np.full(1 << 15, -1, np.int32)
            row[c] = p
            rows.append(row)
    return np.stack(rows)


def _code15(packed: np.ndarray) -> np.ndarray:
    return (((packed >> 19) & 31) << 10) | (((packed >> 11) & 31) << 5) | ((packed >> 3) & 31)


def _exact_share(sample: np.ndarray, name: str) -> float:
    tables = _palette_tables(name)
    codes = _code15(sample)
    hit = np.zeros(sample.shape, bool)
    for row in tables:
        hit |= row[codes] == sample
    return float(hit.mean())


def detect_look(image: np.ndarray) -> Look:
    """The look of an (H, W, 3) uint8 RGB screenshot."""
    h = image.shape[0]
    sample = _packed(image[: int(0.75 * h): 8, ::8])  # above the earth's depth gradient
    for name, look in (("render", Look.RENDER), ("flat", Look.FLAT)):
        if _exact_share(sample[::7], name) >= 0.5 and _exact_share(sample, name) >= RENDER_SHARE:
            return look
    earth = image[int(0.92 * h)::2, ::8].reshape(-1, 3).astype(np.int32)
    dark = earth[earth.max(axis=1) < 110]
    if dark.shape[0] >= 0.5 * earth.shape[0]:
        r, g, b = dark.mean(axis=0)
        if g > b + 6 and g >= r:
            return Look.SCIENCE_BIRDS
    return Look.CHROME
