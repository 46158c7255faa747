"""Ground truth → world: a :class:`~simulator.levels.Level` from Science Birds' GeoJSON.

The ground truth (messages 61–64, ``../shared/science-birds.md`` §2) is a list holding one
``FeatureCollection``: a ``Ground`` feature (``properties.yindex``, the ground row), the
``Slingshot`` polygon, one polygon per object and the ``Trajectory`` points — integer screen
px, y down (continuous frame: a vertex is a point, not a pixel), rounded, and in the noisy
form each object shifted by up to 2 px.

What each object is: in dev mode its ``label`` says it (``wood_rect_fat_1``,
``pig_basic_small_2``, ``bird_red_1``, ``TNT``, ``Platform``; the trailing damage stage is
ignored). Otherwise (``Object``) its ``colormap`` (8-bit RRRGGGBB colours with their shares)
says the kind — wood, ice, stone, pig, TNT, a bird's colour, terrain — by the nearest reference
colours, and its **shape** says the type: every block type, under the quarter turns of each
of the polygon's edge directions, is laid over the polygon (centroids together) and the best
overlap (IoU of the convex outlines) wins. Non-standard properties some servers add (ours
writes ``type`` and ``name``) are not read: the path must work against the real game.

The camera comes from the sling box and the ground row as for a screenshot
(:func:`simulator.reconstruct_camera.view_from`); where those do not fit a camera and sling on the
0.5-unit grid and the objects' own sizes disagree with the sling's scale by more than 2 % (the
real game's sling polygon spans its sprites, not the AIBirds box), the scale of the
rectangles is used instead.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from game.camera import Camera
from simulator import levels as lv
from simulator.geometry import BLOCK_SIZES, circle_radius
from simulator.params import PhysicsParams
from simulator.reconstruct_camera import Measured, view_from
from simulator.reconstruct_fit import outline_px
from simulator.reconstruct_level import (
    BIRD_NAMES,
    ReconstructError,
    Reconstruction,
    level_of,
)

__all__ = ["GTObject", "classify_colormap", "level_from_ground_truth", "parse_ground_truth",
           "reconstruct_ground_truth"]

#: Reference colours (R, G, B) of each kind: the simulator's flat and game looks and the
#: Chrome game's sprites (``simulator.render``, ``simulator.render_sprites``).
REFERENCE_COLOURS: dict[str, tuple[tuple[int, int, int], ...]] = {
    "wood": ((224, 146, 40), (226, 145, 38), (168, 100, 30), (170, 90, 16)),
    "ice": ((120, 205, 246), (144, 216, 250), (86, 168, 222), (72, 168, 232)),
    "stone": ((156, 156, 156), (160, 160, 160), (104, 104, 104), (96, 96, 96)),
    "pig": ((111, 219, 59), (109, 226, 73), (56, 132, 20), (63, 128, 16)),
    "tnt": ((190, 70, 40), (194, 123, 64), (90, 30, 16), (104, 60, 28)),
    "platform": ((62, 40, 22), (40, 26, 14)),
    "red": ((206, 10, 42), (214, 0, 45)),
    "yellow": ((248, 224, 36), (240, 216, 32)),
    "blue": ((100, 172, 206), (96, 168, 192)),
    "black": ((22, 22, 22), (24, 24, 24)),
    "white": ((236, 233, 206), (236, 236, 210)),
}
#: The smallest block-shape overlap (IoU) accepted; the types tried are those whose nominal
#: area is within this share of the polygon's.
MIN_IOU = 0.6
AREA_SLACK = 0.35
#: Pig radii (units) of the three sizes (half the collider width).
PIG_RADII = {"BasicSmall": 0.235, "BasicMedium": 0.39, "BasicBig": 0.495}
_LABEL = re.compile(r"^(?P<what>[a-z]+)_(?P<name>[a-z_]+?)(?:_\d+)?$")


@dataclass(frozen=True)
class GTObject:
    """One ground-truth object: ``kind`` (wood/ice/stone/pig/tnt/platform/a bird colour),
    ``name`` the type the label gives (``RectFat``, ``BasicSmall``…) or "", ``polygon``
    (N, 2) float64 screen px (y down)."""

    kind: str
    name: str
    polygon: np.ndarray


def _camel(snake: str) -> str:
    """``rect_fat`` → ``RectFat``.

    >>> _camel("square_hole"), _camel("basic_small")
    ('SquareHole', 'BasicSmall')
    """
    return "".join(part.capitalize() for part in snake.split("_"))


def _decode(code: int) -> tuple[float, float, float]:
    """An 8-bit RRRGGGBB colour → (R, G, B) at the centre of its bin."""
    return (((code >> 5) & 7) * 32 + 16.0, ((code >> 2) & 7) * 32 + 16.0, (code & 3) * 64 + 32.0)


def _reference_codes() -> dict[str, np.ndarray]:
    """Each kind's reference colours as the centres of their 8-bit bins, (n, 3)."""
    return {kind: np.array([_decode(((r >> 5) << 5) | ((g >> 5) << 2) | (b >> 6))
                            for r, g, b in refs])
            for kind, refs in REFERENCE_COLOURS.items()}


