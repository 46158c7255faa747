"""Science Birds ground truth (SAIL-ON GeoJSON form) of a :class:`simulator.view.SceneView`.

The JSON is a list holding one GeoJSON ``FeatureCollection`` (../shared/science-birds.md §2):

* ``Ground``: empty geometry, ``properties.yindex`` = the ground row (screen px, y down);
* ``Slingshot``: the four corners of the rendered sling box;
* one ``Object`` per visible body (``Platform`` for static platforms): a ``Polygon`` of integer
  screen pixels (y down; rectangles by their corners, circles as 16-gons), with
  ``properties.type`` (``pig``, ``wood``, ``ice``, ``stone``, ``tnt``, ``platform``, ``bird``),
  ``properties.name`` (the level's type name, e.g. ``BasicSmall``, ``RectFat``, ``BirdRed``),
  ``properties.colormap`` (8-bit RRRGGGBB colours of the sprite with their fractions) and
  ``properties.currentLife`` (the remaining life as a fraction of the full life, 0–1);
* ``Trajectory``: the last flight's points as a ``MultiPoint`` (id ``"2147483647"``).

Labels (``labels=``): ``"plain"`` as above, the game's default; ``"dev"`` as Science Birds
writes them with ``--dev`` (what Phy-Q's agents read, ``SymbolicStateDevReader``): the sprite's
name — ``pig_basic_small_1``, ``bird_red_1``, ``wood_rect_fat_1``, ``ice_circle_small_2``,
``stone_square_hole_1`` — and ``TNT``, ``Platform``, ``Slingshot``, ``Ground``,
``Trajectory``. The trailing number is the damage stage of the sprite (1 intact, up to 3 for
pigs and 4 for blocks, from ``currentLife``); readers use only the words before it, and the
game's own numbering of its sprite sheets is not public. An egg (a white bird's) is
``unknown``, the readers' word for what they cannot name.

The bird on the sling and the waiting birds are ``Object`` features of type ``bird`` (the bird on
the sling has ``properties.onSling = true``). Objects wholly off screen or below the ground are
left out, as the game does. Noisy ground truth moves each block, platform, TNT and trajectory
point by one random offset per object within 2 px (Phy-Q), birds, sling and ground exact.

The text ends in five spaces (inside the length), so the organisers' clients that drop the last
five characters before parsing get exact JSON and all other clients still parse it.
"""

from __future__ import annotations

import json
import re
from typing import Literal

import numpy as np

from game.launch.aibirds2014 import reference_point
from simulator.render_sprites import COLOUR_SHARES, colour_shares
from simulator.view import SceneView, Sprite, circle_polygon, queue_px

Labels = Literal["plain", "dev"]
#: The label styles :func:`ground_truth` writes.
LABELS: tuple[str, ...] = ("plain", "dev")

#: Trailing padding for clients that do ``data.decode()[:-5]``.
PADDING = " " * 5
TRAJECTORY_ID = "2147483647"

_TYPE = {"wood": "wood", "ice": "ice", "stone": "stone", "platform": "platform", "tnt": "tnt",
         "pig": "pig", "egg": "egg"}


def colour_code(rgb: tuple[int, int, int]) -> int:
    """8-bit RRRGGGBB code of an RGB colour.

    >>> colour_code((255, 255, 255)), colour_code((111, 219, 59))
    (255, 120)
    """
    r, g, b = rgb
    return ((r >> 5) << 5) | ((g >> 5) << 2) | (b >> 6)


def _colormap(kind: str) -> list[dict]:
    """The sprite's colours as the screenshots draw them (the game look), merged by 8-bit code,
    largest share first: what a client that classifies objects by colour expects."""
    shares: dict[int, float] = {}
    for rgb, share in colour_shares(kind if kind in COLOUR_SHARES else "egg"):
        code = colour_code(rgb)
        shares[code] = shares.get(code, 0.0) + share
    return [{"color": code, "percent": round(share, 4)}
            for code, share in sorted(shares.items(), key=lambda kv: (-kv[1], kv[0]))]


def _snake(name: str) -> str:
    """``"RectFat"`` → ``"rect_fat"``, ``"BasicSmall"`` → ``"basic_small"``.

    >>> _snake("SquareHole"), _snake("CircleSmall"), _snake("")
    ('square_hole', 'circle_small', '')
    """
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower()


