"""An independent checker: what the official 2014 AIBirds vision (its MBR part) would find.

The official naive agent (fantastdd/AngryBirdsSoftware, ``ClientNaiveAgent``) finds the sling,
the pigs and the bird on the sling with ``ab.vision.VisionMBR``. This module is **our own
re-implementation of the classification facts** of that vision, learned by reading it — not
its code — so that tests and benchmarks can ask "would the official agent see this
screenshot?" without a JVM. All coordinates are screen pixels, y down; boxes ``(x, y, w, h)``.

The facts (names ours):

* every pixel gets a 9-bit colour: the top 3 bits of R, G, B, ``(r>>5)<<6 | (g>>5)<<3 | b>>5``;
  segments are the 4-connected regions of one such colour, each with the Java bounding box of
  its pixels (``Rectangle(x, y, 1, 1)`` grown by ``add(point)``: one pixel short of the last
  column and row for regions wider or taller than one pixel);
* **sling**: in raster order, seeds of colour 345 are flooded (4-neighbours) through the
  sling colours ``SLING_FLOOD``; a sky-white column share ≥ 0.8 trims the sides; a region
  wider than tall is skipped; it is the sling when its box holds more than
  max(32, 0.1·w·h) pixels of 345 and at least one of 64 (the dark outline); the answer is
  that box grown by w/10 left, h/3 up (integer divisions, ``Rectangle.add``); the *first*
  region that passes wins;
* **pigs**: segments of 376 (the light green) merge when their boxes, dilated by half their
  size + 1, meet; the merged group is a pig when a segment of 250 (the pig green) meets the
  dilated bounds; the pig's box is the group's box dilated by half its size + 1;
* **birds**: red = 385 with 488 or 501 nearby; blue = 238 (merged with 165, 280, 344, 488, 416)
  with 488 and box wider than 3; yellow = 497 with 288 in its box; white = 490 (with 508,
  510) with both 508 and 510 in its box and its top within rows 60…385; black = 488 merged with
  0, 64, 146 whose box holds more than max(32, 0.1·area) pixels of 0, some of 64, none of 385;
  the bird on the sling is the topmost bird found (``getBirdTypeOnSling`` sorts by y).

>>> img = np.zeros((480, 840, 3), np.uint8); img[:] = (148, 206, 222)
>>> official_sling(img) is None, official_pigs(img), official_birds(img)
(True, [], [])
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from game.launch.aibirds2014 import official_release_points, reference_point

Box = tuple[int, int, int, int]

SLING_SEED = 345
SLING_FLOOD = (345, 418, 273, 281, 209, 346, 354, 282, 351)
SLING_OUTLINE = 64
SKY_WHITE = (511, 447)
PIG_LIGHT = 376
PIG_GREEN = 250


def quantise(image: np.ndarray) -> np.ndarray:
    """(H, W) int32 9-bit colours of an (H, W, 3) uint8 RGB screenshot."""
    q = (image >> 5).astype(np.int32)
    return (q[..., 0] << 6) | (q[..., 1] << 3) | q[..., 2]


@dataclass
class _Rect:
    """java.awt.Rectangle's arithmetic (x, y, w, h), mutable as in Java."""

    x: int
    y: int
    w: int
    h: int

    def add_rect(self, o: _Rect) -> None:
        if o.w < 0 or o.h < 0:
            return
        if self.w < 0 or self.h < 0:
            self.x, self.y, self.w, self.h = o.x, o.y, o.w, o.h
            return
        x0, y0 = min(self.x, o.x), min(self.y, o.y)
        x1, y1 = max(self.x + self.w, o.x + o.w), max(self.y + self.h, o.y + o.h)
        self.x, self.y, self.w, self.h = x0, y0, x1 - x0, y1 - y0

    def intersects(self, o: _Rect) -> bool:
        if self.w <= 0 or self.h <= 0 or o.w <= 0 or o.h <= 0:
            return False
        return (self.x < o.x + o.w and o.x < self.x + self.w and self.y < o.y + o.h
                and o.y < self.y + self.h)

    def dilated(self, dx: int, dy: int) -> _Rect:
        return _Rect(self.x - dx, self.y - dy, self.w + 2 * dx, self.h + 2 * dy)

    def cropped(self, width: int, height: int) -> _Rect:
        x, y, w, h = self.x, self.y, self.w, self.h
        x, y = max(x, 0), max(y, 0)
        w = width - x if x + w > width else w
        h = height - y if y + h > height else h
        return _Rect(x, y, w, h)

    def box(self) -> Box:
        return (self.x, self.y, self.w, self.h)