_REFERENCE_CODES = _reference_codes()


@lru_cache(maxsize=1024)
def _classify(entries: tuple[tuple[int, float], ...]) -> str:
    colours = np.array([_decode(code) for code, _ in entries])
    shares = np.array([share for _, share in entries])
    best, best_score = "", -1.0
    for kind, refs in _REFERENCE_CODES.items():
        d2 = ((colours[:, None, :] - refs[None, :, :]) ** 2).sum(axis=2).min(axis=1)
        score = float((shares * np.exp(-d2 / (2 * 40.0 ** 2))).sum())
        if score > best_score:
            best, best_score = kind, score
    return best


def classify_colormap(colormap: Sequence[dict]) -> str | None:
    """The kind whose reference colours lie nearest the colour map's colours (weighted by
    their shares), or None for an empty map.

    >>> classify_colormap([{"color": 240, "percent": 0.9}, {"color": 172, "percent": 0.1}])
    'wood'
    >>> classify_colormap([{"color": 120, "percent": 1.0}])
    'pig'
    """
    entries = tuple((int(e["color"]), float(e.get("percent", 0.0))) for e in colormap
                    if isinstance(e, dict) and "color" in e)
    return _classify(entries) if entries else None


def _label_kind(label: str) -> tuple[str, str] | None:
    """(kind, name) from a dev-mode label, or None for a plain one."""
    if label == "TNT":
        return ("tnt", "TNT")
    if label == "Platform":
        return ("platform", "Platform")
    m = _LABEL.match(label)
    if m is None:
        return None
    what, name = m.group("what"), m.group("name")
    if what in ("wood", "ice", "stone"):
        return (what, _camel(name))
    if what == "pig":
        return ("pig", _camel(name))
    if what == "bird" and name in BIRD_NAMES:
        return (name, BIRD_NAMES[name])
    return None


def _features(gt: object) -> list[dict]:
    if isinstance(gt, bytes | bytearray):
        gt = gt.decode("utf-8", errors="replace")
    if isinstance(gt, str):
        try:
            gt = json.loads(gt.strip())
        except json.JSONDecodeError as exc:
            raise ReconstructError(f"ground truth is not JSON: {exc}") from None
    if isinstance(gt, dict):
        gt = [gt]
    if not isinstance(gt, list) or not gt or not all(isinstance(g, dict) for g in gt):
        raise ReconstructError("expected the GeoJSON ground truth (a list holding a "
                               f"FeatureCollection), got {type(gt).__name__}")
    features: list[dict] = []
    for coll in gt:
        feats = coll.get("features")
        if not isinstance(feats, list):
            raise ReconstructError("expected a FeatureCollection with 'features' (the old "
                                   "ground-truth format is not read)")
        features.extend(f for f in feats if isinstance(f, dict))
    return features


