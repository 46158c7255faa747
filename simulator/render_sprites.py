"""The game's look, drawn procedurally: blocks, pigs, birds, TNT and the sling (screen px, y down).

Each function draws one object in place into an (H, W, 3) uint8 RGB image. Geometry is in
continuous screen pixels (pixel i covers [i, i+1)); polygons arrive as cv2 fixed-point int32
arrays with :data:`SHIFT` fractional bits (see :func:`fixed`).

The colours are the Chrome game's, measured on ``../shared/screenshots`` (the most frequent
exact colours of each material, of the pigs' body and snout, of the sling's wood) and checked
against the colour facts of the official 2014 AIBirds vision (``fantastdd/AngryBirdsSoftware``,
``ab.vision.VisionMBR``; see ``benchmarks/official_vision.py``), which works on 9-bit colours
``(r>>5, g>>5, b>>5)``: a pig must show its lime snout (9-bit 376) inside the pig green (250);
a red bird red (385) beside its beak (488) or belly (501); a blue bird blue (238) with a beak
(488); a yellow bird yellow (497) with a darker yellow (288); a black bird black (0) with a beak
(488) and dark red-brown (64); a white bird cream (510, 508) with its beak (490); the sling
wood 345 with the dark outline 64; a TNT crate tan (410, 418) with red (457) and white (511)
lettering. Colours of other objects avoid those codes so that nothing else looks like a pig or a
bird to that vision.
"""

from __future__ import annotations

import cv2
import numpy as np

RGB = tuple[int, int, int]

SHIFT = 4  # fractional bits for cv2 drawing coordinates
ONE = 1 << SHIFT

#: Every colour the game look uses, by name (R, G, B).
GAME: dict[str, RGB] = {
    # sky bands from the top, the far hills' silhouette, grass and the blue earth
    "sky_0": (148, 206, 222), "sky_1": (160, 210, 224), "sky_2": (172, 216, 226),
    "sky_3": (186, 222, 230), "sky_4": (198, 228, 236), "sky_5": (206, 232, 242),
    "sky_6": (212, 236, 248), "sky_7": (216, 238, 252), "far_hills": (206, 222, 246),
    "grass_dark": (48, 104, 16), "grass": (64, 124, 22), "grass_light": (96, 160, 32),
    "ground": (21, 32, 83), "ground_deep": (10, 19, 57), "ground_speck": (34, 50, 104),
    # terrain (static platforms) and blocks: fill, texture, outline
    "hill": (62, 40, 22), "hill_edge": (40, 26, 14), "hill_speck": (86, 58, 34),
    "wood": (226, 145, 38), "wood_dark": (210, 127, 30), "wood_light": (251, 190, 60),
    "wood_edge": (170, 90, 16),
    "ice": (144, 216, 250), "ice_dark": (110, 204, 248), "ice_light": (176, 228, 252),
    "ice_edge": (72, 168, 232),
    "stone": (160, 160, 160), "stone_dark": (130, 130, 130), "stone_light": (184, 184, 184),
    "stone_edge": (96, 96, 96),
    # the Chrome TNT crate: tan wood, a dark label with red and white lettering
    "tnt": (194, 123, 64), "tnt_frame": (214, 148, 84), "tnt_edge": (104, 60, 28),
    "tnt_label": (56, 40, 36), "tnt_red": (232, 48, 40), "tnt_white": (248, 248, 248),
    # pigs: body, lower shade, outline, snout, snout rim, nostrils, eyes
    "pig": (109, 226, 73), "pig_shade": (90, 196, 56), "pig_edge": (63, 128, 16),
    "pig_snout": (165, 233, 0), "pig_snout_rim": (120, 190, 20), "pig_nostril": (40, 90, 10),
    "eye": (255, 255, 255), "pupil": (20, 20, 20),
    # birds
    "red": (214, 0, 45), "red_belly": (232, 208, 176), "beak": (240, 176, 8),
    "yellow": (240, 216, 32), "yellow_shade": (156, 140, 20), "yellow_beak": (240, 144, 16),
    "blue": (96, 168, 192), "black": (24, 24, 24), "black_brow": (48, 16, 8),
    "white": (236, 236, 210), "white_shade": (240, 236, 144), "white_beak": (248, 184, 72),
    "egg": (250, 250, 236), "bird_edge": (72, 24, 16), "brow": (20, 20, 20),
    # the sling: wood (345, 418, 209, 273 in 9 bits), its dark outline and leather bands
    "sling": (166, 112, 53), "sling_light": (202, 151, 94), "sling_shade": (127, 65, 32),
    "sling_back": (147, 90, 44), "sling_outline": (48, 16, 8), "sling_band": (72, 36, 16),
    "trajectory": (255, 255, 255),
}