def _java_box(xmin: int, ymin: int, xmax: int, ymax: int) -> _Rect:
    """The box Java builds from a region's pixel extent: (x, y, 1, 1) grown by add(point)."""
    return _Rect(xmin, ymin, max(1, xmax - xmin), max(1, ymax - ymin))


@dataclass(frozen=True)
class _Segments:
    """The segments of the colours asked for, in the order the Java labelling meets them."""

    colour: np.ndarray  # (n,) int
    boxes: list[_Rect]


def _segments(codes: np.ndarray, wanted: tuple[int, ...]) -> _Segments:
    """The segments of the ``wanted`` colours, in the raster order of their first pixels."""
    order: list[tuple[int, int, _Rect]] = []
    for c in wanted:
        mask = (codes == c).astype(np.uint8)
        if not mask.any():
            continue
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=4)
        # the raster index of each label's first pixel
        _, first = np.unique(labels.ravel(), return_index=True)
        for i in range(1, n):
            x, y, w, h, _a = (int(v) for v in stats[i])
            order.append((int(first[i]), c, _java_box(x, y, x + w - 1, y + h - 1)))
    order.sort(key=lambda t: t[0])
    return _Segments(np.array([t[1] for t in order], np.int32), [t[2] for t in order])


def _hist(codes: np.ndarray, r: _Rect, colour: int) -> int:
    height, width = codes.shape
    x0, y0 = max(0, r.x), max(0, r.y)
    x1, y1 = min(width, r.x + r.w), min(height, r.y + r.h)
    if x1 <= x0 or y1 <= y0:
        return 0
    return int((codes[y0:y1, x0:x1] == colour).sum())