def _polygon(feature: dict) -> np.ndarray | None:
    geom = feature.get("geometry") or {}
    if geom.get("type") != "Polygon":
        return None
    try:
        ring = np.asarray(geom["coordinates"][0], np.float64).reshape(-1, 2)
    except (KeyError, IndexError, TypeError, ValueError):
        return None
    if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
        ring = ring[:-1]
    return ring if len(ring) >= 3 and np.isfinite(ring).all() else None


def parse_ground_truth(gt: object) -> tuple[float | None, tuple[int, int, int, int] | None,
                                            list[GTObject]]:
    """(ground row, sling box (x, y, w, h), objects) of a ground truth (JSON text, bytes or
    the parsed list); :class:`ReconstructError` for anything else."""
    ground: float | None = None
    sling: tuple[int, int, int, int] | None = None
    objects: list[GTObject] = []
    for f in _features(gt):
        props = f.get("properties") or {}
        label = str(props.get("label", ""))
        if label == "Ground":
            try:
                ground = float(props["yindex"])
            except (KeyError, TypeError, ValueError):
                raise ReconstructError("Ground feature without a numeric yindex") from None
            continue
        if label == "Trajectory":
            continue
        poly = _polygon(f)
        if poly is None:
            continue
        if label == "Slingshot":
            x0, y0 = np.floor(poly.min(axis=0)).astype(int)
            x1, y1 = np.ceil(poly.max(axis=0)).astype(int)
            sling = (int(x0), int(y0), int(x1 - x0), int(y1 - y0))
            continue
        known = _label_kind(label)
        if known is None:
            kind = "platform" if label == "Platform" else classify_colormap(
                props.get("colormap") or [])
            if kind is None:
                continue
            known = (kind, "")
        objects.append(GTObject(known[0], known[1], poly))
    return ground, sling, objects


def _centroid(poly: np.ndarray) -> np.ndarray:
    m = cv2.moments(poly.astype(np.float32))
    if abs(m["m00"]) < 1e-9:
        return poly.mean(axis=0)
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])


@lru_cache(maxsize=4096)
def _nominal(block_type: str, rotation: float, ppu: float) -> tuple[np.ndarray, np.ndarray]:
    """A block type's outline (N, 2) px about its position, y down, and its centroid."""
    px = outline_px(block_type, rotation, ppu).astype(np.float32)
    return px, _centroid(px)


def _iou(a: np.ndarray, b: np.ndarray, area_b: float) -> float:
    inter, _ = cv2.intersectConvexConvex(a, b)
    union = cv2.contourArea(a) + area_b - inter
    return float(inter / union) if union > 0 else 0.0


def _edge_angles(hull: np.ndarray) -> list[float]:
    """World rotations in [0°, 90°) (CCW, y up) that lay a type's edges on the hull's."""
    angles: list[float] = []
    for i in range(len(hull)):
        d = hull[(i + 1) % len(hull)] - hull[i]
        if np.hypot(*d) < 3:
            continue
        a = round((-math.degrees(math.atan2(d[1], d[0]))) % 90.0, 2) % 90.0
        if all(min(abs(a - b), 90 - abs(a - b)) > 1.0 for b in angles):
            angles.append(a)
    return angles or [0.0]