#: What some pigs of the game wear (:func:`pig_dress`; the simulator's levels have none, the
#: vision tests draw them): the helmet, the straw hat, the moustache, a hurt pig's bruises.
DRESS: dict[str, RGB] = {
    "helmet": (150, 150, 150), "helmet_rim": (100, 100, 100), "helmet_light": (200, 200, 200),
    "straw": (222, 184, 96), "straw_band": (140, 40, 30), "moustache": (90, 50, 20),
    "bruise": (200, 70, 170), "pig_hurt": (80, 170, 40),
}

#: fill, texture (dark, light) and outline colour names per block material
MATERIAL: dict[str, tuple[str, str, str, str]] = {
    "wood": ("wood", "wood_dark", "wood_light", "wood_edge"),
    "ice": ("ice", "ice_dark", "ice_light", "ice_edge"),
    "stone": ("stone", "stone_dark", "stone_light", "stone_edge"),
    "platform": ("hill", "hill_edge", "hill_speck", "hill_edge"),
}


def fixed(points_px: np.ndarray) -> np.ndarray:
    """Continuous screen points (N, 2) px → int32 cv2 fixed point with :data:`SHIFT` bits.

    cv2 puts pixel centres at integer coordinates; an edge at px = 10.0 lies between pixels 9
    and 10, so shift by −0.5 px to cover exactly the pixels whose centres are inside.
    """
    return np.round((np.asarray(points_px, np.float64) - 0.5) * ONE).astype(np.int32)


def _c(name: str) -> RGB:
    return GAME[name] if name in GAME else DRESS[name]


def disc(img: np.ndarray, cx: float, cy: float, r: float, colour: str) -> None:
    """A filled disc of radius r px at continuous (cx, cy)."""
    if r <= 0:
        return
    c = (int(round((cx - 0.5) * ONE)), int(round((cy - 0.5) * ONE)))
    cv2.circle(img, c, max(1, int(round(r * ONE))), _c(colour), -1, cv2.LINE_8, SHIFT)


def ellipse(img: np.ndarray, cx: float, cy: float, ax: float, ay: float, colour: str) -> None:
    """A filled axis-aligned ellipse (semi-axes ax, ay px) at continuous (cx, cy)."""
    c = (int(round((cx - 0.5) * ONE)), int(round((cy - 0.5) * ONE)))
    axes = (max(1, int(round(ax * ONE))), max(1, int(round(ay * ONE))))
    cv2.ellipse(img, c, axes, 0, 0, 360, _c(colour), -1, cv2.LINE_8, SHIFT)


def _rect(img: np.ndarray, x0: int, y0: int, x1: int, y1: int, colour: str) -> None:
    """Fill pixel columns x0…x1−1 and rows y0…y1−1 (clipped)."""
    h, w = img.shape[:2]
    x0, x1, y0, y1 = max(0, x0), min(w, x1), max(0, y0), min(h, y1)
    if x1 > x0 and y1 > y0:
        img[y0:y1, x0:x1] = _c(colour)


# ------------------------------------------------------------------------------ blocks
def block(img: np.ndarray, poly: np.ndarray, material: str) -> None:
    """A convex block: fill, grain or cracks along its long side, outline.

    ``poly`` is the (N, 2) int32 fixed-point outline (see :func:`fixed`)."""
    fill, dark, light, edge = MATERIAL[material]
    cv2.fillConvexPoly(img, poly, _c(fill), cv2.LINE_8, SHIFT)
    if len(poly) == 4:
        _grain(img, poly.astype(np.float64), dark, light)
    cv2.polylines(img, [poly], True, _c(edge), 1, cv2.LINE_8, SHIFT)


