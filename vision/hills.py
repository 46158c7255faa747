"""Static terrain: dark-brown hills and ledges as outline polygons, screen pixels (y down).

The hills' texture has lighter specks; they are absorbed by closing the dark-brown mask and
filling each outline, so a hill is one solid region.
"""

from __future__ import annotations

import cv2
import numpy as np

from game.scene import Hill
from vision.colours import Colour

#: smallest hill area, as a fraction of the screenshot's area
MIN_AREA_FRACTION = 150 / (840 * 480)


def find_hills(classes: np.ndarray, scene: np.ndarray, ground_y: int | None,
               extra: np.ndarray | None = None, image_height: int | None = None
               ) -> tuple[list[Hill], np.ndarray]:
    """Hills in an (H, W) class map; ``extra`` (H, W) bool adds static regions (the sling's
    platform). Returns the hills and their filled (H, W) bool mask."""
    height, width = classes.shape
    dark = ((classes == Colour.HILL) & scene).astype(np.uint8)
    if ground_y is not None:
        dark[ground_y + 1:] = 0
    dark = np.asarray(cv2.morphologyEx(dark, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8)))
    if extra is not None:
        dark = dark | extra.astype(np.uint8)
    contours, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    min_area = MIN_AREA_FRACTION * (image_height or height) * width
    filled = np.zeros((height, width), np.uint8)
    hills: list[Hill] = []
    for contour in contours:
        if cv2.contourArea(contour) < min_area:
            continue
        cv2.drawContours(filled, [contour], -1, 1, thickness=cv2.FILLED)
        poly = cv2.approxPolyDP(contour, 2.0, True).reshape(-1, 2)
        hills.append(Hill(tuple((int(x), int(y)) for x, y in poly)))
    # a hill standing on the ground reaches down to it: fill the seam of grass between
    if ground_y is not None:
        filled[ground_y:] = 0
    return hills, filled.astype(bool)
