"""Pixels of a scene ready for fitting: each material's blocks, what may hide them, terrain.

Frame: screen px, y down, (H, W) bool masks of the whole screenshot.

Vision reports each block material as the cells of the scene's representation (holes where a
pig sits inside a hut are kept) or, without one, as outline polygons; hills likewise. Two
things make a material's pixels differ from its blocks:

* **fringes** — the outline pixels vision's seam closing gives to a neighbour, a stray pixel
  row: removed by a morphological opening (:func:`clean`);
* **veils** — a pig or bird drawn in front of a block, a touching neighbour's outline:
  :func:`veils` marks the pixels a block may extend under, which the fitter neither requires
  nor holds against it.

With the screenshot itself, :func:`seams` finds the dark outline every block is drawn with,
which also runs between touching blocks vision merged into one region: those pixels are taken
out of the material (and veiled), and the region falls apart into its blocks.
"""

from __future__ import annotations

import cv2
import numpy as np

from game.cells import MATERIAL_CELLS, Cell
from game.scene import Scene

__all__ = ["SEAM_DARKER", "Window", "busy_window", "clean", "opened", "hill_mask", "material_masks",
           "seams", "veils"]

#: A block pixel this many luminance levels darker than its material's median is an outline.
SEAM_DARKER = 40.0
#: Cells that may lie in front of a block (it can hide under them).
_VEILS = (Cell.PIG, Cell.RED, Cell.YELLOW, Cell.BLUE, Cell.BLACK, Cell.WHITE)
#: Solid cells whose outline pixels may have been given to a touching neighbour.
_SOLID = (*MATERIAL_CELLS.values(), Cell.TNT, Cell.HILL)


Window = tuple[int, int, int, int]


def busy_window(scene: Scene, pad: int = 4) -> Window:
    """(x0, y0, x1, y1) screen px holding every block and hill pixel (plus ``pad``): the rest
    is sky and ground, and every mask below is made for this window only."""
    boxes: list[tuple[int, int, int, int]] = []
    if scene.representation is not None:
        types = scene.representation[..., 0]
        solid = np.isin(types, [int(c) for c in (*_SOLID, *_VEILS)])
        rows, cols = np.flatnonzero(solid.any(axis=1)), np.flatnonzero(solid.any(axis=0))
        if rows.size:
            boxes.append((int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1))
    else:
        for poly in [b.polygon for b in scene.blocks] + [h.polygon for h in scene.hills]:
            if len(poly) >= 3:
                pts = np.asarray(poly)
                boxes.append((int(pts[:, 0].min()), int(pts[:, 1].min()),
                              int(pts[:, 0].max()) + 1, int(pts[:, 1].max()) + 1))
        boxes.extend((b.bbox[0], b.bbox[1], b.bbox[0] + b.bbox[2], b.bbox[1] + b.bbox[3])
                     for b in scene.blocks)
    if not boxes:
        return (0, 0, 1, 1)
    x0 = max(0, min(b[0] for b in boxes) - pad)
    y0 = max(0, min(b[1] for b in boxes) - pad)
    x1 = min(scene.width, max(b[2] for b in boxes) + pad)
    y1 = min(scene.height, max(b[3] for b in boxes) + pad)
    return (x0, y0, max(x0 + 1, x1), max(y0 + 1, y1))


def _types(scene: Scene, window: Window) -> np.ndarray | None:
    if scene.representation is None:
        return None
    x0, y0, x1, y1 = window
    return scene.representation[y0:y1, x0:x1, 0]


def _fill(mask: np.ndarray, polygon: tuple, window: Window) -> None:
    pts = np.asarray(polygon, np.int32) - np.array(window[:2], np.int32)
    cv2.fillPoly(mask, [pts], 1)