def official_sling(image: np.ndarray) -> Box | None:
    """The sling box the official MBR vision reports, or None."""
    codes = quantise(image)
    flood = np.isin(codes, SLING_FLOOD)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(flood.astype(np.uint8), connectivity=4)
    seeds = labels[codes == SLING_SEED]  # the seeds' regions, in raster order
    _, first = np.unique(seeds, return_index=True)
    for lab in seeds[np.sort(first)].tolist():
        x, y, w, h, _a = (int(v) for v in stats[lab])
        obj = _trim_shelf(codes, flood, _Rect(x, y, w - 1, h - 1))  # Java's add(point) extent
        if obj.w > obj.h:
            continue
        if (_hist(codes, obj, SLING_SEED) > max(32, 0.1 * obj.w * obj.h)
                and _hist(codes, obj, SLING_OUTLINE) != 0):
            obj.add_rect(_Rect(obj.x - obj.w // 10, obj.y - obj.h // 3, obj.w // 10 * 12,
                               obj.h // 3 * 4))
            return obj.box()
    return None


def _trim_shelf(codes: np.ndarray, flood: np.ndarray, obj: _Rect) -> _Rect:
    """The official rule that cuts a shelf under the sling (when the box's top-left pixel is
    sky-white, the height ends at that column's first sling pixel) and trims side columns
    that are ≥ 80 % white."""
    if obj.h <= 10:
        return obj
    if codes[obj.y, obj.x] in SKY_WHITE:
        hits = np.flatnonzero(flood[obj.y: obj.y + obj.h, obj.x])
        if hits.size:
            obj = _Rect(obj.x, obj.y, obj.w, int(hits[0]))

    def white_col(x: int) -> int:
        return _hist(codes, _Rect(x, obj.y, 1, obj.h), 511)

    while obj.w > 0 and white_col(obj.x) >= obj.h * 0.8:
        obj = _Rect(obj.x + 1, obj.y, obj.w - 1, obj.h)
    while obj.w > 0 and white_col(obj.x + obj.w) >= obj.h * 0.8 and obj.h > 10:
        obj = _Rect(obj.x, obj.y, obj.w - 1, obj.h)
    return obj


def official_pigs(image: np.ndarray) -> list[Box]:
    """The pig boxes the official MBR vision reports (duplicates and all)."""
    codes = quantise(image)
    height, width = codes.shape
    seg = _segments(codes, (PIG_LIGHT, PIG_GREEN))
    green = [b for c, b in zip(seg.colour, seg.boxes) if c == PIG_GREEN]
    light = [i for i, c in enumerate(seg.colour) if c == PIG_LIGHT]
    ignore: set[int] = set()
    out: list[Box] = []
    for k, n in enumerate(light):
        if n in ignore:
            continue
        box = seg.boxes[n]
        bounds = box.dilated(box.w // 2 + 1, box.h // 2 + 1)
        obj = box
        for m in light[k + 1:]:
            other = seg.boxes[m]
            b2 = other.dilated(other.w // 2 + 1, other.h // 2 + 1)
            if bounds.intersects(b2):
                bounds.add_rect(b2)
                obj.add_rect(other)
                ignore.add(m)
        if any(bounds.intersects(g) for g in green):
            out.append(obj.dilated(obj.w // 2 + 1, obj.h // 2 + 1).cropped(width, height).box())
    return out


def _group(seg: _Segments, n: int, members: tuple[int, ...], ignore: set[int],
           dx: int | None, dy_half: bool, mdx: int) -> tuple[_Rect, _Rect]:
    """Grow segment n's box by the later segments of ``members`` colours whose dilated boxes
    meet its dilated bounds (the official merge step); returns (bounds, obj)."""
    box = seg.boxes[n]
    bounds = box.dilated(dx if dx is not None else 1, box.h // 2 + 1 if dy_half else 2)
    obj = box
    for m in range(n + 1, len(seg.boxes)):
        if int(seg.colour[m]) not in members:
            continue
        other = seg.boxes[m]
        b2 = other.dilated(mdx, other.h // 2 + 1 if dy_half else 2)
        if bounds.intersects(b2):
            bounds.add_rect(b2)
            obj.add_rect(other)
            ignore.add(m)
    return bounds, obj


BIRD_COLOURS = (385, 488, 501, 238, 165, 280, 344, 416, 497, 490, 508, 510, 146, 64, 0)


def official_birds(image: np.ndarray) -> list[tuple[str, Box]]:
    """(type, box) of every bird the official MBR vision reports, red, yellow, blue, black,
    white in that order (as ``VisionMBR.findBirds``)."""
    codes = quantise(image)
    height, width = codes.shape
    segments = _segments(codes, BIRD_COLOURS)
    out: list[tuple[str, Box]] = []
    for kind, finder in (("red", _red), ("yellow", _yellow), ("blue", _blue),
                         ("black", _black), ("white", _white)):
        # fresh boxes: each finder grows its own, as the Java code does
        seg = _Segments(segments.colour, [_Rect(b.x, b.y, b.w, b.h) for b in segments.boxes])
        out.extend((kind, b) for b in finder(codes, seg, width, height))
    return out


def _seeds(seg: _Segments, colour: int) -> list[int]:
    return [i for i, c in enumerate(seg.colour) if c == colour]


def _any_meets(seg: _Segments, bounds: _Rect, colours: tuple[int, ...], obj: _Rect | None
               ) -> bool:
    hit = False
    for c, b in zip(seg.colour, seg.boxes):
        if int(c) in colours and bounds.intersects(b):
            hit = True
            if obj is None:
                break
            obj.add_rect(b)
    return hit


def _red(codes: np.ndarray, seg: _Segments, width: int, height: int) -> list[Box]:
    ignore: set[int] = set()
    out = []
    for n in _seeds(seg, 385):
        if n in ignore:
            continue
        bounds, obj = _group(seg, n, (385,), ignore, 1, True, 1)
        if _any_meets(seg, bounds, (488, 501), obj):
            out.append(obj.cropped(width, height).box())
    return out


def _blue(codes: np.ndarray, seg: _Segments, width: int, height: int) -> list[Box]:
    ignore: set[int] = set()
    out = []
    for n in _seeds(seg, 238):
        if n in ignore:
            continue
        bounds, obj = _group(seg, n, (238, 165, 280, 344, 488, 416), ignore, 1, True, 2)
        if _any_meets(seg, bounds, (488,), obj) and obj.w > 3:
            out.append(obj.cropped(width, height).box())
    return out


def _yellow(codes: np.ndarray, seg: _Segments, width: int, height: int) -> list[Box]:
    ignore: set[int] = set()
    out = []
    for n in _seeds(seg, 497):
        if n in ignore:
            continue
        _bounds, obj = _group(seg, n, (497,), ignore, 2, False, 2)
        obj = obj.dilated(2, 2).cropped(width, height)
        if _hist(codes, obj, 288) > 0:
            out.append(obj.box())
    return out


def _white(codes: np.ndarray, seg: _Segments, width: int, height: int) -> list[Box]:
    ignore: set[int] = set()
    out = []
    for n in _seeds(seg, 490):
        if n in ignore:
            continue
        _bounds, obj = _group(seg, n, (490, 508, 510), ignore, 2, False, 2)
        obj = obj.dilated(2, 2).cropped(width, height)
        if obj.y < 60 or obj.y > 385:
            continue
        if _hist(codes, obj, 510) > 0 and _hist(codes, obj, 508) > 0:
            out.append(obj.box())
    return out


def _black(codes: np.ndarray, seg: _Segments, width: int, height: int) -> list[Box]:
    ignore: set[int] = set()
    out = []
    for n in _seeds(seg, 488):
        if n in ignore:
            continue
        _bounds, obj = _group(seg, n, (488, 146, 64, 0), ignore, 2, False, 2)
        obj = obj.dilated(2, 2).cropped(width, height)
        if (_hist(codes, obj, 0) > max(32, 0.1 * obj.w * obj.h) and _hist(codes, obj, 64) > 0
                and _hist(codes, obj, 385) == 0):
            out.append(obj.box())
    return out


def official_bird_on_sling(image: np.ndarray) -> str | None:
    """The type ``getBirdTypeOnSling`` would report: the topmost bird found, or None."""
    birds = official_birds(image)
    if not birds:
        return None
    return min(birds, key=lambda kb: kb[1][1])[0]


def box_centre(box: Box) -> tuple[int, int]:
    """``Rectangle.getCenter()`` of a box, as the naive agent takes a pig's: integer px."""
    x, y, w, h = box
    return (int(x + w / 2.0), int(y + h / 2.0))


def naive_shot(image: np.ndarray, rng: np.random.Generator, first_shot: bool = True
               ) -> tuple[int, int, int, int] | None:
    """What the official naive agent (``ClientNaiveAgent.solve``) would shoot at this
    screenshot: ``(fx, fy, dx, dy)`` screen px (its reference point and the release point
    relative to it), or None when it sees no sling or no pig (it then shoots nothing).

    It picks a random pig, takes the high trajectory on a level's first shot when there are
    two, else the low one (5 in 6), using the official trajectory planner
    (:func:`game.launch.aibirds2014.official_release_points`).
    """
    sling = official_sling(image)
    pigs = official_pigs(image)
    if sling is None or not pigs:
        return None
    target = box_centre(pigs[int(rng.integers(len(pigs)))])
    points = official_release_points(sling, target)
    if first_shot and len(points) > 1:
        release = points[1]
    elif len(points) == 1:
        release = points[0]
    else:
        release = points[1] if int(rng.integers(6)) == 0 else points[0]
    fx, fy = (int(v) for v in reference_point(sling))
    return fx, fy, int(release[0]) - fx, int(release[1]) - fy
