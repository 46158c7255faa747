"""The HUD found by what it looks like, wherever it is: buttons and score panels (screen px).

Nothing about the HUD's place is assumed (a pig on a tall tower may stand at y ≈ 47, next to
the buttons). Two kinds of HUD element are recognised by colour and shape:

* **buttons** (pause, restart, eagle, the zoom buttons; Science Birds' MENU and restart): round
  or square blobs of the buttons' saturated yellow (and its pale highlight), at least 3.5 % of
  the screen's height across (the zoom buttons are the smallest), compact (the filled outline
  covers ≥ 65 % of the box), with white or near-white symbol pixels inside;
* **score panels**: wide bars (≥ 3 : 1, ≥ 12 % of the width) of the panels' deep blue, their
  digits inside.

Every element's box, grown by a small margin, is masked out of the scene. Blocks and pigs keep
their places even under the HUD's rows; only the elements themselves are removed.

>>> img = np.zeros((480, 840, 3), np.uint8); img[:] = (148, 206, 222)
>>> _ = cv2.circle(img, (30, 30), 22, (255, 189, 49), -1)
>>> _ = cv2.rectangle(img, (22, 20), (27, 40), (255, 255, 255), -1)
>>> find_hud(img).boxes
((8, 8, 47, 47),)
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

Box = tuple[int, int, int, int]

#: a button is at least this share of the screen height across, at most ``BUTTON_MAX``
BUTTON_MIN = 0.035
BUTTON_MAX = 0.16
#: margin (px at 480 rows) added around every HUD element (the buttons cast a soft shadow)
MARGIN = 6


@dataclass(frozen=True)
class HudFind:
    """HUD element boxes (x, y, w, h) px and their (H, W) bool mask (grown by the margin)."""

    boxes: tuple[Box, ...]
    mask: np.ndarray


def _button_colour(img: np.ndarray) -> np.ndarray:
    """(H, W) uint8 0/255: the buttons' yellow and its pale highlight (r ≥ 235, g 150…240,
    b ≤ 180: r − b ≥ 55 follows)."""
    return cv2.inRange(img, (235, 150, 0), (255, 240, 180))


def _panel_colour(img: np.ndarray) -> np.ndarray:
    """(H, W) uint8 0/255: the score panels' deep blue (b ≥ 140, g ≤ 200, r ≤ 155, and
    b − r ≥ 100, b − g ≥ 40 where the box allows it)."""
    box = cv2.inRange(img, (0, 0, 140), (155, 200, 255))
    r, g, b = cv2.split(img)
    far_r = np.asarray(cv2.subtract(b, r)) >= 100  # saturating: no overflow
    far_g = np.asarray(cv2.subtract(b, g)) >= 40
    return np.where(far_r & far_g, box, 0).astype(np.uint8)


def _compact(stats_row: np.ndarray, labels: np.ndarray, i: int) -> float:
    """Share of the box covered by component i's filled outer contour."""
    x, y, w, h, _ = (int(v) for v in stats_row)
    crop = (labels[y: y + h, x: x + w] == i).astype(np.uint8)
    contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = np.zeros_like(crop)
    cv2.drawContours(filled, contours, -1, 1, thickness=cv2.FILLED)
    return float(filled.sum()) / max(1, w * h)


def _buttons(img: np.ndarray, height: int) -> list[Box]:
    """Buttons in an RGB image (a window of the half-resolution screenshot, ``height`` that
    half screenshot's height)."""
    mask = cv2.morphologyEx(_button_colour(img), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    lo, hi = BUTTON_MIN * height, BUTTON_MAX * height
    out: list[Box] = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if not (lo <= w <= hi and lo <= h <= hi and 0.75 <= w / h <= 1.33):
            continue
        if area < 0.3 * w * h or _compact(stats[i], labels, i) < 0.65:
            continue
        inside = img[y: y + h, x: x + w].astype(np.int16)
        white = (inside.min(axis=2) >= 215) & (inside.max(axis=2) - inside.min(axis=2) <= 40)
        if white.mean() >= 0.02:
            out.append((x, y, w, h))
    return out


def _panels(img: np.ndarray, width: int) -> list[Box]:
    """Score panels in an RGB image (a window of the half-resolution screenshot, ``width``
    that half screenshot's width)."""
    mask = cv2.morphologyEx(_panel_colour(img), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, _labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    out: list[Box] = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        if w >= 0.12 * width and w >= 3 * h and area >= 0.6 * w * h:
            out.append((x, y, w, h))
    return out


def _windows(mask: np.ndarray, min_side: float, pad: int) -> list[tuple[int, int, int, int]]:
    """(x0, y0, x1, y1) windows, in the coordinates of a 2× finer image, around the
    components of a coarse (H, W) uint8 mask at least ``min_side`` px across."""
    grown = cv2.dilate(mask, np.ones((3, 3), np.uint8))
    n, _labels, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    out = []
    for i in range(1, n):
        x, y, w, h, _ = (int(v) for v in stats[i])
        if max(w, h) >= min_side:
            out.append((max(0, 2 * x - pad), max(0, 2 * y - pad), 2 * (x + w) + pad,
                        2 * (y + h) + pad))
    return out


def find_hud(image: np.ndarray) -> HudFind:
    """HUD elements of an (H, W, 3) uint8 RGB screenshot and the mask that removes them.

    The elements are large: candidates are found on every fourth row and column, then checked
    on every second one (16× and 4× fewer pixels), their boxes scaled back to full size."""
    height, width = image.shape[:2]
    half = np.ascontiguousarray(image[::2, ::2])  # cv2 is slow on strided views
    quarter = np.ascontiguousarray(half[::2, ::2])
    found: list[Box] = []
    for colour, find, side in ((_button_colour, _buttons, 0.25 * BUTTON_MIN * height),
                               (_panel_colour, _panels, 0.25 * 0.12 * width)):
        for x0, y0, x1, y1 in _windows(colour(quarter), 0.8 * side, 4):
            window = np.ascontiguousarray(half[y0:y1, x0:x1])
            size = (height if find is _buttons else width) // 2  # the half image's
            found += [(x + x0, y + y0, w, h) for x, y, w, h in find(window, size)]
    boxes = tuple((2 * x, 2 * y, 2 * w + 1, 2 * h + 1) for x, y, w, h in found)
    mask = np.zeros((height, width), bool)
    m = max(1, int(round(MARGIN * height / 480)))
    for x, y, w, h in boxes:
        mask[max(0, y - m): y + h + m, max(0, x - m): x + w + m] = True
    return HudFind(boxes, mask)