def fit_block(poly: np.ndarray, ppu: float, name: str = "") -> tuple[str, float, np.ndarray,
                                                                       float]:
    """(type, rotation, position px, IoU) of the block type laid best over ``poly`` (px, y
    down): types whose nominal area is within :data:`AREA_SLACK` of the polygon's (or only
    ``name``), under the quarter turns of each hull edge's direction, centroids together."""
    hull = cv2.convexHull(poly.astype(np.float32)).reshape(-1, 2)
    centre = _centroid(hull)
    area = float(cv2.contourArea(hull))
    if name in BLOCK_SIZES:
        types = [name]
    else:
        types = [t for t in BLOCK_SIZES
                 if abs(float(cv2.contourArea(_nominal(t, 0.0, ppu)[0])) / max(area, 1.0) - 1)
                 <= AREA_SLACK] or list(BLOCK_SIZES)
    angles = _edge_angles(hull)
    best = ("", 0.0, centre, -1.0)
    for block_type in types:
        turns = [0.0] if circle_radius(block_type) is not None else [
            a + k * 90.0 for a in angles for k in range(4)]
        for rot in turns:
            outline, middle = _nominal(block_type, rot, ppu)
            shift = centre - middle
            iou = _iou(outline + shift.astype(np.float32), hull, area)
            if iou > best[3]:
                best = (block_type, (rot + 180.0) % 360.0 - 180.0, shift, iou)
    return best


def _rect_scale(objects: Sequence[GTObject], ppu: float) -> float | None:
    """The px-per-unit the labelled or four-cornered rectangles show, if enough do."""
    ratios = []
    for o in objects:
        if o.kind not in ("wood", "ice", "stone") or len(o.polygon) != 4:
            continue
        (_, _), (w, h), _ = cv2.minAreaRect(o.polygon.astype(np.float32))
        long_px, short_px = max(w, h), min(w, h)
        if o.name in BLOCK_SIZES and circle_radius(o.name) is None:
            bw, bh = BLOCK_SIZES[o.name]
            ratios.append(long_px / max(bw, bh))
            continue
        cands = [long_px / max(bw, bh) for bw, bh in BLOCK_SIZES.values()
                 if abs(long_px / max(bw, bh) / ppu - 1) < 0.15
                 and abs(short_px / min(bw, bh) / ppu - 1) < 0.25]
        if cands:
            ratios.append(min(cands, key=lambda q: abs(q - ppu)))
    return float(np.median(ratios)) if len(ratios) >= 3 else None


def _camera(ground: float | None, sling: tuple[int, int, int, int] | None,
            objects: Sequence[GTObject], width: int, height: int,
            notes: list[str]) -> tuple[Camera, tuple[float, float], bool]:
    if sling is None:
        raise ReconstructError("the ground truth has no Slingshot: a world needs its scale")
    x, y, w, h = sling
    g = float(ground) if ground is not None else float(y + h - 2)
    try:
        fit = view_from(Measured(width, height, x + w / 2, float(y), float(w + h), g))
    except ValueError as exc:
        raise ReconstructError(f"ground truth: {exc}") from None
    cam = fit.camera
    scale = None if fit.snapped else _rect_scale(objects, cam.ppu)
    if scale is not None and abs(scale / cam.ppu - 1) > 0.02:
        notes.append(f"the sling box says {cam.ppu:.2f} px/unit, the blocks {scale:.2f}: "
                     "the blocks' scale is used")
        view = width / scale
        cam = Camera(y=(g - height / 2) / scale - 3.5, max_width=view, width=width,
                     height=height)
    return cam, fit.slingshot, fit.snapped


def reconstruct_ground_truth(gt: object, width: int, height: int, *,
                             birds: Sequence[str] | None = None,
                             params: PhysicsParams | None = None) -> Reconstruction:
    """Rebuild the level a ``width`` × ``height`` ground truth describes (module docstring)."""
    ground, sling, objects = parse_ground_truth(gt)
    notes: list[str] = []
    cam, slingshot, snapped = _camera(ground, sling, objects, width, height, notes)
    p = params or PhysicsParams()
    blocks, pigs, tnt, platforms, queue = _objects(objects, cam, sling, p, notes)
    if birds is not None:
        queue = list(birds)
    if not queue:
        queue = ["BirdRed"]
        notes.append("no bird in the ground truth: one red bird assumed")
    level = level_of(cam, slingshot, queue, blocks, pigs, tnt, platforms, "<ground truth>", p)
    return Reconstruction(level, cam, tuple(notes), 0, snapped)


