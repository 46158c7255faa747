"""Birds: the one on the sling (by the colours in a window at the sling's top) and the ones
waiting beside it (compact blobs of a bird colour), screen pixels (y down).

Only the area around and left of the sling is searched: ice debris elsewhere is the same blue
as a blue bird, and the trajectory dots are white.
"""

from __future__ import annotations

import cv2
import numpy as np

from game.scene import Bird, Sling
from vision.colours import Colour
from vision.pigs import split_discs

BIRD_CLASSES: dict[str, Colour] = {
    "red": Colour.RED,
    "yellow": Colour.YELLOW,
    "blue": Colour.BLUE,
    "black": Colour.BLACK,
    "white": Colour.WHITE,
}


#: smallest waiting bird radius as a share of the sling's height (blue birds are tiny)
MIN_RADIUS_SHARE: dict[str, float] = {"blue": 0.025}


def sling_window(sling: Sling, height: int, width: int) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) px of the window where a loaded bird sits, clipped to the image."""
    x0 = max(0, int(sling.x - 0.4 * sling.w))
    x1 = min(width, int(sling.x + 1.4 * sling.w))
    y0 = max(0, int(sling.y - 0.15 * sling.h))
    y1 = min(height, int(sling.y + 0.45 * sling.h))
    return x0, y0, x1, y1


def bird_on_sling(classes: np.ndarray, sling: Sling, sling_mask: np.ndarray
                  ) -> Bird | None:
    """The bird in the sling's pouch, typed by which bird colours fill the window."""
    height, width = classes.shape
    x0, y0, x1, y1 = sling_window(sling, height, width)
    win = classes[y0:y1, x0:x1]
    free = ~sling_mask[y0:y1, x0:x1]
    area = float(max(win.size, 1))
    share = {name: ((win == cls) & free).sum() / area for name, cls in BIRD_CLASSES.items()}
    kind: str | None = None
    if share["red"] >= 0.01 and share["red"] >= share["yellow"]:
        kind = "red"
    elif share["yellow"] >= 0.01:
        kind = "yellow"
    elif share["white"] >= 0.03 and share["white"] >= 0.5 * share["black"]:
        kind = "white"
    elif share["black"] >= 0.025:
        kind = "black"
    elif share["blue"] >= 0.0025:
        kind = "blue"
    if kind is None:
        return None
    ys, xs = np.nonzero((win == BIRD_CLASSES[kind]) & free)
    return Bird(kind, float(x0 + xs.mean()), float(y0 + ys.mean()), on_sling=True)


