"""Blocks (wood, ice, stone) from their colour classes, screen pixels (y down).

Touching blocks of one material form one region; each region is reported as one
:class:`Block` with its axis-aligned bbox and its outline polygon (what the planner needs is
the outline, not the individual blocks). Debris smaller than a few pixels is dropped, and so is
anything inside a hill (its lighter specks).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from game.scene import Block
from vision.colours import Colour
from vision.components import components

MATERIAL_CLASSES: dict[str, tuple[Colour, ...]] = {
    "wood": (Colour.WOOD, Colour.SLING),
    "ice": (Colour.ICE,),
    "stone": (Colour.STONE,),
}

#: smallest block region in px at 840x480 (smaller is debris); scaled with the image area
MIN_AREA = 14
#: regions larger than this fraction of the image are sky, not blocks
MAX_AREA_FRACTION = 0.12


@dataclass(frozen=True)
class Region:
    """One connected region: bbox (x, y, w, h) px, outer contour (N, 1, 2) int32, and its
    mask cropped to the bbox (h, w) uint8."""

    bbox: tuple[int, int, int, int]
    contour: np.ndarray
    crop: np.ndarray


def regions(mask: np.ndarray, min_area: float, max_area: float, min_thick: int = 2,
            required: np.ndarray | None = None,
            accept: Callable[[Region], bool] | None = None) -> tuple[list[Region], np.ndarray]:
    """The kept 4-connected regions of an (H, W) uint8 mask and their union (H, W) bool.

    A region is kept when its area is within [min_area, max_area], both sides are at least
    ``min_thick`` px, it holds a ``required`` pixel (if given) and ``accept`` says yes.
    """
    comps = components(mask, connectivity=4)
    keep = np.zeros(comps.n, bool)
    has = None
    if required is not None:
        has = comps.count_in(required) > 0
    found: list[Region] = []
    st = comps.stats
    ok = (st[:, 4] >= min_area) & (st[:, 4] <= max_area) & (np.minimum(st[:, 2], st[:, 3])
                                                            >= min_thick)
    ok[0] = False
    if has is not None:
        ok &= has
    for i in np.flatnonzero(ok).tolist():
        x, y, w, h, _area = st[i].tolist()
        crop = comps.crop(i).astype(np.uint8)
        contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE,
                                       offset=(x, y))
        if not contours:
            continue
        region = Region((x, y, w, h), max(contours, key=cv2.contourArea), crop)
        if accept is not None and not accept(region):
            continue
        keep[i] = True
        found.append(region)
    return found, comps.union(keep)


def _polygon(contour: np.ndarray, epsilon: float = 1.5) -> tuple[tuple[int, int], ...]:
    poly = cv2.approxPolyDP(contour, epsilon, True).reshape(-1, 2)
    return tuple((int(x), int(y)) for x, y in poly)


def find_blocks(classes: np.ndarray, scene: np.ndarray, exclude: np.ndarray,
                image_height: int | None = None) -> tuple[list[Block], dict[str, np.ndarray]]:
    """Blocks per material in an (H, W) class map; ``exclude`` (H, W) bool masks out the
    sling, hills, pigs and birds. Returns the blocks and an (H, W) bool mask per material.
    ``image_height``: the screenshot's height when the arrays are a band of it."""
    height = image_height or classes.shape[0]
    width = classes.shape[1]
    scale = height * width / (840 * 480)
    # one table look-up gives every pixel its material index (0 none, 1.. per material)
    material_of = np.zeros(256, np.uint8)
    for k, classes_of in enumerate(MATERIAL_CLASSES.values(), start=1):
        material_of[list(classes_of)] = k
    mat = cv2.LUT(classes, material_of)
    mat[~scene | exclude] = 0
    wood = classes == Colour.WOOD
    blocks: list[Block] = []
    masks: dict[str, np.ndarray] = {}
    for k, material in enumerate(MATERIAL_CLASSES, start=1):
        mask = (mat == k).view(np.uint8)
        # dull brown alone is hill specks or the sling's shadow: a wood region needs orange
        required = wood if material == "wood" else None
        found, union = regions(mask, MIN_AREA * scale, MAX_AREA_FRACTION * height * width,
                               required=required)
        blocks.extend(Block(material, r.bbox, _polygon(r.contour)) for r in found)
        masks[material] = union
    return blocks, masks