def _objects(objects: Sequence[GTObject], cam: Camera, sling: tuple[int, int, int, int] | None,
             p: PhysicsParams, notes: list[str]):
    blocks: list[lv.Block] = []
    pigs: list[lv.Pig] = []
    tnt: list[lv.TNT] = []
    platforms: list[lv.Platform] = []
    seen_birds: list[tuple[float, float, str]] = []
    for o in objects:
        if o.kind in ("wood", "ice", "stone"):
            block_type, rot, pos, iou = fit_block(o.polygon, cam.ppu, o.name)
            if iou < MIN_IOU:
                c = _centroid(o.polygon)
                notes.append(f"{o.kind} object at ({c[0]:.0f}, {c[1]:.0f}) fits no block type "
                             f"(best {block_type}, IoU {iou:.2f})")
                continue
            x, y = cam.to_world([pos])[0]
            blocks.append(lv.Block(block_type, o.kind, float(x), float(y), rot))
        elif o.kind == "pig":
            c = _centroid(o.polygon)
            r = float(np.hypot(*(o.polygon - c).T).mean()) / cam.ppu
            name = o.name if o.name in PIG_RADII else min(
                PIG_RADII, key=lambda k: abs(PIG_RADII[k] - r))
            x, y = cam.to_world([c])[0]
            pigs.append(lv.Pig(name, float(x), float(y)))
        elif o.kind == "tnt":
            x, y = cam.to_world([_centroid(o.polygon)])[0]
            tnt.append(lv.TNT(float(x), float(y)))
        elif o.kind == "platform":
            platforms.append(_platform(o.polygon, cam, p.platform_size))
        elif o.kind in BIRD_NAMES:
            c = _centroid(o.polygon)
            seen_birds.append((float(c[0]), float(c[1]), BIRD_NAMES[o.kind]))
    return blocks, pigs, tnt, platforms, _queue(seen_birds, sling)


def _platform(poly: np.ndarray, cam: Camera, size: float) -> lv.Platform:
    (cx, cy), (w, h), _ = cv2.minAreaRect(poly.astype(np.float32))
    box = cv2.boxPoints(((cx, cy), (w, h), _))
    d = box[1] - box[0]
    screen = math.degrees(math.atan2(float(d[1]), float(d[0])))
    length, thick = float(np.hypot(*d)), float(np.hypot(*(box[2] - box[1])))
    rot = (-screen + 90.0) % 180.0 - 90.0
    if abs(rot) < 0.5:
        rot = 0.0
    x, y = cam.to_world([[cx, cy]])[0]
    return lv.Platform(float(x), float(y), rot, max(1e-3, length / cam.ppu / size),
                       max(1e-3, thick / cam.ppu / size))


def _queue(seen: list[tuple[float, float, str]],
           sling: tuple[int, int, int, int] | None) -> list[str]:
    """Bird types in shooting order: the one in the sling box first, then nearest first."""
    if not seen:
        return []
    if sling is not None:
        x, y, w, h = sling
        ref = (x + 0.5 * w, y + 0.65 * w)
        first = min(seen, key=lambda b: math.hypot(b[0] - ref[0], b[1] - ref[1]))
    else:
        first = max(seen, key=lambda b: b[0])
    rest = sorted((b for b in seen if b is not first), key=lambda b: -b[0])
    return [first[2]] + [b[2] for b in rest]


def level_from_ground_truth(gt: object, width: int, height: int, *,
                            birds: Sequence[str] | None = None) -> lv.Level:
    """The level of :func:`reconstruct_ground_truth` alone."""
    return reconstruct_ground_truth(gt, width, height, birds=birds).level