def _stage(life: float | None, stages: int) -> int:
    """The damage-stage sprite (1 intact … ``stages``) of a life fraction in [0, 1]."""
    if life is None:
        return 1
    return min(stages, 1 + int((1.0 - max(0.0, min(1.0, float(life)))) * stages))


def dev_label(kind: str, name: str = "", life: float | None = None) -> str:
    """A sprite's label as Science Birds' ``--dev`` mode writes it (module docstring).

    >>> dev_label("pig", "BasicSmall"), dev_label("red"), dev_label("wood", "RectFat", 0.3)
    ('pig_basic_small_1', 'bird_red_1', 'wood_rect_fat_3')
    >>> dev_label("tnt", "TNT"), dev_label("platform", "Platform"), dev_label("egg")
    ('TNT', 'Platform', 'unknown')
    """
    if kind == "tnt":
        return "TNT"
    if kind == "platform":
        return "Platform"
    if kind == "pig":
        size = _snake(name).removeprefix("pig_") or "basic_small"
        if not size.startswith("basic_"):  # the readers know basic_small/medium/big only
            size = f"basic_{size}"
        return f"pig_{size}_{_stage(life, 3)}"
    if kind in ("wood", "ice", "stone"):
        return f"{kind}_{_snake(name) or 'rect'}_{_stage(life, 4)}"
    if kind in ("red", "yellow", "blue", "black", "white"):
        return f"bird_{kind}_1"
    return "unknown"


def _feature(ident: str, label: str, coords: list, props: dict | None = None) -> dict:
    properties = {"id": ident, "label": label, "colormap": []}
    if props:
        properties.update(props)
    return {"type": "Feature",
            "geometry": {"type": "Polygon", "coordinates": [coords]},
            "properties": properties}


def _ring(points_px: np.ndarray) -> list[list[int]]:
    pts = np.round(points_px).astype(int).tolist()
    return pts + [pts[0]]


def _visible(points_px: np.ndarray, width: int, height: int, ground_row: int) -> bool:
    x0, y0 = points_px.min(axis=0)
    x1, _ = points_px.max(axis=0)
    return x1 >= 0 and x0 < width and y0 < min(height, ground_row + 1)


def sprite_outline_px(view: SceneView, sprite: Sprite) -> np.ndarray:
    """A sprite's outline in screen px (y down), (N, 2) float64."""
    if sprite.polygon is not None:
        return view.camera.to_screen(sprite.polygon)
    assert sprite.circle is not None  # a Sprite has exactly one of the two
    cx, cy, r = sprite.circle
    return view.camera.to_screen(circle_polygon(cx, cy, r))


def ground_truth(view: SceneView, noise: np.random.Generator | None = None,
                 labels: Labels = "plain") -> list[dict]:
    """The ground truth as a Python object (a list with one FeatureCollection); ``labels``
    ``"plain"`` or ``"dev"`` (module docstring)."""
    if labels not in LABELS:
        raise ValueError(f"labels must be one of {LABELS}, got {labels!r}")
    dev = labels == "dev"
    cam = view.camera
    w, h, ground = cam.width, cam.height, cam.ground_row
    features: list[dict] = [{"type": "Feature", "geometry": {},
                             "properties": {"id": "0", "label": "Ground", "yindex": ground,
                                            "colormap": []}}]
    if view.sling_box is not None:
        x, y, bw, bh = view.sling_box
        corners = np.array([[x, y], [x + bw, y], [x + bw, y + bh], [x, y + bh]], float)
        features.append(_feature("1", "Slingshot", _ring(corners),
                                 {"colormap": _colormap_sling()}))
    for s in view.sprites:
        pts = sprite_outline_px(view, s)
        if not _visible(pts, w, h, ground):
            continue
        if noise is not None and s.kind in ("wood", "ice", "stone", "platform", "tnt"):
            pts = pts + _disk(noise, 2.0)
        kind = _TYPE.get(s.kind, "bird")
        props: dict = {"type": kind, "name": s.name, "colormap": _colormap(s.kind)}
        if s.life is not None:
            props["currentLife"] = round(float(s.life), 3)
        if dev:
            label = dev_label(s.kind, s.name, s.life)
        else:
            label = "Platform" if s.kind == "platform" else "Object"
        features.append(_feature(str(s.ident), label, _ring(pts), props))
    for i, (kind, bx, by, r, on) in enumerate(queue_px(view)):
        label = dev_label(kind) if dev else "Object"
        features.append(_feature(f"bird{i}", label, _ring(circle_polygon(bx, by, r)),
                                 {"type": "bird", "name": f"Bird{kind.capitalize()}",
                                  "onSling": on, "colormap": _colormap(kind)}))
    if view.trajectory is not None and len(view.trajectory):
        pts = cam.to_screen(view.trajectory)
        if noise is not None:
            pts = pts + _disk(noise, 2.0, len(pts))
        inside = (pts[:, 0] >= 0) & (pts[:, 0] < w) & (pts[:, 1] >= 0) & (pts[:, 1] < h)
        coords = np.round(pts[inside]).astype(int).tolist()
        features.append({"type": "Feature",
                         "geometry": {"type": "MultiPoint", "coordinates": coords},
                         "properties": {"id": TRAJECTORY_ID, "label": "Trajectory",
                                        "colormap": []}})
    return [{"type": "FeatureCollection", "features": features}]


