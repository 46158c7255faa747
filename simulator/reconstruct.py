"""Scene → world: a simulator :class:`~simulator.levels.Level` rebuilt from what the agent sees.

Two sources, one result — a level the simulator plays, so that a strategy can fly candidate
shots in the world it is looking at:

* :func:`reconstruct_scene` / :func:`level_from_scene` — vision's :class:`game.scene.Scene`
  (screen px, y down) and, best, the screenshot it was seen in;
* :func:`reconstruct_ground_truth` / :func:`level_from_ground_truth` — the Science Birds
  ground truth (GeoJSON of messages 61–64, :mod:`simulator.reconstruct_gt`), where the server
  offers it: exact polygons and, in dev mode, labels.

The pieces, each in its module (``docs/reconstruct.md`` tells the whole story):

* **camera and sling** (:mod:`simulator.reconstruct_camera`): px ↔ world through the
  simulator's own zoomed-out camera, from the sling box and the ground row, on the 0.5-unit
  grid of level files where that reproduces the measurements;
* **pixels** (:mod:`simulator.reconstruct_masks`): each material's pixels, what may hide them,
  the outlines between touching blocks (from the screenshot);
* **blocks** (:mod:`simulator.reconstruct_fit`): each region explained as nominal blocks of
  the 12 types, turned;
* **pigs** by radius (BasicSmall / Medium / Big; vision's radius includes ears and outline),
  **TNT** at its box's centre, the **birds** in shooting order (the one on the sling, then the
  waiting ones nearest first) unless ``birds=`` gives the queue;
* **terrain** (:mod:`simulator.reconstruct_terrain`): hills as shells of static slabs;
* **rest** (:mod:`simulator.reconstruct_level`): upright bodies let down onto their supports.

Frames: screen px, y down, continuous (pixel i covers [i, i+1); vision's pixel indices are
moved to pixel centres, +0.5); world units, y up; rotations degrees CCW in the world.

Bad input: a scene without a sling (a menu, a black screenshot) raises
:class:`ReconstructError` with vision's reason; whatever cannot be explained (pixels no block
fits, an unknown shape) is left out and said in one line of :attr:`Reconstruction.notes`.
The work is bounded by counts (scan steps per region), never by the clock.

>>> from game.scene import Pig, Sling
>>> scene = Scene(840, 480, Sling(183, 332, 18, 64), pigs=(Pig(559.5, 386.5, 7.0),),
...               ground_y=394)
>>> level = level_from_scene(scene)
>>> level.camera.max_width, level.slingshot, level.birds
(30.0, (-8.0, -2.5), ('BirdRed',))
>>> [(p.type, round(p.x, 2), round(p.y, 3)) for p in level.pigs]
[('BasicSmall', 5.0, -3.275)]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import cv2
import numpy as np

from game.camera import Camera
from game.scene import Scene
from simulator import levels as lv
from simulator.params import PhysicsParams
from simulator.reconstruct_camera import Measured, ViewFit, view_from
from simulator.reconstruct_fit import BlockFit, fit_region
from simulator.reconstruct_gt import level_from_ground_truth, reconstruct_ground_truth
from simulator.reconstruct_level import BIRD_NAMES, ReconstructError, Reconstruction, level_of
from simulator.reconstruct_masks import (
    Window,
    busy_window,
    clean,
    hill_mask,
    material_masks,
    seams,
    veils,
)
from simulator.reconstruct_terrain import SlabPx, slabs_from_mask

__all__ = [
    "Reconstruction", "ReconstructError", "ViewFit", "infer_camera", "infer_view",
    "level_from_ground_truth", "level_from_scene", "reconstruct_ground_truth",
    "reconstruct_scene",
]

#: Pig radius (units, as vision measures it: ears and outline included) between the sizes
#: (nominal 0.235, 0.39, 0.495).
PIG_SMALL_MEDIUM = 0.33
PIG_MEDIUM_BIG = 0.46
#: The smallest block region kept, in px at 28 px/unit (scaled with ppu²).
MIN_REGION_PX = 10
#: Margin (px) around a region's box, so that blocks partly hidden fit whole.
MARGIN_PX = 3


def _measure(scene: Scene) -> Measured:
    if scene.sling is None:
        raise ReconstructError(f"no sling in the scene ({scene.reason or 'not found'}): "
                               "a world needs its scale and origin")
    if scene.width < 16 or scene.height < 16:
        raise ReconstructError(f"expected a screenshot of at least 16×16 px, got "
                               f"{scene.width}×{scene.height}")
    x, y, w, h = scene.sling.box
    # no ground seen: the sling stands on it, as in most levels (its foot two rows up)
    ground = float(y + h - 2) if scene.ground_y is None else float(scene.ground_y)
    return Measured(scene.width, scene.height, x + w / 2, float(y), float(w + h), ground)


def infer_view(scene: Scene) -> ViewFit:
    """The camera and sling that show ``scene`` (:mod:`simulator.reconstruct_camera`), or
    :class:`ReconstructError` for a scene without a sling.

    >>> from game.scene import Sling
    >>> fit = infer_view(Scene(840, 480, Sling(183, 332, 18, 65), ground_y=394))
    >>> fit.camera.max_width, fit.camera.y, fit.slingshot, fit.snapped
    (30.0, 2.0, (-8.0, -2.5), True)
    >>> infer_view(Scene(640, 480, Sling(91, 245, 13, 41), ground_y=286)).camera.max_width
    35.0
    """
    return view_from(_measure(scene))


def infer_camera(scene: Scene) -> Camera:
    """The camera of :func:`infer_view`."""
    return infer_view(scene).camera


def _birds(scene: Scene, birds: Sequence[str] | None) -> tuple[tuple[str, ...], list[str]]:
    """The queue (level bird types, the one on the sling first) and a note if assumed."""
    if birds is not None:
        queue = tuple(birds)
        if not queue or any(b not in lv.BIRD_TYPES for b in queue):
            raise ReconstructError(f"expected birds= of the types {lv.BIRD_TYPES}, got "
                                   f"{queue!r}")
        return queue, []
    on = [b for b in scene.birds if b.on_sling]
    rest = sorted((b for b in scene.birds if not b.on_sling), key=lambda b: -b.x)
    queue = tuple(BIRD_NAMES[b.type] for b in on[:1] + rest)
    if not queue:
        return ("BirdRed",), ["no bird seen: one red bird assumed"]
    return queue, []


def _pigs(scene: Scene, cam: Camera) -> list[lv.Pig]:
    out = []
    for p in scene.pigs:
        r = p.r / cam.ppu
        kind = ("BasicSmall" if r < PIG_SMALL_MEDIUM else
                "BasicMedium" if r < PIG_MEDIUM_BIG else "BasicBig")
        x, y = cam.to_world([[p.x + 0.5, p.y + 0.5]])[0]
        out.append(lv.Pig(kind, float(x), float(y)))
    return out


def _tnt(scene: Scene, cam: Camera) -> list[lv.TNT]:
    out = []
    for t in scene.tnt:
        x, y, w, h = t.bbox
        cx, cy = cam.to_world([[x + w / 2, y + h / 2]])[0]
        out.append(lv.TNT(float(cx), float(cy)))
    return out


def _fit_blocks(scene: Scene, cam: Camera, image: np.ndarray | None,
                window: Window) -> tuple[list[BlockFit], int, list[str]]:
    """Every block region of the scene fitted: the fits, the pixels left, one note each."""
    fits: list[BlockFit] = []
    unexplained = 0
    notes: list[str] = []
    min_px = MIN_REGION_PX * (cam.ppu / 28.0) ** 2
    raw = material_masks(scene, window)
    hidden = veils(scene, raw, window)
    if image is not None:
        for material, seam in seams(image, raw, window).items():
            raw[material] = raw[material] & ~seam
            hidden[material] = hidden[material] | seam
    H, W = raw["wood"].shape
    wx, wy = window[:2]
    for material, mask in raw.items():
        mask = clean(mask, cam.ppu)
        if not mask.any():
            continue
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8),
                                                               connectivity=4)
        for i in range(1, n):
            x, y, w, h, area = (int(v) for v in stats[i])
            if area < min_px:
                continue
            x0, y0 = max(0, x - MARGIN_PX), max(0, y - MARGIN_PX)
            x1, y1 = min(W, x + w + MARGIN_PX), min(H, y + h + MARGIN_PX)
            found, left = fit_region(labels[y0:y1, x0:x1] == i, cam.ppu, material,
                                     wx + x0, wy + y0, unknown=hidden[material][y0:y1, x0:x1])
            fits.extend(found)
            if left:
                unexplained += left
                notes.append(f"{material} region at ({wx + x}, {wy + y}) {w}×{h} px: {left} "
                             "px no block explains")
    return fits, unexplained, notes


def _block_of(fit: BlockFit, cam: Camera) -> lv.Block:
    x, y = cam.to_world([[fit.cx, fit.cy]])[0]
    return lv.Block(fit.type, fit.material, float(x), float(y), fit.rotation)


def _platform_of(slab: SlabPx, cam: Camera, size: float) -> lv.Platform:
    x, y = cam.to_world([[slab.cx, slab.cy]])[0]
    return lv.Platform(float(x), float(y), slab.rotation, slab.length / cam.ppu / size,
                       slab.thickness / cam.ppu / size)


def reconstruct_scene(scene: Scene, image: np.ndarray | None = None, *,
                      birds: Sequence[str] | None = None,
                      params: PhysicsParams | None = None) -> Reconstruction:
    """Rebuild the level ``scene`` shows (module docstring).

    ``image`` the screenshot the scene was seen in ((H, W, 3) uint8 RGB): its block outlines
    separate touching blocks of one material, which vision reports as one region — without it
    such regions are decomposed by their shape alone (ambiguous: two RectSmall stacked look
    like a RectFat). ``birds`` the queue (level bird types, the one on the sling first) where
    the agent knows better than the screenshot; ``params`` the physics whose body sizes the
    bodies are rested with."""
    if image is not None and getattr(image, "shape", None) != (scene.height, scene.width, 3):
        raise ReconstructError(f"expected the scene's {scene.width}×{scene.height} RGB "
                               f"screenshot, got shape {getattr(image, 'shape', None)}")
    fit = infer_view(scene)
    cam = fit.camera
    queue, notes = _birds(scene, birds)
    if not fit.snapped:
        notes.append(f"camera and sling off the 0.5-unit grid (a round fit misses by "
                     f"{fit.residual_px:.1f} px): view {cam.max_width:.3f} units, "
                     f"camera y {cam.y:.3f}")
    p = params or PhysicsParams()
    window = busy_window(scene)
    fits, unexplained, fit_notes = _fit_blocks(scene, cam, image, window)
    notes.extend(fit_notes)
    wx, wy = window[:2]
    slabs = slabs_from_mask(hill_mask(scene, window), cam.ppu, float(cam.ground_row - wy))
    platforms = [_platform_of(replace(s, cx=s.cx + wx, cy=s.cy + wy), cam, p.platform_size)
                 for s in slabs]
    level = level_of(cam, fit.slingshot, queue, [_block_of(f, cam) for f in fits],
                     _pigs(scene, cam), _tnt(scene, cam), platforms, "<scene>", p)
    return Reconstruction(level, cam, tuple(notes), unexplained, fit.snapped)


def level_from_scene(scene: Scene, image: np.ndarray | None = None, *,
                     birds: Sequence[str] | None = None) -> lv.Level:
    """The level of :func:`reconstruct_scene` alone."""
    return reconstruct_scene(scene, image, birds=birds).level
