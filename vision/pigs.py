"""Pigs from their colours: centres and radii in screen pixels (y down), also half hidden.

A pig is found from any visible part with its characteristic colours:

1. **the pig's own greens** (class PIG: the body, its lime snout) are the seeds; the darker
   greens of its outline and shading (class GRASS) and the marks of a hurt pig (magenta
   bruises) count where they touch the seeds, the eyes and nostrils as filled holes;
2. **pieces of one pig** — a face split by a moustache, a helmet's strap or the brim of a hat,
   pieces a few pixels apart — are joined when the hull of the pieces is round (a single pig),
   not a capsule (two pigs side by side);
3. each blob is covered by discs (the distance transform's deepest points, a disc counting
   only when most of it is new), so touching or stacked pigs are separated;
4. every pig shows its **snout** — the lime that only pigs have — so each visible snout is
   one pig (sized by the disc that holds it): touching pigs are as many as their snouts, a
   pig is never counted twice, and a blob too thin for a disc (a pig under a straw hat shows
   a strip of its face) is still a pig; only a big green disc may be a pig without one.

Debris, ears peeking over a plank and grass tips are too small, too thin and snout-less to
count.
"""

from __future__ import annotations

import cv2
import numpy as np

from game.scene import Pig
from vision.colours import Colour
from vision.components import components

#: smallest pig radius in px at the 840x480 fully-zoomed-out view, relative to the height
MIN_RADIUS_FRACTION = 3.0 / 480
#: a candidate disc becomes a pig when this share of it is not yet covered
NEW_SHARE = 0.7
#: px added to a found pig's depth to cover its rim
RIM = 2.0
#: pieces whose gap is at most this many px (at 480 rows) may be one pig
PIECE_GAP = 2
#: the hull of the pieces of one pig fills at least this share of its enclosing circle
ROUND_SHARE = 0.62
#: lime snout pixels needed (at 480 rows) to call a thin blob a pig
SNOUT_PX = 4


