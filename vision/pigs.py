"""Pigs from the pig-green pixel class: centres and radii in screen pixels (y down).

Touching pigs form one green blob; it is split by repeatedly taking the deepest point of the
blob's distance transform as a pig centre (its depth is the radius) and removing that disc.
Debris and grass tips are too small or too thin to leave a disc of the minimum radius.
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


def pig_mask(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None
             ) -> np.ndarray:
    """(H, W) uint8 0/1: pig-green pixels with the eyes and snout holes filled.

    A hole is filled unless it is a sizeable patch of sky: the gaps between pigs piled on each
    other are, a pig's eyes and nostrils are small.
    """
    green = ((classes == Colour.PIG) & scene).astype(np.uint8)
    green = cv2.morphologyEx(green, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    contours, _ = cv2.findContours(green, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = np.zeros_like(green)
    cv2.drawContours(filled, contours, -1, 1, thickness=cv2.FILLED)
    holes = filled & (1 - green)
    if holes.any():
        comps = components(holes, connectivity=4)
        sky = (classes == Colour.BACKGROUND) | (classes == Colour.SKY)
        # eyes show a pale white too, but are small
        min_gap = 40.0 * ((image_height or classes.shape[0]) / 480.0) ** 2
        open_sky = ((comps.count_in(sky & (holes > 0)) > 0.5 * comps.stats[:, 4])
                    & (comps.stats[:, 4] >= min_gap))
        open_sky[0] = False
        filled &= ~comps.union(open_sky)
    return filled


def find_pigs(classes: np.ndarray, scene: np.ndarray, image_height: int | None = None
              ) -> tuple[list[Pig], np.ndarray]:
    """Pigs in an (H, W) class map restricted to ``scene``; also their (H, W) bool mask.
    ``image_height``: the screenshot's height when the arrays are a band of it."""
    height = image_height or classes.shape[0]
    min_r = max(2.0, MIN_RADIUS_FRACTION * height)
    mask = pig_mask(classes, scene, height)
    pigs: list[Pig] = []
    comps = components(mask, connectivity=8)
    st = comps.stats
    ok = (st[:, 4] >= np.pi * min_r * min_r) & (np.minimum(st[:, 2], st[:, 3]) >= 2 * min_r)
    ok[0] = False
    for i in np.flatnonzero(ok).tolist():
        x, y, w, h, _area = st[i].tolist()
        pad = 2
        comp = np.zeros((h + 2 * pad, w + 2 * pad), np.uint8)
        comp[pad:-pad, pad:-pad] = comps.crop(i)
        pigs.extend(split_discs(comp, x - pad, y - pad, min_r))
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
