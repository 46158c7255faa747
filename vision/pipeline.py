"""Screenshot -> :class:`game.scene.Scene`: the whole vision pipeline in one call.

:func:`analyse` takes an (H, W, 3) uint8 RGB array of any size (840×480 Chrome, 640×480
Science Birds, simulator renders), tells which game drew it (:mod:`vision.look`), finds the
HUD's elements (:mod:`vision.hud`), classifies every pixel through the colour table once, then
finds the ground line, the sling, pigs, birds, hills, blocks and TNT, paints the BTC zone
representation and traces the last shot's trail dots (:mod:`vision.trail`). Bad input never
raises: it gives a Scene with ``sling=None`` and a ``reason``.

>>> scene = analyse(np.zeros((480, 840, 3), np.uint8))
>>> scene.sling is None, scene.reason
(True, 'black screenshot')
>>> analyse("not an image").reason
'expected an (H, W, 3) uint8 RGB array, got str'
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import Any

import numpy as np

from game.cells import Cell
from game.scene import TNT, Bird, Block, Hill, Pig, Scene, Sling
from vision import representation as rep
from vision.birds import birds_mask, find_birds
from vision.blocks import find_blocks
from vision.colours import Colour, build_lut, classify, in_classes
from vision.hills import find_hills
from vision.hud import find_hud
from vision.layout import ground_row, scene_mask
from vision.look import Look, detect_look
from vision.pigs import find_pigs
from vision.slingshot import find_sling
from vision.tnt import find_tnt
from vision.trail import find_trail

log = logging.getLogger(__name__)

#: smallest screenshot side accepted, px
MIN_SIDE = 120


def check_image(image: Any) -> str:
    """Why ``image`` cannot be analysed, or "" when it is an (H, W, 3) uint8 RGB array."""
    if not isinstance(image, np.ndarray):
        return f"expected an (H, W, 3) uint8 RGB array, got {type(image).__name__}"
    if image.ndim != 3 or image.shape[2] != 3:
        return f"expected an (H, W, 3) uint8 RGB array, got shape {image.shape}"
    if image.dtype != np.uint8:
        return f"expected an (H, W, 3) uint8 RGB array, got dtype {image.dtype}"
    h, w = image.shape[:2]
    if h < MIN_SIDE or w < MIN_SIDE or not 0.8 <= w / h <= 3.0:
        return f"wrong size: {w}x{h} is not a game screenshot (e.g. 840x480 or 640x480)"
    return ""


def _content_reason(image: np.ndarray) -> str:
    small = image[::4, ::4]
    if small.max() < 16:
        return "black screenshot"
    if float(small.std()) < 2.0:
        return "blank screenshot (one flat colour)"
    return ""


def _size_of(image: Any) -> tuple[int, int]:
    shape = getattr(image, "shape", ())
    if isinstance(shape, tuple) and len(shape) >= 2:
        return int(shape[1]), int(shape[0])
    return 0, 0


def analyse(image: Any, lut: np.ndarray | None = None) -> Scene:
    """Everything vision finds in one screenshot, (H, W, 3) uint8 RGB, pixels y down."""
    reason = check_image(image)
    if not reason:
        reason = _content_reason(image)
    if reason:
        width, height = _size_of(image)
        return Scene(width, height, None, reason)
    try:
        return _analyse(image, lut if lut is not None else build_lut())
    except Exception as exc:  # a defect of ours (or OpenCV's) must not kill the agent
        log.exception("vision failed on a %s image", image.shape)
        return Scene(image.shape[1], image.shape[0], None, f"vision error: {exc}")


def _shift_poly(poly: tuple, dy: int) -> tuple:
    return tuple((x, y + dy) for x, y in poly)


def _to_image(band: np.ndarray, y0: int, height: int) -> np.ndarray:
    """A band's (h, W) mask or type image placed at row y0 of an (height, W) zero image."""
    out = np.zeros((height,) + band.shape[1:], band.dtype)
    out[y0: y0 + band.shape[0]] = band
    return out


#: the classes objects are made of (birds wait low beside the sling: not needed here)
_OBJECT_CLASSES = (Colour.PIG, Colour.ICE, Colour.WOOD, Colour.STONE, Colour.SLING,
                   Colour.HILL, Colour.TNT)


