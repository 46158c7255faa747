"""Find the slingshot: its bounding box in screen pixels (y down), also on a wooden platform.

The sling is a brown Y (class :data:`Colour.SLING`), about three times as tall as wide. It
may stand on the ground, on a hill, or on a wooden platform of the same brown; the platform is
cut off where the component's row width jumps (the Y's stem is narrow, a platform is wide).
Nothing assumes where on the screen it stands.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np

from game.scene import Sling
from vision.colours import Colour
from vision.components import components
from vision.look import Look

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SlingFind:
    """The sling found (or None), its pixel mask and the mask of a platform under it (H, W)."""

    sling: Sling | None
    mask: np.ndarray
    platform: np.ndarray


def _cut_platform(comp: np.ndarray) -> tuple[int, int]:
    """Rows (top, bottom_exclusive) of the sling part of a component mask (h, w) bool.

    Scans down the rows; a platform's (or a plank's) first row holds more pixels than the
    Y is wide anywhere above it, arms included, and far more than the stem just above.
    """
    widths = comp.sum(axis=1)
    any_col = comp.any(axis=1)
    first = np.argmax(comp, axis=1)
    last = comp.shape[1] - 1 - np.argmax(comp[:, ::-1], axis=1)
    spans = np.where(any_col, last - first + 1, 0)
    widest = 0
    stem_rows = max(4, comp.shape[0] // 6)
    for y in range(comp.shape[0]):
        if y >= 8 and widths[y] > 1.25 * widest + 2:
            stem = max(2.0, float(np.median(widths[max(0, y - stem_rows): y])))
            if widths[y] > 2.6 * stem + 4:
                return 0, y
        widest = max(widest, int(spans[y]))
    return 0, comp.shape[0]


def _trim_stem(part: np.ndarray) -> np.ndarray:
    """Drop pixels beside the stem in the lower half of a sling mask (h, w) bool (bits of a
    platform's or hill's edge that touch the stem's foot)."""
    h = part.shape[0]
    rows = part[int(0.5 * h): int(0.8 * h)]
    lefts, rights = [], []
    for row in rows:
        xs = np.nonzero(row)[0]
        if xs.size:
            lefts.append(xs[0])
            rights.append(xs[-1])
    if not lefts:
        return part
    lo, hi = int(np.median(lefts)) - 2, int(np.median(rights)) + 2
    out = part.copy()
    lower = out[int(0.5 * h):]
    lower[:, : max(lo, 0)] = False
    lower[:, hi + 1:] = False
    return out


def find_sling(classes: np.ndarray, scene: np.ndarray, ground_y: int | None,
               raw: bool = False, look: Look = Look.CHROME,
               image_height: int | None = None, image: np.ndarray | None = None) -> SlingFind:
    """Locate the slingshot in an (H, W) class map restricted to ``scene`` (bool mask).

    ``look`` says how the sling's box relates to its brown wood: the game's sprite has an
    outline the box includes; the simulator's looks draw known geometries. ``raw`` returns the
    brown wood's own box. ``image_height`` is the whole screenshot's height when the arrays
    are a band of it (sizes scale with it). ``image`` (the RGB band) tells a flat-shaded sling
    (any flat drawing, not only the simulator's) from the game's textured sprite.
    """
    height, width = classes.shape
    empty = np.zeros((height, width), bool)
    brown = (classes == Colour.SLING) & scene
    # the game's brown stops at the grass; the rendered stem may reach into the earth, which
    # hides everything else there
    if ground_y is not None and look is not Look.RENDER:
        brown[max(0, ground_y + 2):] = False
    # bridge the 1-px dark outline gaps between the Y's arms and stem; with a zero border,
    # as the closing would otherwise keep pixels it adds on the array's last row
    padded = cv2.copyMakeBorder(brown.astype(np.uint8), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    brown_u8 = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))[1:-1, 1:-1]
    comps = components(brown_u8, connectivity=8)
    stats = comps.stats
    min_h = max(12, int(0.05 * (image_height or height)))
    best: tuple[float, Sling, np.ndarray, np.ndarray] | None = None
    ok = (stats[:, 3] >= min_h) & (stats[:, 4] >= 0.3 * min_h)
    ok[0] = False
    for i in np.flatnonzero(ok).tolist():
        x, y, w, h, area = stats[i].tolist()
        comp = comps.crop(i)
        top, bottom = _cut_platform(comp)
        part = _trim_stem(comp[top:bottom])
        if part.sum() < 20:
            continue
        ys, xs = np.nonzero(part)
        sx, sy = x + int(xs.min()), y + top + int(ys.min())
        sw, sh = int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)
        if sh < min_h:
            continue
        aspect = sh / max(sw, 1)
        if not 1.8 <= aspect <= 6.0:
            log.debug("sling candidate %s: aspect %.2f", (sx, sy, sw, sh), aspect)
            continue
        fill = part.sum() / float(sw * sh)
        if fill > 0.75:  # a solid plank, not a Y
            log.debug("sling candidate %s: fill %.2f", (sx, sy, sw, sh), fill)
            continue
        # upper third must be wider than the stem (the Y's arms)
        upper = part[: max(1, sh // 3)]
        lower = part[sh // 2:]
        uw = np.ptp(np.nonzero(upper.any(axis=0))[0]) + 1 if upper.any() else 0
        lw = np.median(lower.sum(axis=1)) if lower.size else 0
        if uw < 1.3 * lw:
            log.debug("sling candidate %s: arms %d stem %.1f", (sx, sy, sw, sh), uw, lw)
            continue
        score = float(part.sum()) * (1.0 - abs(np.log(aspect / 3.2)) / 2) - 0.05 * sx
        if best is None or score > best[0]:
            smask = empty.copy()
            smask[y + top: y + bottom, x: x + w] = part
            pmask = empty.copy()
            pmask[y + bottom: y + h, x: x + w] = comp[bottom:]
            best = (score, Sling(sx, sy, sw, sh), smask, pmask)
    if best is None:
        return SlingFind(None, empty, empty)
    if raw:
        sling = best[1]
    elif look is Look.RENDER:
        sling = render_box(best[1])
    elif look is Look.FLAT or _flat_shaded(image, best[2]):
        sling = _flat_box(classes, best[2], best[1])
    else:
        sling = _full_box(best[1])
    return SlingFind(sling, best[2], best[3])


#: height / width of the sling graphic (the AIBirds box), measured on the tuning screenshots
SLING_ASPECT = 3.13


def _full_box(raw: Sling) -> Sling:
    """The sling's whole box from the box of its visible brown wood.

    The brown pixels miss the 2-px dark outline on the left and below the stem's last brown
    row; a loaded bird hides the arms' tops, so when the brown part is clearly shorter than a
    sling of that width the top is put where the graphic's aspect says it is.
    """
    x = raw.x - 2
    right = raw.x + raw.w
    w = right - x
    bottom = raw.y + raw.h - 2
    top = raw.y - 2
    expected = SLING_ASPECT * w
    if bottom - top < 0.92 * expected:
        top = int(round(bottom - expected))
    return Sling(x, top, w, bottom - top)


_DARK = (Colour.HILL, Colour.BLACK)

#: the flat-shaded (simulator) sling's geometry: h / w, and the stem's share of w
FLAT_ASPECT = 3.55
FLAT_STEM_SHARE = 0.28
#: a flat sling box off that aspect by more than this share has its arms hidden by the bird
FLAT_ASPECT_TOLERANCE = 0.12


def render_box(raw: Sling) -> Sling:
    """The box of the simulator's game-look sling from the extent of its wood.

    The renderer places the wood so that the official AIBirds vision's MBR rule (the wood's
    extent grown by a tenth of its width to the left, by a third of its height upwards, to
    w/10·12 and h/3·4; ``simulator.render_sprites.sling_geometry``) gives the launch model's
    box; applying the same rule inverts it. Extents are Java's: last pixel minus first.

    >>> render_box(Sling(184, 348, 18, 49)).box
    (183, 332, 18, 64)
    """
    w_f, h_f = raw.w - 1, raw.h - 1
    gx, gy = w_f // 10, h_f // 3
    x0, y0 = raw.x - gx, raw.y - gy
    x1 = max(raw.x + w_f, x0 + gx * 12)
    y1 = max(raw.y + h_f, y0 + gy * 4)
    return Sling(x0, y0, x1 - x0, y1 - y0)


def _flat_shaded(image: np.ndarray | None, mask: np.ndarray) -> bool:
    """Whether the sling's wood is one flat colour (a flat drawing), not the game's textured
    sprite. ``image`` (H, W, 3) uint8 RGB, ``mask`` (H, W) bool."""
    if image is None:
        return False
    ys, xs = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    if ys.size == 0:
        return False
    box = (slice(ys[0], ys[-1] + 1), slice(xs[0], xs[-1] + 1))
    px = image[box][mask[box]].astype(np.int32)
    if px.shape[0] < 10:
        return False
    packed = (px[:, 0] << 16) | (px[:, 1] << 8) | px[:, 2]
    _, counts = np.unique(packed, return_counts=True)
    return counts.max() >= 0.8 * px.shape[0]


def _flat_box(classes: np.ndarray, mask: np.ndarray, raw: Sling) -> Sling:
    """Box of a flat-shaded sling: its brown wood plus the dark leather bands on its arms'
    tops that touch it (the loaded bird may hide the wood between them)."""
    height, width = classes.shape
    x0, x1 = max(0, raw.x - raw.w // 2), min(width, raw.x + raw.w + raw.w // 2)
    y0, y1 = max(0, raw.y - raw.h // 2), raw.y + raw.h // 2
    win = mask[y0:y1, x0:x1] | np.isin(classes[y0:y1, x0:x1], _DARK)
    n, labels = cv2.connectedComponents(win.astype(np.uint8), connectivity=8)
    seeds = np.unique(labels[mask[y0:y1, x0:x1] & (labels > 0)])
    grown = np.isin(labels, seeds[seeds > 0])
    ys, xs = np.nonzero(grown)
    if ys.size == 0:
        return raw
    left, top = min(raw.x, x0 + int(xs.min())), min(raw.y, y0 + int(ys.min()))
    right = max(raw.x + raw.w, x0 + int(xs.max()) + 1)
    bottom = raw.y + raw.h
    aspect = (bottom - top) / max(1, right - left)
    if abs(aspect / FLAT_ASPECT - 1.0) > FLAT_ASPECT_TOLERANCE:
        # a big bird hides both arms: only the stem shows; size the Y from the stem's width
        stem = mask[bottom - max(3, raw.h // 4): bottom].sum(axis=1)
        stem_w = float(np.median(stem[stem > 0])) if (stem > 0).any() else 0.0
        if stem_w >= 2:
            w = int(round(stem_w / FLAT_STEM_SHARE))
            cols = np.nonzero(mask[bottom - 2])[0]
            cx = (cols.min() + cols.max()) / 2.0 if cols.size else raw.x + raw.w / 2.0
            left = int(round(cx - (w - 1) / 2.0))
            top = int(round(bottom - FLAT_ASPECT * w))
            return Sling(left, top, w, bottom - top)
    return Sling(left, top, right - left, bottom - top)