def material_masks(scene: Scene, window: Window) -> dict[str, np.ndarray]:
    """Bool pixels of each block material in ``window``: the representation's cells where
    there is one (holes kept), else the blocks' outline polygons filled."""
    types = _types(scene, window)
    if types is not None:
        return {m: types == int(c) for m, c in MATERIAL_CELLS.items()}
    shape = (window[3] - window[1], window[2] - window[0])
    masks = {m: np.zeros(shape, np.uint8) for m in MATERIAL_CELLS}
    for b in scene.blocks:
        if len(b.polygon) >= 3:
            _fill(masks[b.material], b.polygon, window)
        else:
            x, y, w, h = b.bbox
            x, y = x - window[0], y - window[1]
            masks[b.material][max(0, y):y + h, max(0, x):x + w] = 1
    return {m: v.astype(bool) for m, v in masks.items()}


def hill_mask(scene: Scene, window: Window) -> np.ndarray:
    """Bool terrain pixels in ``window``: the representation's hill cells, else the hills'
    outline polygons filled."""
    types = _types(scene, window)
    if types is not None:
        return types == int(Cell.HILL)
    mask = np.zeros((window[3] - window[1], window[2] - window[0]), np.uint8)
    for h in scene.hills:
        if len(h.polygon) >= 3:
            _fill(mask, h.polygon, window)
    return mask.astype(bool)


def opened(mask: np.ndarray, k: int) -> np.ndarray:
    """The morphological opening of a bool mask by a k × k square, without the half-pixel
    shift OpenCV gives an even kernel (its erosion and dilation share one anchor)."""
    kernel = np.ones((k, k), np.uint8)
    src = np.ascontiguousarray(mask).view(np.uint8)
    if k % 2:
        return cv2.morphologyEx(src, cv2.MORPH_OPEN, kernel).view(bool)
    a = k // 2
    eroded = cv2.erode(src, kernel, anchor=(a - 1, a - 1))
    return cv2.dilate(eroded, kernel, anchor=(a, a)).view(bool)


def clean(mask: np.ndarray, ppu: float) -> np.ndarray:
    """A material mask without the one- or two-pixel fringes (outlines, pixels given to it
    by vision's closing of the seams) that are no block: an opening by a 3-px square where
    the thinnest block (0.22 units) is at least 4.5 px thick, else by a 2-px one.

    >>> m = np.zeros((9, 9), bool); m[2:6, 2:6] = True; m[7, 0:3] = True
    >>> np.argwhere(clean(m, 18.0)).min(axis=0).tolist(), int(clean(m, 18.0).sum())
    ([2, 2], 16)
    """
    return opened(mask, 3 if 0.22 * ppu >= 4.5 else 2)


def veils(scene: Scene, masks: dict[str, np.ndarray],
          window: Window) -> dict[str, np.ndarray]:
    """Per material, the pixels of ``window`` its blocks may hide under: pigs and birds, and
    the pixels of other solid things within a pixel of it."""
    types = _types(scene, window)
    if types is None:
        return {m: np.zeros_like(mask) for m, mask in masks.items()}
    veil = np.isin(types, [int(c) for c in _VEILS])
    solid = np.isin(types, [int(c) for c in _SOLID])
    kernel = np.ones((3, 3), np.uint8)
    out = {}
    for m, mask in masks.items():
        near = cv2.dilate(mask.view(np.uint8), kernel).astype(bool)
        out[m] = veil | (solid & near & ~mask)
    return out


def seams(image: np.ndarray, masks: dict[str, np.ndarray],
          window: Window) -> dict[str, np.ndarray]:
    """Per material, the pixels of its mask clearly darker than the material's median
    (:data:`SEAM_DARKER` luminance levels, ITU-R 601 grey of the RGB screenshot): the outlines
    every block is drawn with, which also run between touching blocks that vision merged."""
    x0, y0, x1, y1 = window
    grey = cv2.cvtColor(np.ascontiguousarray(image[y0:y1, x0:x1]), cv2.COLOR_RGB2GRAY)
    out = {}
    for m, mask in masks.items():
        values = grey[mask]
        if values.size == 0:
            out[m] = mask
            continue
        out[m] = mask & (grey < float(np.median(values)) - SEAM_DARKER)
    return out