def _band(classes: np.ndarray, scene: np.ndarray, ground_y: int | None) -> tuple[int, int]:
    """Rows (y0, y1) that can hold objects: from a few rows above the first row with an
    object's colour in the scene (not sky, clouds, trajectory dots or the HUD's glow) to just
    below the ground line. Everything is found inside them (smaller arrays, same result)."""
    height = classes.shape[0]
    y1 = height if ground_y is None else min(height, ground_y + 4)
    sub = classes[:y1:2, ::2]
    busy = (in_classes(sub, _OBJECT_CLASSES) & scene[:y1:2, ::2]).any(axis=1)
    rows = np.flatnonzero(busy)
    y0 = max(0, 2 * int(rows[0]) - 6) if rows.size else 0
    if y1 - y0 < 8:
        return 0, height
    return y0, y1


def _analyse(image: np.ndarray, lut: np.ndarray) -> Scene:
    height, width = image.shape[:2]
    look = detect_look(image)
    hud = find_hud(image)
    classes = classify(image, lut)
    ground_y = ground_row(image, classes)
    scene_full = scene_mask(height, width, hud)
    y0, y1 = _band(classes, scene_full, ground_y)
    cls = classes[y0:y1]
    scene = scene_full[y0:y1]
    ground_b = None if ground_y is None else ground_y - y0
    found = find_sling(cls, scene, ground_b, look=look, image_height=height,
                       image=image[y0:y1])
    sling_b = found.sling
    pigs, pig_mask = find_pigs(cls, scene, image_height=height, image=image[y0:y1],
                               flat=look is Look.FLAT)
    birds = find_birds(cls, sling_b, found.mask, ground_b, scene)
    bird_types = birds_mask(birds, sling_b, cls.shape)
    taken = found.mask | pig_mask | (bird_types > 0)
    # TNT before the hills: a big crate's dark label is as dark as a hill
    tnt, tnt_mask = find_tnt(cls, scene & ~taken, image_height=height, image=image[y0:y1])
    hills, hill_mask = find_hills(cls, scene & ~tnt_mask, ground_b, extra=found.platform,
                                  image_height=height)
    exclude = hill_mask | taken | tnt_mask
    blocks, block_masks = find_blocks(cls, scene, exclude, image_height=height)
    sling_region = found.mask.copy()
    if sling_b is not None:  # the box's solid pixels: brown wood, its dark outline, the pouch
        box = (slice(max(0, sling_b.y), sling_b.y + sling_b.h),
               slice(max(0, sling_b.x), sling_b.x + sling_b.w))
        sling_region[box] |= ~np.isin(cls[box], (Colour.BACKGROUND, Colour.SKY, Colour.WHITE,
                                                 Colour.GRASS))
    band_types = rep.paint(cls.shape, ground_y=ground_b, hills=hill_mask, blocks=block_masks,
                           tnt=tnt_mask, sling=sling_region, pigs=pig_mask, birds=bird_types)
    types = _to_image(band_types, y0, height)
    if ground_y is not None:
        types[y1:] = Cell.GROUND
    sling = None if sling_b is None else replace(sling_b, y=sling_b.y + y0)
    # the last shot's dots: the whole screenshot above the ground (the trail rises above the
    # band), not the HUD; a defect there must not cost the scene
    try:
        trail = find_trail(image, None if sling is None else sling.box, scene_full, ground_y)
    except Exception:
        log.exception("the trail could not be traced on a %s image", image.shape)
        trail = ()
    return _scene(width, height, y0, ground_y, sling, pigs, birds, blocks, tnt, hills,
                  rep.encode(types), trail)


def _scene(width: int, height: int, y0: int, ground_y: int | None, sling: Sling | None,
           pigs: list[Pig], birds: list[Bird], blocks: list[Block], tnt: list[TNT],
           hills: list[Hill], representation: np.ndarray,
           trail: tuple[tuple[float, float], ...]) -> Scene:
    """The Scene, every band coordinate (not the sling's, not the trail's) shifted back by y0
    rows."""
    reason = ""
    if sling is None:
        reason = ("no slingshot found (menu or level-selection screen, or not in play)"
                  if ground_y is None else "no slingshot found")
    return Scene(
        width, height, sling, reason,
        pigs=tuple(replace(p, y=p.y + y0) for p in pigs),
        birds=tuple(replace(b, y=b.y + y0) for b in birds),
        blocks=tuple(replace(b, bbox=(b.bbox[0], b.bbox[1] + y0, b.bbox[2], b.bbox[3]),
                             polygon=_shift_poly(b.polygon, y0)) for b in blocks),
        tnt=tuple(replace(t, bbox=(t.bbox[0], t.bbox[1] + y0, t.bbox[2], t.bbox[3]))
                  for t in tnt),
        hills=tuple(replace(h, polygon=_shift_poly(h.polygon, y0)) for h in hills),
        ground_y=ground_y, representation=representation, trail=trail)