def _colormap_sling() -> list[dict]:
    return _colormap("sling")


def _disk(rng: np.random.Generator, radius: float, n: int = 1) -> np.ndarray:
    """``n`` uniform offsets in a disk of ``radius`` px, (n, 2) float64."""
    r = radius * np.sqrt(rng.random(n))
    a = rng.random(n) * 2 * np.pi
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def ground_truth_json(view: SceneView, noise: np.random.Generator | None = None,
                      labels: Labels = "plain") -> str:
    """The ground truth as JSON text, padded with five trailing spaces (module docstring)."""
    return json.dumps(ground_truth(view, noise, labels), separators=(",", ":")) + PADDING


def screenshot_truth(view: SceneView, image_name: str = "", level: str = "") -> dict:
    """The exact truth of one rendered screenshot, in the form of
    ``../shared/screenshots/truth.json`` records (screen px, y down; pixel i covers [i, i+1),
    so a mask centroid in pixel indices is the centre here minus 0.5).

    ``sling_box`` {x, y, w, h}; ``reference_point``; ``pigs`` [{x, y, r}]; ``pig_count``;
    ``tnt_count``; ``birds`` count per type (``RedBird`` …, the bird on the sling included);
    ``bird_on_sling`` its type or None; ``blocks`` count per material; ``ground_y``.
    """
    cam = view.camera
    pigs = []
    for s in view.sprites:
        if s.kind != "pig":
            continue
        pts = sprite_outline_px(view, s)
        if not _visible(pts, cam.width, cam.height, cam.ground_row):
            continue
        if s.circle is not None:
            c = cam.to_screen([s.circle[:2]])[0]
            r = s.circle[2] * cam.ppu
        else:
            c, r = pts.mean(axis=0), float(np.ptp(pts[:, 0]) / 2)
        pigs.append({"x": round(float(c[0]), 2), "y": round(float(c[1]), 2), "r": round(r, 2)})
    birds: dict[str, int] = {}
    on_sling = None
    for kind, _, _, _, on in queue_px(view):
        name = f"{kind.capitalize()}Bird"
        birds[name] = birds.get(name, 0) + 1
        if on:
            on_sling = name
    blocks: dict[str, int] = {}
    for s in view.sprites:
        if s.kind in ("wood", "ice", "stone"):
            blocks[s.kind] = blocks.get(s.kind, 0) + 1
    box = view.sling_box
    return {
        "file": image_name,
        "level": level,
        "width": cam.width,
        "height": cam.height,
        "truth": {
            "sling_box": None if box is None else dict(zip("xywh", box)),
            "reference_point": None if box is None else list(reference_point(box)),
            "pig_count": len(pigs),
            "pigs": pigs,
            "pigs_xy": [[p["x"], p["y"]] for p in pigs],
            "tnt_count": sum(1 for s in view.sprites if s.kind == "tnt"),
            "birds": birds,
            "bird_on_sling": on_sling,
            "blocks": blocks,
            "ground_y": cam.ground_row,
        },
    }
