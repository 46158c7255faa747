"""Where the scene is in a screenshot: everything but the HUD elements, and the ground line.

All in screen pixels (y down) of an (H, W) screenshot; every size is relative to H and W so
that 840×480 (Chrome) and 640×480 (Science Birds) both work. No band is assumed for the HUD:
its elements are found by what they look like (:mod:`vision.hud`).

>>> img = np.zeros((480, 840, 3), np.uint8); img[:] = (148, 206, 222); img[384:] = (10, 19, 57)
>>> ground_row(img)
384
"""

from __future__ import annotations

import numpy as np

from vision.colours import Colour
from vision.hud import HudFind

#: the ground surface is never higher than this share of the height from the top
GROUND_MIN_FRACTION = 0.3


def scene_mask(height: int, width: int, hud: HudFind | None = None) -> np.ndarray:
    """(H, W) bool: True where the scene may be (everywhere but the HUD's elements)."""
    if hud is not None:
        return ~hud.mask
    return np.ones((height, width), bool)


def ground_row(image: np.ndarray, classes: np.ndarray | None = None,
               min_fraction: float = 0.6) -> int | None:
    """Row of the ground surface: the top of the dark band that runs to the bottom edge.

    ``image`` is (H, W, 3) uint8 RGB. A row belongs to the ground when at least
    ``min_fraction`` of its pixels are dark (max channel < 130), as the Chrome game's blue
    earth and Science Birds' green earth both are. Returns None when the bottom row is not
    ground.
    """
    h = image.shape[0]
    sub = image[:, ::2]  # every other column is plenty for a row fraction
    dark = np.maximum(np.maximum(sub[..., 0], sub[..., 1]), sub[..., 2]) < 130
    if classes is not None:  # dark-brown hills are not ground
        dark &= classes[:, ::2] != Colour.HILL
    frac = dark.mean(axis=1)
    ok = frac >= min_fraction
    if not ok[-1]:
        return None
    # walk up from the bottom while rows are ground (allow isolated lighter rows)
    y = h - 1
    misses = 0
    top = h - 1
    limit = int(GROUND_MIN_FRACTION * h)
    while y > limit:
        if ok[y]:
            top = y
            misses = 0
        else:
            misses += 1
            if misses > 2:
                break
        y -= 1
    return int(top)
