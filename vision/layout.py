"""Where the scene is in a screenshot: the HUD band, the on-screen buttons, the ground line.

All in screen pixels (y down) of an (H, W) screenshot; every size is relative to H and W so
that 840×480 (Chrome) and 640×480 (Science Birds) both work.

>>> hud_rows(480)
91
"""

from __future__ import annotations

import numpy as np

from vision.colours import Colour

#: fraction of the height taken by the HUD band (pause/restart buttons, score boxes)
HUD_FRACTION = 0.19


def hud_rows(height: int) -> int:
    """Number of rows at the top that belong to the HUD, not the scene."""
    return int(round(HUD_FRACTION * height))


def scene_mask(height: int, width: int) -> np.ndarray:
    """(H, W) bool: True where the scene may be (not HUD band, not the zoom buttons)."""
    mask = np.ones((height, width), bool)
    mask[: hud_rows(height)] = False
    # zoom +/- buttons at the lower left and the scroll arrow at the right edge
    mask[int(0.76 * height):, : int(0.055 * width)] = False
    mask[int(0.41 * height): int(0.59 * height), int(0.955 * width):] = False
    return mask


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
    while y > hud_rows(h):
        if ok[y]:
            top = y
            misses = 0
        else:
            misses += 1
            if misses > 2:
                break
        y -= 1
    return int(top)