def _lime(image: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pig snout's lime (bright green-yellow, about RGB 165, 233, 0)."""
    r, g, b = (image[..., k].astype(np.int16) for k in range(3))
    return (g >= 200) & (b <= 60) & (r >= 120) & (r <= 205) & (g - r >= 25)


def _bruise(image: np.ndarray) -> np.ndarray:
    """(H, W) bool: a hurt pig's magenta and purple marks."""
    r, g, b = (image[..., k].astype(np.int16) for k in range(3))
    return (r >= 120) & (b >= 100) & (g + 40 <= np.minimum(r, b))


def _bbox(mask: np.ndarray) -> tuple[slice, slice] | None:
    """Rows and columns that hold the mask's pixels, or None."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return None
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def pig_mask(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None,
             image: np.ndarray | None = None) -> np.ndarray:
    """(H, W) uint8 0/1: pig pixels — its greens, the darker greens and bruises touching
    them — with the eyes and nostrils filled. A hole is filled unless it is a sizeable patch
    of sky: the gaps between pigs piled on each other are, a pig's eyes and nostrils are small.
    Only the rectangle around the pig greens is worked on (same result, less work).
    """
    strong = ((classes == Colour.PIG) & scene).astype(np.uint8)
    out = np.zeros_like(strong)
    box = _bbox(strong)
    if box is None:
        return out
    pad = 3
    box = (slice(max(0, box[0].start - pad), box[0].stop + pad),
           slice(max(0, box[1].start - pad), box[1].stop + pad))
    strong, cls, inside = strong[box], classes[box], scene[box]
    near = cv2.dilate(strong, np.ones((3, 3), np.uint8)).astype(bool)
    weak = (cls == Colour.GRASS) & inside
    if image is not None:
        weak |= _bruise(image[box]) & inside
    green = strong | (weak & near).astype(np.uint8)
    green = np.asarray(cv2.morphologyEx(green, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)))
    contours, _ = cv2.findContours(green, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = np.zeros_like(green)
    cv2.drawContours(filled, contours, -1, 1, thickness=cv2.FILLED)
    holes = filled & (1 - green)
    if holes.any():
        comps = components(holes, connectivity=4)
        sky = (cls == Colour.BACKGROUND) | (cls == Colour.SKY)
        # eyes show a pale white too, but are small
        min_gap = 40.0 * ((image_height or classes.shape[0]) / 480.0) ** 2
        open_sky = ((comps.count_in(sky & (holes > 0)) > 0.5 * comps.stats[:, 4])
                    & (comps.stats[:, 4] >= min_gap))
        open_sky[0] = False
        filled = filled & ~comps.union(open_sky)
    out[box] = filled
    return out


def _join_pieces(mask: np.ndarray, gap: int) -> np.ndarray:
    """The pig mask with the pieces of one pig joined: pieces closer than ``gap`` px whose
    convex hull is round get the hull filled in (uint8 0/1, same shape)."""
    box = _bbox(mask)
    if gap <= 0 or box is None:
        return mask
    k = 2 * gap + 1
    out = mask.copy()
    y0, x0 = box[0].start, box[1].start
    sub = mask[box]
    clusters = components(cv2.dilate(sub, np.ones((k, k), np.uint8)), connectivity=8)
    for i in range(1, clusters.n):
        x, y, w, h, _ = (int(v) for v in clusters.stats[i])
        crop = sub[y: y + h, x: x + w] & clusters.crop(i)
        n_pieces, _ = cv2.connectedComponents(crop, connectivity=8)
        if n_pieces <= 2:  # one piece (label 0 is the background)
            continue
        pts = cv2.findNonZero(crop)
        hull = cv2.convexHull(pts)
        (_, _), radius = cv2.minEnclosingCircle(pts)
        if cv2.contourArea(hull) >= ROUND_SHARE * np.pi * radius * radius:
            cv2.fillConvexPoly(out[y0 + y: y0 + y + h, x0 + x: x0 + x + w], hull, 1)
    return out


#: where a pig's centre is from its snout's centroid, in pig radii (x right, y down),
#: measured on the 281 pigs of the shared screenshots (spread 0.05 and 0.1 radii)
SNOUT_TO_CENTRE = (0.11, -0.15)
#: a green disc without a visible snout is a pig only from this many smallest radii up
#: (every one of the 281 real pigs showed its snout; ears and debris do not have one)
SNOUTLESS_RADII = 2.5


def _snouts(lime: np.ndarray, min_px: float) -> list[tuple[float, float]]:
    """Centroids (x, y) px of the lime snouts in a blob's (h, w) bool crop."""
    closed = cv2.morphologyEx(lime.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, _labels, stats, cents = cv2.connectedComponentsWithStats(closed, connectivity=8)
    return [(float(cents[i][0]), float(cents[i][1])) for i in range(1, n)
            if stats[i][4] >= min_px]


def _blob_pigs(crop: np.ndarray, lime: np.ndarray, ox: int, oy: int, min_r: float,
               snout_px: float, flat: bool = False) -> list[Pig]:
    """The pigs of one blob (h, w) bool, offsets (ox, oy) to screen px: one per visible
    snout (the disc that holds it, else sized by the blob's width there), plus big green
    discs whose snout is hidden; every disc when ``flat`` (the flat look's pigs have no
    face)."""
    h, w = crop.shape
    discs: list[Pig] = []
    if min(w, h) >= 2 * min_r:
        pad = 2
        comp = np.zeros((h + 2 * pad, w + 2 * pad), np.uint8)
        comp[pad:-pad, pad:-pad] = crop
        discs = split_discs(comp, -pad, -pad, min_r)
    used: set[int] = set()
    out: list[Pig] = []
    for sx, sy in _snouts(lime & crop, snout_px):
        near = [(np.hypot(d.x - sx, d.y - sy), k) for k, d in enumerate(discs)
                if k not in used and np.hypot(d.x - sx, d.y - sy) <= max(d.r, 4.0)]
        if near:  # the whole face is visible: the disc's centre
            k = min(near)[1]
            used.add(k)
            out.append(Pig(ox + discs[k].x, oy + discs[k].y, discs[k].r))
            continue
        # a strip of a face: its width is the pig's, its centre where the snout says
        cols = np.flatnonzero(crop[int(round(min(max(sy, 0), h - 1)))])
        r = max(min_r, 0.5 * (cols.max() - cols.min() + 1)) if cols.size else min_r
        dx, dy = SNOUT_TO_CENTRE
        out.append(Pig(ox + sx + dx * r, oy + sy + dy * r, r))
    for k, d in enumerate(discs):
        if k not in used and (d.r >= SNOUTLESS_RADII * min_r or flat):
            out.append(Pig(ox + d.x, oy + d.y, d.r))
    return out


def find_pigs(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None,
              image: np.ndarray | None = None, flat: bool = False
              ) -> tuple[list[Pig], np.ndarray]:
    """Pigs in an (H, W) class map restricted to ``scene``; also their (H, W) bool mask.
    ``image`` is the RGB screenshot (band) the classes came from (for snouts and bruises;
    without it every pig needs a disc of ``SNOUTLESS_RADII`` smallest radii); ``flat``: the
    screenshot is the simulator's flat look, whose pigs have no faces;
    ``image_height``: the screenshot's height when the arrays are a band of it."""
    height = image_height or classes.shape[0]
    k = height / 480.0
    min_r = max(2.0, MIN_RADIUS_FRACTION * height)
    mask = _join_pieces(pig_mask(classes, scene, height, image), int(round(PIECE_GAP * k)))
    pigs: list[Pig] = []
    comps = components(mask, connectivity=8)
    st = comps.stats
    ok = st[:, 4] >= 0.5 * np.pi * min_r * min_r
    ok[0] = False
    for i in np.flatnonzero(ok).tolist():
        x, y, w, h, _area = st[i].tolist()
        win = (slice(y, y + h), slice(x, x + w))
        lime = (_lime(image[win]) & scene[win] if image is not None
                else np.zeros((h, w), bool))
        pigs.extend(_blob_pigs(comps.crop(i), lime, x, y, min_r, SNOUT_PX * k * k, flat))
    return pigs, mask.astype(bool)


def split_discs(comp: np.ndarray, ox: int, oy: int, min_r: float) -> list[Pig]:
    """Discs that cover a blob (h, w) uint8; offsets ox, oy to screen px.

    Candidates are the local maxima of the distance transform, deepest first; one becomes a
    pig when most of its disc is new (not covered by the pigs already taken): a touching or
    overlapping neighbour adds a mostly new disc, an ear or a bump on the outline does not.
    """
    dist = cv2.distanceTransform(comp, cv2.DIST_L2, 5)
    peak = (dist >= min_r) & (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8)))
    ys, xs = np.nonzero(peak)
    if ys.size == 0:
        return []
    order = np.argsort(-dist[ys, xs], kind="stable")
    covered = np.zeros(comp.shape, np.uint8)
    found: list[Pig] = []
    for k in order.tolist():
        cy, cx = int(ys[k]), int(xs[k])
        if covered[cy, cx]:
            continue
        r = float(dist[cy, cx])
        disc = np.zeros(comp.shape, np.uint8)
        cv2.circle(disc, (cx, cy), int(round(r)), 1, -1)
        area = float(disc.sum())
        new = float((disc & (1 - covered) & comp).sum())
        if area == 0 or new < NEW_SHARE * area:
            continue
        # sub-pixel centre: centroid of the near-maximal plateau around the peak
        near = (np.abs(ys - cy) <= 2) & (np.abs(xs - cx) <= 2) & (dist[ys, xs] >= r - 0.5)
        cxf, cyf = float(xs[near].mean()), float(ys[near].mean())
        found.append(Pig(ox + cxf, oy + cyf, r + 0.5))
        # the pig's disc out to its outline (the transform's depth stops a pixel short)
        cv2.circle(covered, (cx, cy), int(round(r + RIM)), 1, -1)
        if len(found) >= 40:
            break
    return found