def waiting_birds(classes: np.ndarray, sling: Sling, ground_y: int | None,
                  scene: np.ndarray | None = None) -> list[Bird]:
    """Birds queued left of the sling: discs of one bird colour of a bird's size (touching
    birds split like touching pigs), inside ``scene`` (H, W) bool if given."""
    height, width = classes.shape
    bottom = ground_y if ground_y is not None else height
    y0 = max(0, int(sling.y - 0.3 * sling.h))
    x1 = sling.x
    if bottom <= y0 or x1 <= 0:
        return []
    zone = classes[y0:bottom, :x1]
    inside = scene[y0:bottom, :x1] if scene is not None else None
    r_max = 0.3 * sling.h
    found: list[Bird] = []
    for name, cls in BIRD_CLASSES.items():
        r_min = max(1.5, MIN_RADIUS_SHARE.get(name, 0.04) * sling.h)
        hit = zone == cls
        if inside is not None:
            hit &= inside
        if not hit.any():
            continue
        mask = cv2.morphologyEx(hit.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
        # a bird's eye and eyebrows are holes in its colour: fill them
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(mask, contours, -1, 1, thickness=cv2.FILLED)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        for i in range(1, n):
            x, y, w, h, a = (int(v) for v in stats[i])
            if a < np.pi * r_min * r_min or min(w, h) < 2 * r_min:
                continue
            comp = np.zeros((h + 4, w + 4), np.uint8)
            comp[2:-2, 2:-2] = labels[y: y + h, x: x + w] == i
            if 0.75 <= w / h <= 1.33:  # one round bird: its hull closes the beak's notch
                hull = cv2.convexHull(cv2.findNonZero(comp))
                cv2.fillConvexPoly(comp, hull, 1)
            for disc in split_discs(comp, x - 2, y0 + y - 2, r_min):
                if disc.r > r_max or not _isolated(hit, zone, disc.x, disc.y - y0, disc.r):
                    continue
                if name == "white" and _in_black(zone, disc.x, disc.y - y0, disc.r):
                    continue  # the white of a black bird's eye
                found.append(Bird(name, disc.x, disc.y, False))
    found.sort(key=lambda b: -b.x)
    return found


def _isolated(hit: np.ndarray, zone: np.ndarray, x: float, y: float, r: float) -> bool:
    """Whether a disc (x, y, r) of a bird colour is a bird: just outside it few pixels have
    that colour and many are not sky (a bird has a dark outline; a patch of cloud or ice
    neither ends there nor has one). ``hit`` (h, w) bool is the colour mask and ``zone``
    (h, w) the classes the disc was found in, same frame as x, y."""
    reach = int(np.ceil(r + 3.5))
    x0, x1 = max(0, int(x) - reach), min(hit.shape[1], int(x) + reach + 2)
    y0, y1 = max(0, int(y) - reach), min(hit.shape[0], int(y) + reach + 2)
    if x1 <= x0 or y1 <= y0:
        return False
    gy, gx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(gx - x, gy - y)
    outline = (d >= r - 0.5) & (d <= r + 2.5)   # 1 px (flat renders) to 3 px (the game)
    beyond = (d >= r + 1.5) & (d <= r + 3.0)
    if not outline.any() or not beyond.any():
        return False
    ring_cls = zone[y0:y1, x0:x1][outline]
    ring_hit = hit[y0:y1, x0:x1][outline]
    solid = float((~np.isin(ring_cls, _SKY) & ~ring_hit).mean())
    same = float(hit[y0:y1, x0:x1][beyond].mean())
    return same < 0.3 and solid >= 0.25


_SKY = (Colour.BACKGROUND, Colour.SKY, Colour.WHITE)


def _in_black(zone: np.ndarray, x: float, y: float, r: float) -> bool:
    """Whether a disc (x, y, r) is ringed mostly by black-bird black (the disc is the bird's
    eye, not a white bird). ``zone`` (h, w) classes, same frame as x, y."""
    reach = int(np.ceil(r + 3.5))
    x0, x1 = max(0, int(x) - reach), min(zone.shape[1], int(x) + reach + 2)
    y0, y1 = max(0, int(y) - reach), min(zone.shape[0], int(y) + reach + 2)
    gy, gx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(gx - x, gy - y)
    ring = (d >= r + 0.5) & (d <= r + 3.0)
    return bool(ring.any() and (zone[y0:y1, x0:x1][ring] == Colour.BLACK).mean() >= 0.4)


def find_birds(classes: np.ndarray, sling: Sling | None, sling_mask: np.ndarray,
               ground_y: int | None, scene: np.ndarray | None = None) -> list[Bird]:
    """The bird on the sling (first, if any) and the waiting birds, right to left."""
    if sling is None:
        return []
    birds: list[Bird] = []
    loaded = bird_on_sling(classes, sling, sling_mask)
    if loaded is not None:
        birds.append(loaded)
    birds.extend(waiting_birds(classes, sling, ground_y, scene))
    return birds


def birds_mask(birds: list[Bird], sling: Sling | None, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) uint8 type-id image of the birds as discs (0 elsewhere), for the representation."""
    out = np.zeros(shape, np.uint8)
    if sling is None:
        return out
    r = max(2, int(round(0.13 * sling.h)))
    for bird in birds:
        cv2.circle(out, (int(round(bird.x)), int(round(bird.y))), r,
                   int(BIRD_CLASSES[bird.type]), -1)
    return out