def _grain(img: np.ndarray, p: np.ndarray, dark: str, light: str) -> None:
    """Two texture lines parallel to the long sides of a quadrilateral (fixed point), at a
    third and two thirds of its short side: the wood's grain, the ice's and stone's streaks."""
    if np.hypot(*(p[1] - p[0])) < np.hypot(*(p[2] - p[1])):
        p = np.roll(p, -1, axis=0)  # make p0→p1 a long side
    short = np.hypot(*(p[3] - p[0])) / ONE
    if short < 5:
        return
    for t, colour in ((1 / 3, dark), (2 / 3, light)):
        a = p[0] + t * (p[3] - p[0])
        b = p[1] + t * (p[2] - p[1])
        inset = (b - a) * 0.12
        pa, pb = np.round(a + inset).astype(int), np.round(b - inset).astype(int)
        cv2.line(img, (int(pa[0]), int(pa[1])), (int(pb[0]), int(pb[1])), _c(colour), 1,
                 cv2.LINE_8, SHIFT)


def round_block(img: np.ndarray, cx: float, cy: float, r: float, material: str) -> None:
    """A circular block: outline ring, fill, a lighter arc of texture."""
    fill, _dark, light, edge = MATERIAL[material]
    disc(img, cx, cy, r, edge)
    disc(img, cx, cy, r - 1, fill)
    if r >= 5:
        disc(img, cx - 0.3 * r, cy - 0.3 * r, 0.25 * r, light)


