"""TNT crates in all their looks, as boxes in screen pixels (y down).

* **The Chrome game's crate** (and the simulator's game look): a tan crate in wood colours
  (about RGB 194, 123, 64 — the sling's brown class) with a small dark label in its middle that
  carries red and white lettering. The crate touches wood blocks and merges with them, so it
  is found from its label: a small dark blob, wider than tall, ringed by crate colours, with
  lettering; the crate is the square around it (the label spans about 2/3 of the crate). A
  wooden crate lettered "TNT" in red with no dark label (another build's or Science Birds'
  crate, whose look no public text describes; an assumption) is found from its red lettering
  the same way.
* **A red crate** (the simulator's flat look; a crate in the TNT class): a square region of
  the TNT class that is flat-shaded (one fill and an outline) or lettered in red and white.

The facts about the Chrome crate come from the issue's description of the held-back
screenshots (tan crate, small dark label) and the official 2014 vision's TNT colours (9-bit
410/418 crate, 457 red and 511 white lettering; ``benchmarks/official_vision.py``).
"""

from __future__ import annotations

import cv2
import numpy as np

from game.scene import TNT
from vision.blocks import Region, regions
from vision.colours import Colour, in_classes

Box = tuple[int, int, int, int]

_CRATE = (Colour.SLING, Colour.WOOD)
_DARK = (Colour.HILL, Colour.BLACK)
#: the label's width as a share of the crate's side (the renderer draws 0.68)
LABEL_SHARE = 0.68


def _label_candidates(classes: np.ndarray, scene: np.ndarray, scale: float) -> list[Box]:
    """Small compact blobs, wider than tall, of a dark label (with its red lettering) or of
    red lettering straight on the wood (the letters joined across their gaps): where a
    crate's label may be."""
    dark = in_classes(classes, _DARK) & scene
    red = (classes == Colour.RED) & scene
    label = (dark | red).astype(np.uint8)
    label = cv2.morphologyEx(label, cv2.MORPH_CLOSE, np.ones((1, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(label, connectivity=8)
    out: list[Box] = []
    lo, hi = 6 * scale, 300 * scale
    w_, h_, a_ = stats[:, 2], stats[:, 3], stats[:, 4]
    ok = ((a_ >= lo) & (a_ <= hi) & (w_ >= 4) & (h_ >= 2) & (w_ >= 1.2 * h_) & (w_ <= 3.5 * h_)
          & (a_ >= 0.6 * w_ * h_))
    ok[0] = False
    for i in np.flatnonzero(ok).tolist():
        x, y, w, h, _area = (int(v) for v in stats[i])
        blob = labels[y: y + h, x: x + w] == i
        win = (slice(y, y + h), slice(x, x + w))
        if dark[win][blob].mean() >= 0.3 or red[win][blob].mean() >= 0.5:
            out.append((x, y, w, h))
    return out


def _crate_around(classes: np.ndarray, label: Box) -> Box | None:
    """The crate box around a label, when crate colours ring the label and lettering is on
    it; None otherwise."""
    height, width = classes.shape
    x, y, w, h = label
    side = int(round(w / LABEL_SHARE))
    cx, cy = x + w / 2.0, y + h / 2.0
    x0, y0 = int(round(cx - side / 2)), int(round(cy - side / 2))
    if x0 < 0 or y0 < 0 or x0 + side > width or y0 + side > height or side < 6:
        return None
    box = classes[y0: y0 + side, x0: x0 + side]
    ring = np.ones(box.shape, bool)
    ring[y - y0: y - y0 + h, x - x0: x - x0 + w] = False
    crate = np.isin(box[ring], _CRATE).mean()
    # lettering: red or white pixels on the label or its one-pixel border
    around = classes[max(0, y - 1): y + h + 1, max(0, x - 1): x + w + 1]
    lettered = bool(np.isin(around, (Colour.RED, Colour.WHITE)).any())
    if crate >= 0.6 and (lettered or crate >= 0.85):
        return (x0, y0, side, side)
    return None


def chrome_crates(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None
                  ) -> list[Box]:
    """Boxes of the Chrome game's tan TNT crates in an (H, W) class map."""
    height = image_height or classes.shape[0]
    scale = (height / 480.0) ** 2
    found: list[Box] = []
    for label in _label_candidates(classes, scene, scale):
        crate = _crate_around(classes, label)
        if crate is not None and not any(_overlap(crate, f) > 0.3 for f in found):
            found.append(crate)
    return found


def _overlap(a: Box, b: Box) -> float:
    ix = max(0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    return ix * iy / float(max(1, min(a[2] * a[3], b[2] * b[3])))


def _tnt_shaped(region: Region) -> bool:
    _, _, w, h = region.bbox
    return 0.6 <= w / h <= 1.6 and region.crop.sum() >= 0.5 * w * h


def _tnt_lettered(classes: np.ndarray, image: np.ndarray | None, region: Region) -> bool:
    """Whether a TNT-coloured box is a TNT crate: a flat-shaded render's box is one colour and
    its outline; a textured crate carries red and white lettering."""
    x, y, w, h = region.bbox
    if image is not None:
        px = image[y: y + h, x: x + w][region.crop.astype(bool)].astype(np.int32)
        packed = (px[:, 0] << 16) | (px[:, 1] << 8) | px[:, 2]
        counts = np.sort(np.unique(packed, return_counts=True)[1])[::-1]
        if packed.size and counts[:2].sum() >= 0.9 * packed.size:  # a fill and an outline
            return True
    y0, x0 = max(0, y - 2), max(0, x - 2)
    win = classes[y0: y + h + 2, x0: x + w + 2]
    return bool((win == Colour.RED).any() and (win == Colour.WHITE).any())


def red_crates(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None,
               image: np.ndarray | None = None) -> tuple[list[Region], np.ndarray]:
    """Square regions of the TNT colour class that are flat-shaded or lettered, and their
    (H, W) bool mask. ``image`` is the RGB screenshot (band) the classes came from."""
    height = image_height or classes.shape[0]
    width = classes.shape[1]
    scale = height * width / (840 * 480)
    mask = ((classes == Colour.TNT) & scene).astype(np.uint8)
    if not mask.any():
        return [], mask.astype(bool)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))

    def accept(region: Region) -> bool:
        return _tnt_shaped(region) and _tnt_lettered(classes, image, region)

    return regions(mask, 40 * scale, 0.02 * height * width, 5, accept=accept)


def find_tnt(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None,
             image: np.ndarray | None = None) -> tuple[list[TNT], np.ndarray]:
    """Every TNT crate (tan Chrome crates and red crates) and their (H, W) bool mask."""
    found, mask = red_crates(classes, scene, image_height, image)
    boxes = [r.bbox for r in found]
    for box in chrome_crates(classes, scene, image_height):
        if not any(_overlap(box, b) > 0.3 for b in boxes):
            boxes.append(box)
            x, y, w, h = box
            mask[y: y + h, x: x + w] = True
    return [TNT(b) for b in boxes], mask
