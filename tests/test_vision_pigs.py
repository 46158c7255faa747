"""Pigs that are hard to see: under a helmet, a straw hat or a moustache, hurt, behind debris,
touching or stacked — drawn with the game look's sprites (``benchmarks/vision_crops.py``; the
pig colours are the real pigs' measured ones) on a plain sky and on real screenshots.

Every real pig of ../shared/screenshots shows its lime snout; vision counts one pig per snout
and merges the pieces of one face, so a hat pig is found from a strip of its face and never
counted twice.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.vision import match_pigs
from benchmarks.vision_crops import HARD_CASES, draw_hard_pig, place_hard_pigs
from simulator import render_sprites as sprites
from vision.image_io import read_rgb
from vision.pipeline import analyse

CASES = HARD_CASES


def _score(found: list, truth: list) -> tuple[int, int, int]:
    tp = match_pigs([(p.x, p.y) for p in found], truth)
    return tp, len(found) - tp, len(truth) - tp


@pytest.mark.parametrize("case", CASES)
def test_hard_pigs_on_a_plain_sky(case: str) -> None:
    rng = np.random.default_rng(CASES.index(case))
    tp = fp = fn = 0
    for radius in (5.5, 7.0, 9.0, 11.0, 13.0):
        img = np.zeros((480, 840, 3), np.uint8)
        img[:] = sprites.GAME["sky_7"]
        img[400:] = sprites.GAME["ground"]
        truth = draw_hard_pig(img, case, 420.3, 250.6, radius, rng)
        a, b, c = _score(list(analyse(img).pigs), truth)
        tp, fp, fn = tp + a, fp + b, fn + c
    assert fp == 0 and fn == 0, (case, tp, fp, fn)


def test_hard_pigs_among_real_scenes(shared_dir: Path) -> None:
    folder = shared_dir / "screenshots"
    if not (folder / "truth.json").is_file():
        pytest.skip(f"no truth.json in {folder}")
    rng = np.random.default_rng(3)
    tp = fp = fn = 0
    for record in json.loads((folder / "truth.json").read_text())["images"][::3]:
        img, error = read_rgb(folder / record["file"])
        assert error is None, error
        ground = analyse(img).ground_y or 384
        truth = [tuple(p) for p in record["truth"]["pigs_xy"]]
        truth += place_hard_pigs(img, truth, 4, rng, ground)
        a, b, c = _score(list(analyse(img).pigs), truth)
        tp, fp, fn = tp + a, fp + b, fn + c
    assert tp / (tp + fp) >= 0.97 and tp / (tp + fn) >= 0.97, (tp, fp, fn)
