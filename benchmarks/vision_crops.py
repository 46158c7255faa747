"""Annotated crops for vision: hard pigs and TNT crates set on real screenshots, with truth.

The shared real screenshots hold no TNT and few hidden pigs, so these are made: drawn with the
simulator's game-look sprites (``simulator.render_sprites``; their pig colours are the real
pigs' measured ones; the Chrome TNT crate follows the official 2014 vision's TNT colours —
9-bit 410/418 crate, 457 red and 511 white lettering, fantastdd/AngryBirdsSoftware
``VisionMBR.findTNTs`` — and the held-back crates' description, a tan crate about RGB 194, 123,
64 with a small dark label) onto the real screenshots of ``../shared/screenshots``, each crate
resting on what is under it, each pig in free space among the real scene. Everything is made
in memory, seeded: no shared data is copied. Screen pixels, y down.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simulator import render_sprites as sprites
from vision.colours import Colour, build_lut, classify

#: the hard pig cases: dressed pigs, a plank over the face, two touching, one on another
HARD_CASES: tuple[str, ...] = ("plain", "helmet", "hat", "moustache", "hurt", "debris",
                               "pair", "stack")

_SKYISH = (Colour.SKY, Colour.BACKGROUND, Colour.WHITE)


def crate(img: np.ndarray, cx: float, cy: float, side: float) -> None:
    """A Chrome TNT crate of ``side`` px centred on (cx, cy), axis-aligned, in place."""
    square = np.array([[cx - side / 2, cy - side / 2], [cx + side / 2, cy - side / 2],
                       [cx + side / 2, cy + side / 2], [cx - side / 2, cy + side / 2]])
    sprites.tnt(img, sprites.fixed(square))


def place_crates(img: np.ndarray, n: int, rng: np.random.Generator, ground: int
                 ) -> list[tuple[float, float, float]]:
    """Up to n crates (cx, cy, side px), 11–20 px, each resting on the first obstacle below
    the sky in its columns (x 250…800), apart from each other; drawn into ``img``."""
    sky = np.isin(classify(img, build_lut()), _SKYISH)
    placed: list[tuple[float, float, float]] = []
    for _ in range(60):
        if len(placed) == n:
            break
        side = float(rng.uniform(11, 20))
        x0 = int(rng.uniform(250, 800 - side))
        free = sky[100:ground, x0: x0 + int(side) + 1].all(axis=1)
        blocked = np.flatnonzero(~free)
        surface = 100 + (int(blocked[0]) if blocked.size else ground - 100)
        if surface - side < 110 or any(abs(x0 + side / 2 - px) < 30 and abs(surface - py) < 30
                                       for px, py, _ in placed):
            continue
        crate(img, x0 + side / 2, surface - side / 2, side)
        placed.append((x0 + side / 2, surface - side / 2, side))
    return placed


def _plank(img: np.ndarray, x: float, y: float, w: float, h: float, material: str) -> None:
    pts = np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    sprites.block(img, sprites.fixed(pts), material)


def draw_hard_pig(img: np.ndarray, case: str, cx: float, cy: float, r: float,
                  rng: np.random.Generator) -> list[tuple[float, float]]:
    """Draw one hard case (:data:`HARD_CASES`) around (cx, cy), radius r px; returns the true
    pig centres."""
    sprites.pig(img, cx, cy, r)
    pigs = [(cx, cy)]
    if case in sprites.DRESSES:
        sprites.pig_dress(img, cx, cy, r, case)
    elif case == "debris":  # a plank across the top of the pig, hiding up to its eyes
        material = str(rng.choice(["wood", "ice", "stone"]))
        _plank(img, cx - 1.6 * r, cy - r * float(rng.uniform(0.3, 1.0)), 3.2 * r, 0.5 * r,
               material)
    elif case == "pair":  # two pigs side by side, touching
        r2 = float(rng.uniform(5, 13))
        x2, y2 = cx + r + r2 - 1, cy + r - r2
        sprites.pig(img, x2, y2, r2)
        pigs.append((x2, y2))
    elif case == "stack":  # a smaller pig standing on this one
        r2 = float(rng.uniform(5, 10))
        x2, y2 = cx + 1, cy - r - r2 + 1
        sprites.pig(img, x2, y2, r2)
        pigs.append((x2, y2))
    elif case != "plain":
        raise ValueError(f"hard pig case must be one of {HARD_CASES}, got {case!r}")
    return pigs


def place_hard_pigs(img: np.ndarray, truth: list[tuple[float, float]], n: int,
                    rng: np.random.Generator, ground: int) -> list[tuple[float, float]]:
    """Up to n hard cases at random places clear of the known pigs ``truth``; returns the
    new pig centres (drawn into ``img``)."""
    new: list[tuple[float, float]] = []
    for _ in range(n):
        r = float(rng.uniform(5, 13))
        cx, cy = float(rng.uniform(330, 780)), float(rng.uniform(140, ground - r))
        if any(np.hypot(cx - x, cy - y) < 2.5 * r + 14 for x, y in truth + new):
            continue
        new += draw_hard_pig(img, str(rng.choice(HARD_CASES)), cx, cy, r, rng)
    return new


def crop_record(record: dict[str, Any], image: np.ndarray, ground: int,
                rng: np.random.Generator) -> tuple[dict[str, Any], np.ndarray]:
    """A copy of a real screenshot with 3 hard pigs and 3 crates added, and its truth record
    (the original truth plus the new pigs and crates)."""
    img = image.copy()
    truth_pigs = [tuple(p) for p in record["truth"].get("pigs_xy", [])]
    pigs = truth_pigs + place_hard_pigs(img, truth_pigs, 3, rng, ground)
    crates = place_crates(img, 3, rng, ground)
    truth = dict(record["truth"], pigs_xy=[list(p) for p in pigs], pig_count=len(pigs),
                 tnt_count=len(crates), tnt_xy=[[x, y] for x, y, _ in crates])
    return dict(record, file=f"{record['file']}+crops", truth=truth), img
