"""What the strategy aims at in a scene: pigs, TNT boxes whose blast reaches pigs, structures.

Every point and box is in screen pixels (x right, y down); boxes are ``(x, y, w, h)``. The
scene scale ``s`` (px per launch-model unit, :attr:`game.scene.Sling.scale`) measures reach.

>>> from game.scene import Pig, Scene, Sling, TNT
>>> scene = Scene(840, 480, Sling(179, 262, 18, 73), "", pigs=(Pig(560, 411, 8),),
...               tnt=(TNT((590, 395, 20, 25)),))
>>> pigs = pig_targets(scene)
>>> [t.label() for t in [*pigs, *tnt_targets(scene, pigs, 91.0)]]
['pig at (560, 411)', 'tnt at (600, 408) reaching 1 pig(s)']
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from game.cells import BLOCKS, Cell
from game.scene import Box, Scene

#: A TNT box reaches pigs within this many scene scales (px per model unit) of its centre.
TNT_REACH_SCALE = 0.8
KINDS = ("pig", "tnt", "structure")


@dataclass(frozen=True)
class Target:
    """A point to aim at: centre (x, y) px, radius r px, its kind and how many pigs it reaches
    (a pig: 1; a TNT box: the pigs in its blast; a structure: the pigs it holds)."""

    x: float
    y: float
    r: float
    kind: str
    pigs_reached: int = 1

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Target: expected a kind in {KINDS}, got {self.kind!r}")

    @property
    def point(self) -> tuple[float, float]:
        return (self.x, self.y)

    @property
    def cell(self) -> int:
        """The representation's cell type of this target (TNT, else the pig)."""
        return Cell.TNT if self.kind == "tnt" else Cell.PIG

    def label(self) -> str:
        extra = f" reaching {self.pigs_reached} pig(s)" if self.kind == "tnt" else ""
        return f"{self.kind} at ({self.x:.0f}, {self.y:.0f}){extra}"


def pig_targets(scene: Scene) -> list[Target]:
    """One target per pig, in vision's order."""
    return [Target(float(p.x), float(p.y), float(p.r), "pig") for p in scene.pigs]


def tnt_targets(scene: Scene, pigs: list[Target], scale: float) -> list[Target]:
    """The TNT boxes whose blast (:data:`TNT_REACH_SCALE` × ``scale`` px) reaches a pig."""
    reach = TNT_REACH_SCALE * scale
    out = []
    for t in scene.tnt:
        x, y, w, h = t.bbox
        tx, ty, tr = x + w / 2.0, y + h / 2.0, max(w, h) / 2.0
        n = sum(1 for p in pigs if math.hypot(p.x - tx, p.y - ty) <= reach + p.r)
        if n:
            out.append(Target(tx, ty, tr, "tnt", n))
    return out


def structures(scene: Scene, scale: float) -> list[Box]:
    """Bounding boxes of block clusters: the representation's ice/wood/stone/TNT pixels (or
    vision's block boxes) merged when within 0.1·scale px of each other."""
    rep = scene.representation
    gap = max(1, int(round(0.1 * scale)))
    if rep is not None:
        mask = np.isin(rep[..., 0], (*BLOCKS, Cell.TNT)).astype(np.uint8)
    else:
        if not scene.blocks or scene.width <= 0 or scene.height <= 0:
            return []
        mask = np.zeros((scene.height, scene.width), np.uint8)
        for block in scene.blocks:
            bx, by, bw, bh = block.bbox
            mask[max(0, by): by + bh, max(0, bx): bx + bw] = 1
    if not mask.any():
        return []
    grown = cv2.dilate(mask, np.ones((2 * gap + 1, 2 * gap + 1), np.uint8))
    n, _, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    return [
        (int(stats[i, 0]) + gap, int(stats[i, 1]) + gap,
         max(1, int(stats[i, 2]) - 2 * gap), max(1, int(stats[i, 3]) - 2 * gap))
        for i in range(1, n)
    ]


def pigs_held(box: Box, pigs: list[Target]) -> int:
    """How many pigs lie in (or touch) the box.

    >>> pigs_held((600, 380, 100, 40), [Target(620, 372, 8, "pig"), Target(300, 150, 6, "pig")])
    1
    """
    x, y, w, h = box
    return sum(1 for p in pigs if x - p.r <= p.x <= x + w + p.r and y - p.r <= p.y <= y + h + p.r)


def structure_target(box: Box, pigs_reached: int) -> Target:
    """The centre of a structure's box as a target."""
    x, y, w, h = box
    return Target(x + w / 2.0, y + h / 2.0, min(w, h) / 2.0, "structure", pigs_reached)