def tnt(img: np.ndarray, poly: np.ndarray) -> None:
    """The Chrome game's TNT crate: tan planks in a lighter frame, a dark outline and a small
    dark label in the middle with red letters edged in white (``poly`` fixed point)."""
    p = poly.astype(np.float64) / ONE + 0.5  # back to continuous px
    cv2.fillConvexPoly(img, poly, _c("tnt_frame"), cv2.LINE_8, SHIFT)
    centre = p.mean(axis=0)
    inner = fixed(centre + 0.78 * (p - centre))
    cv2.fillConvexPoly(img, inner, _c("tnt"), cv2.LINE_8, SHIFT)
    cv2.polylines(img, [poly], True, _c("tnt_edge"), 1, cv2.LINE_8, SHIFT)
    size = float(np.sqrt(max(cv2.contourArea(p.astype(np.float32)), 1.0)))
    lw, lh = 0.34 * size, 0.2 * size
    x0, y0 = int(round(centre[0] - lw)), int(round(centre[1] - lh))
    x1, y1 = int(round(centre[0] + lw)), int(round(centre[1] + lh))
    _rect(img, x0, y0, x1, y1, "tnt_label")
    if x1 - x0 >= 4 and y1 - y0 >= 3:
        _rect(img, x0 + 1, y0 + 1, x1 - 1, y0 + 2, "tnt_white")
        step = max(2, (x1 - x0 - 2) // 3)
        for k in range(3):  # the three letters as red strokes
            lx = x0 + 1 + k * step
            _rect(img, lx, y0 + 2, min(lx + max(1, step - 1), x1 - 1), y1 - 1, "tnt_red")


# -------------------------------------------------------------------------------- pigs
def pig(img: np.ndarray, cx: float, cy: float, r: float) -> None:
    """A pig with its face: dark outline, green body (a shaded belly on big pigs), two ears,
    white eyes with pupils, and the big lime snout with two nostrils, centred on (cx, cy)."""
    if r >= 5:  # ears: bumps of the outline on top
        for side in (-1, 1):
            disc(img, cx + side * 0.45 * r, cy - 0.82 * r, 0.26 * r + 1, "pig_edge")
            disc(img, cx + side * 0.45 * r, cy - 0.82 * r, 0.26 * r, "pig")
    disc(img, cx, cy, r, "pig_edge")
    if r >= 9:
        disc(img, cx, cy, r - 1, "pig_shade")
        disc(img, cx, cy - 0.15 * r, r - 2, "pig")
    else:
        disc(img, cx, cy, max(1.0, r - 1), "pig")
    # the snout sits a little left of and below the centre, as measured on the real pigs
    nx, ny = cx - 0.1 * r, cy + 0.15 * r
    sx, sy = max(1.0, 0.4 * r), max(1.0, 0.28 * r)
    if r >= 9:
        ellipse(img, nx, ny, sx + 1, sy + 1, "pig_snout_rim")
    ellipse(img, nx, ny, sx, sy, "pig_snout")
    if r >= 5:
        for side in (-1, 1):
            if r >= 9:  # nostrils only where they leave the snout one piece
                disc(img, nx + side * 0.16 * r, ny, 0.07 * r, "pig_nostril")
            disc(img, nx + side * 0.62 * r, ny - 0.35 * r, max(1.0, 0.17 * r), "eye")
            disc(img, nx + side * 0.64 * r, ny - 0.35 * r, max(0.5, 0.07 * r), "pupil")


DRESSES = ("helmet", "hat", "moustache", "hurt")


def pig_dress(img: np.ndarray, cx: float, cy: float, r: float, dress: str) -> None:
    """What some pigs wear over their face (drawn after :func:`pig`): a grey ``helmet`` over
    the top half, a straw ``hat`` hiding all but a strip of the face, a dark ``moustache``
    across the snout's lower edge, or a ``hurt`` pig's bruises and darker patches."""
    if dress == "helmet":
        cv2.ellipse(img, _pt(cx, cy - 0.05 * r), _axes(1.08 * r, 1.0 * r), 0, 180, 360,
                    _c("helmet_rim"), -1, cv2.LINE_8, SHIFT)
        cv2.ellipse(img, _pt(cx, cy - 0.1 * r), _axes(0.95 * r, 0.9 * r), 0, 180, 360,
                    _c("helmet"), -1, cv2.LINE_8, SHIFT)
        disc(img, cx - 0.3 * r, cy - 0.6 * r, 0.18 * r, "helmet_light")
    elif dress == "hat":
        _rect(img, int(cx - 1.35 * r), int(cy - 0.05 * r), int(cx + 1.35 * r) + 1,
              int(cy + 0.15 * r) + 1, "straw")  # the brim, just above the snout
        ellipse(img, cx, cy - 0.55 * r, 0.85 * r, 0.65 * r, "straw")
        _rect(img, int(cx - 0.85 * r), int(cy - 0.3 * r), int(cx + 0.85 * r) + 1,
              int(cy - 0.12 * r) + 1, "straw_band")
    elif dress == "moustache":
        for side in (-1, 1):
            ellipse(img, cx + side * 0.3 * r, cy + 0.38 * r, 0.42 * r, 0.14 * r, "moustache")
    elif dress == "hurt":
        for side in (-1, 1):
            disc(img, cx + side * 0.62 * r, cy + 0.15 * r, 0.2 * r, "bruise")
        disc(img, cx + 0.35 * r, cy - 0.55 * r, 0.22 * r, "pig_hurt")
        disc(img, cx - 0.45 * r, cy + 0.6 * r, 0.18 * r, "pig_hurt")
    else:
        raise ValueError(f"pig dress must be one of {DRESSES}, got {dress!r}")


def _pt(cx: float, cy: float) -> tuple[int, int]:
    return (int(round((cx - 0.5) * ONE)), int(round((cy - 0.5) * ONE)))


def _axes(ax: float, ay: float) -> tuple[int, int]:
    return (max(1, int(round(ax * ONE))), max(1, int(round(ay * ONE))))


# ------------------------------------------------------------------------------- birds
def bird(img: np.ndarray, kind: str, cx: float, cy: float, r: float) -> None:
    """A bird of ``kind`` (red, yellow, blue, black, white, egg) facing right, at (cx, cy)."""
    if kind == "egg":
        ellipse(img, cx, cy, 0.85 * r, r, "egg")
        return
    body = {"red": "red", "yellow": "yellow", "blue": "blue", "black": "black",
            "white": "white"}[kind]
    edge = "black_brow" if kind == "black" else "bird_edge"
    disc(img, cx, cy, r, edge)
    disc(img, cx, cy, max(1.0, r - 1), body)
    if kind == "red" and r >= 3:
        ellipse(img, cx - 0.1 * r, cy + 0.5 * r, 0.55 * r, 0.3 * r, "red_belly")
    elif kind == "yellow" and r >= 3:
        ellipse(img, cx - 0.1 * r, cy + 0.55 * r, 0.6 * r, 0.25 * r, "yellow_shade")
    elif kind == "white" and r >= 3:
        ellipse(img, cx - 0.2 * r, cy + 0.5 * r, 0.5 * r, 0.3 * r, "white_shade")
        disc(img, cx - 0.1 * r, cy - r, max(1.0, 0.25 * r), "brow")  # the tuft
    elif kind == "black" and r >= 3:
        _rect(img, int(cx), int(cy - 1.35 * r), int(cx) + 1, int(cy - 0.9 * r), "black_brow")
    beak = {"yellow": "yellow_beak", "white": "white_beak"}.get(kind, "beak")
    ellipse(img, cx + 0.62 * r, cy + 0.12 * r, max(1.0, 0.32 * r), max(1.0, 0.2 * r), beak)
    if r >= 4:
        disc(img, cx + 0.25 * r, cy - 0.3 * r, 0.22 * r, "eye")
        disc(img, cx + 0.32 * r, cy - 0.3 * r, max(0.7, 0.1 * r), "pupil")
        if kind in ("red", "black"):
            brow = "black_brow" if kind == "black" else "brow"
            _rect(img, int(cx), int(cy - 0.6 * r), int(cx + 0.55 * r) + 1,
                  int(cy - 0.6 * r) + max(1, int(0.15 * r)), brow)


# ------------------------------------------------------------------------------- sling
def _mbr_span(start: int, size: int, frac: int, mult: int) -> tuple[int, int]:
    """Pixel extent (lo, hi) of the sling's wood whose official MBR box (the extent grown by
    ``extent // frac`` before and to ``(extent // frac) * mult`` — AIBirds' rule, w/10·12 and
    h/3·4) is ``start … start + size``, or the nearest such box when none is exact (the
    extent is hi − lo, as Java's ``Rectangle.add(point)`` measures it)."""
    best: tuple[int, int, int] | None = None
    for extent in range(1, size + 2):
        g = extent // frac
        lo = start + g
        x1 = max(lo + extent, start + g * mult)
        miss = abs(x1 - start - size)
        if best is None or miss < best[0]:
            best = (miss, lo, lo + extent)
    assert best is not None
    return best[1], best[2]


def sling_geometry(box: tuple[int, int, int, int]) -> dict[str, float]:
    """Where the sling's parts go for a box (x, y, w, h) px: the wood's pixel extent
    (``x_lo … x_hi``, ``top … bottom``, inclusive), post width, stem width, fork row."""
    x, y, w, h = box
    x_lo, x_hi = _mbr_span(x, w, 10, 12)
    top, bottom = _mbr_span(y, h, 3, 4)
    return {"x_lo": x_lo, "x_hi": x_hi, "top": top, "bottom": bottom,
            "post": max(2, round(0.3 * w)), "stem": max(2, round(0.28 * w)),
            "fork": y + 0.55 * h, "cap": y + max(1, round(0.08 * h))}


def sling_back(img: np.ndarray, box: tuple[int, int, int, int]) -> None:
    """The sling behind the bird: the stem and both posts' caps and leather bands."""
    g = sling_geometry(box)
    cx = (g["x_lo"] + g["x_hi"] + 1) / 2.0
    s, p = int(g["stem"]), int(g["post"])
    sx0 = int(round(cx - s / 2))
    fork, bottom = int(g["fork"]), int(g["bottom"])
    _rect(img, sx0 - 1, fork - 2, sx0 + s + 1, bottom + 1, "sling_outline")
    _rect(img, sx0, fork - 2, sx0 + s, bottom + 1, "sling")
    _rect(img, sx0, fork - 2, sx0 + 1, bottom + 1, "sling_light")
    y, cap, top = box[1], g["cap"], int(g["top"])
    for x0 in (int(g["x_lo"]), int(g["x_hi"]) + 1 - p):
        _rect(img, x0, y, x0 + p, int(cap), "sling_light")
        _rect(img, x0, int(cap), x0 + p, top - 1, "sling_band")
        _rect(img, x0, top - 1, x0 + p, top, "sling_outline")


def sling_front(img: np.ndarray, box: tuple[int, int, int, int]) -> None:
    """The sling's wood in front of the bird: both posts below their leather bands and their
    slants to the fork (the bird sits in the pouch between them), with the dark outline."""
    g = sling_geometry(box)
    cx = (g["x_lo"] + g["x_hi"] + 1) / 2.0
    s, p = g["stem"], int(g["post"])
    x_lo, x_hi, top, fork = int(g["x_lo"]), int(g["x_hi"]), int(g["top"]), g["fork"]
    # vertices on pixel centres: cv2 fills a polygon's boundary pixels too
    right = np.array([[x_hi + 1.5 - p, top + 0.5], [x_hi + 0.5, top + 0.5],
                      [cx + s / 2 - 0.5, fork + 0.5], [cx - s / 2 + 0.5, fork - 1.5]])
    left = np.array([[x_lo + 0.5, top + 0.5], [x_lo + p - 0.5, top + 0.5],
                     [cx + s / 2 - 0.5, fork - 1.5], [cx - s / 2 + 0.5, fork + 0.5]])
    _rect(img, x_lo - 1, top, x_lo, int(fork) - 1, "sling_outline")
    for poly, wood in ((right, "sling_back"), (left, "sling")):
        cv2.fillConvexPoly(img, fixed(poly), _c(wood), cv2.LINE_8, SHIFT)
    _rect(img, x_lo, top, x_lo + p, top + 4, "sling")
    _rect(img, x_hi + 1 - p, top, x_hi + 1, top + 4, "sling_back")
    _rect(img, x_lo, top, x_lo + 1, int(fork) - 2, "sling_light")
    _rect(img, x_hi, top, x_hi + 1, int(fork), "sling_shade")
    # the dark outline the official vision looks for, along the fork's inside
    ox = int(round(cx + s / 2))
    _rect(img, ox, int(fork) + 2, ox + 1, int(fork) + 4, "sling_outline")


#: roughly how much of each kind's sprite each colour covers in the game look (for colour maps
#: such as the SAIL-ON ground truth's ``colormap``); shares of one kind sum to 1
COLOUR_SHARES: dict[str, tuple[tuple[str, float], ...]] = {
    "wood": (("wood", 0.75), ("wood_dark", 0.08), ("wood_light", 0.07), ("wood_edge", 0.1)),
    "ice": (("ice", 0.75), ("ice_dark", 0.08), ("ice_light", 0.07), ("ice_edge", 0.1)),
    "stone": (("stone", 0.75), ("stone_dark", 0.08), ("stone_light", 0.07), ("stone_edge", 0.1)),
    "platform": (("hill", 0.8), ("hill_edge", 0.12), ("hill_speck", 0.08)),
    "tnt": (("tnt", 0.45), ("tnt_frame", 0.3), ("tnt_edge", 0.08), ("tnt_label", 0.07),
            ("tnt_red", 0.08), ("tnt_white", 0.02)),
    "pig": (("pig", 0.55), ("pig_shade", 0.12), ("pig_edge", 0.15), ("pig_snout", 0.1),
            ("eye", 0.05), ("pupil", 0.03)),
    "red": (("red", 0.7), ("red_belly", 0.1), ("beak", 0.05), ("bird_edge", 0.1), ("eye", 0.05)),
    "yellow": (("yellow", 0.7), ("yellow_shade", 0.1), ("yellow_beak", 0.05), ("bird_edge", 0.1),
               ("eye", 0.05)),
    "blue": (("blue", 0.8), ("beak", 0.05), ("bird_edge", 0.1), ("eye", 0.05)),
    "black": (("black", 0.8), ("beak", 0.05), ("black_brow", 0.1), ("eye", 0.05)),
    "white": (("white", 0.7), ("white_shade", 0.1), ("white_beak", 0.05), ("bird_edge", 0.1),
              ("eye", 0.05)),
    "egg": (("egg", 1.0),),
    "sling": (("sling", 0.5), ("sling_light", 0.15), ("sling_shade", 0.1), ("sling_back", 0.1),
              ("sling_band", 0.1), ("sling_outline", 0.05)),
}


def colour_shares(kind: str) -> tuple[tuple[RGB, float], ...]:
    """The game look's colours of a sprite kind with the share of the sprite each covers.

    >>> sum(share for _, share in colour_shares("pig"))
    1.0
    """
    if kind not in COLOUR_SHARES:
        raise ValueError(f"kind must be one of {tuple(COLOUR_SHARES)}, got {kind!r}")
    return tuple((_c(name), share) for name, share in COLOUR_SHARES[kind])
