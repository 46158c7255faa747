"""How close a rebuilt level is to the world it was seen in: bodies matched within a few px.

Frame: screen px, y down, through the *original* level's camera (so a wrongly inferred camera
counts against the rebuild). A body is one of the original's visible blocks, pigs and TNT
boxes (a body entirely below the ground or off the screen cannot be seen and is not counted);
the rebuilt level's bodies are taken where it places them. Bodies pair one-to-one, nearest
first, within ``tol_px`` between centres (a block's level position, the centre of its outline)
and of the same kind — a block also of the same material. Terrain is compared as areas: the
IoU of the static pixels (platforms) drawn through the same camera.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from game.camera import Camera
from simulator.levels import Level
from simulator.params import PhysicsParams
from simulator.world import World, WorldObject

__all__ = ["LevelMatch", "compare", "visible_bodies", "world_bodies", "level_bodies"]

#: A body for the comparison: (kind, material or "", type, x, y) world units; kind "block",
#: "pig" or "tnt".
BodyRow = tuple[str, str, str, float, float]


@dataclass(frozen=True)
class LevelMatch:
    """The comparison of one rebuilt level with the original: ``seen`` original bodies,
    ``rebuilt`` bodies of the rebuild, ``matched`` pairs within the tolerance (of them
    ``same_type`` with the same block/pig type), per kind in ``by_kind`` {kind: (seen,
    matched)}; ``terrain_iou`` the static area's IoU (1.0 when neither has terrain);
    ``errors_px`` the matched pairs' centre distances."""

    seen: int
    rebuilt: int
    matched: int
    same_type: int
    by_kind: dict[str, tuple[int, int]]
    terrain_iou: float
    errors_px: tuple[float, ...]

    @property
    def recall(self) -> float:
        """Share of the seen bodies the rebuild has within the tolerance (1.0 if none)."""
        return self.matched / self.seen if self.seen else 1.0

    @property
    def precision(self) -> float:
        """Share of the rebuilt bodies that match a seen one (1.0 if none)."""
        return self.matched / self.rebuilt if self.rebuilt else 1.0


def world_bodies(objects: Sequence[WorldObject]) -> list[BodyRow]:
    """The blocks, pigs and TNT of a world snapshot as comparison rows."""
    return [(o.kind, o.material or "", o.type, o.center[0], o.center[1]) for o in objects
            if o.kind in ("block", "pig", "tnt")]


def level_bodies(level: Level) -> list[BodyRow]:
    """The blocks, pigs and TNT of a level as comparison rows."""
    rows: list[BodyRow] = [("block", b.material, b.type, b.x, b.y) for b in level.blocks]
    rows += [("pig", "", p.type, p.x, p.y) for p in level.pigs]
    rows += [("tnt", "", "TNT", t.x, t.y) for t in level.tnt]
    return rows


def visible_bodies(objects: Sequence[WorldObject], camera: Camera) -> list[WorldObject]:
    """The objects of which some part is on the screen above the ground row."""
    out = []
    for o in objects:
        pts = camera.to_screen(np.asarray(o.vertices, np.float64))
        x0, y0 = pts.min(axis=0)
        x1, _ = pts.max(axis=0)
        if x1 >= 0 and x0 < camera.width and y0 < min(camera.height, camera.ground_row):
            out.append(o)
    return out


def _static_mask(objects: Sequence[tuple[tuple[float, float], ...]], camera: Camera,
                 ) -> np.ndarray:
    """The static pixels above the ground, what they enclose (with the ground) filled: a shell
    of slabs and the solid hill it stands for count alike."""
    mask = np.zeros((camera.height, camera.width), np.uint8)
    for verts in objects:
        pts = camera.to_screen(np.asarray(verts, np.float64))
        cv2.fillConvexPoly(mask, np.round((pts - 0.5) * 16).astype(np.int32), 1, cv2.LINE_8, 4)
    ground = max(0, camera.ground_row)
    mask[ground:] = 1  # a shell standing on the ground is closed by it
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(mask, contours, -1, 1, thickness=cv2.FILLED)
    mask[ground:] = 0
    return mask.astype(bool)


def _platform_outlines(level: Level, params: PhysicsParams) -> list[tuple]:
    world = World(level, params)
    return [o.vertices for o in world.objects() if o.kind == "platform"]


def compare(original: Sequence[WorldObject], rebuilt: Level, camera: Camera,
            tol_px: float = 3.0, params: PhysicsParams | None = None) -> LevelMatch:
    """Match the rebuilt level's bodies with the original world's visible ones (module
    docstring); ``camera`` is the original's."""
    seen_objs = visible_bodies(original, camera)
    seen = world_bodies(seen_objs)
    mine = level_bodies(rebuilt)
    pairs: list[tuple[float, int, int]] = []
    if seen and mine:
        a = camera.to_screen([(r[3], r[4]) for r in seen])
        b = camera.to_screen([(r[3], r[4]) for r in mine])
        d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
        for i, j in zip(*np.nonzero(d <= tol_px)):
            if seen[i][0] == mine[j][0] and seen[i][1] == mine[j][1]:
                pairs.append((float(d[i, j]), int(i), int(j)))
    pairs.sort()
    used_a: set[int] = set()
    used_b: set[int] = set()
    errors: list[float] = []
    same = 0
    kinds: dict[str, list[int]] = {}
    for r in seen:
        kinds.setdefault(r[0], [0, 0])[0] += 1
    for dist, i, j in pairs:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        errors.append(dist)
        kinds[seen[i][0]][1] += 1
        same += seen[i][2] == mine[j][2]
    p = params or PhysicsParams()
    original_static = [o.vertices for o in original if o.kind == "platform"]
    m0 = _static_mask(original_static, camera)
    m1 = _static_mask(_platform_outlines(rebuilt, p), camera)
    union = int((m0 | m1).sum())
    iou = float((m0 & m1).sum()) / union if union else 1.0
    return LevelMatch(len(seen), len(mine), len(errors), same,
                      {k: (v[0], v[1]) for k, v in kinds.items()}, iou, tuple(errors))

