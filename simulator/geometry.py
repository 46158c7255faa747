"""Nominal shapes of Science Birds objects in their local frame (science-birds.md §1.2).

Frame: world units, y up, origin at the object's position in the level file (the sprite
centre), rotation 0. Polygons are counter-clockwise outlines. The hollow shapes (SquareHole,
TriangleHole) collide as the convex pieces of :func:`convex_parts`, around their holes (the
NOV prefabs' second collider path: a 0.46-unit square hole, a small triangular one).

>>> local_outline("RectFat")
((-0.425, -0.215), (0.425, -0.215), (0.425, 0.215), (-0.425, 0.215))
>>> local_outline("Triangle")[1]
(0.41, -0.41)
>>> circle_radius("CircleSmall")
0.225
"""

from __future__ import annotations

import math

__all__ = [
    "BLOCK_SIZES", "box", "circle_outline", "circle_radius", "convex_parts", "flat_polygon",
    "local_outline", "rotate_exact", "scaled", "transform",
]

#: Nominal (width, height) of every block type, world units.
BLOCK_SIZES: dict[str, tuple[float, float]] = {
    "Circle": (0.8, 0.8),
    "CircleSmall": (0.45, 0.45),
    "RectBig": (2.06, 0.22),
    "RectFat": (0.85, 0.43),
    "RectMedium": (1.68, 0.22),
    "RectSmall": (0.85, 0.22),
    "RectTiny": (0.43, 0.22),
    "SquareHole": (0.84, 0.84),
    "SquareSmall": (0.43, 0.43),
    "SquareTiny": (0.22, 0.22),
    "Triangle": (0.82, 0.82),
    "TriangleHole": (0.84, 0.84),
}
_CIRCLES = ("Circle", "CircleSmall")


def box(width: float, height: float) -> tuple[tuple[float, float], ...]:
    """CCW corners of a width × height rectangle centred on the origin."""
    w, h = width / 2, height / 2
    return ((-w, -h), (w, -h), (w, h), (-w, h))


def circle_radius(block_type: str) -> float | None:
    """Radius of a round block type, None for polygons."""
    return BLOCK_SIZES[block_type][0] / 2 if block_type in _CIRCLES else None


def local_outline(block_type: str) -> tuple[tuple[float, float], ...]:
    """CCW outline of a polygonal block type. Triangle is a right triangle with its right angle
    at the bottom left; TriangleHole an isosceles triangle with a flattened apex (the NOV
    prefab colliders)."""
    if block_type in _CIRCLES:
        raise ValueError(f"{block_type} is a circle; use circle_radius()")
    w, h = BLOCK_SIZES[block_type]
    if block_type == "Triangle":
        return ((-w / 2, -h / 2), (w / 2, -h / 2), (-w / 2, h / 2))
    if block_type == "TriangleHole":
        return ((-0.42, -0.42), (0.42, -0.42), (0.42, -0.265), (0.04, 0.42), (-0.04, 0.42),
                (-0.42, -0.265))
    return box(w, h)


#: The hole of a SquareHole: a square of this half-width (NOV path, about ±0.23).
SQUARE_HOLE_HALF = 0.23
#: The hole of a TriangleHole: apex, bottom right, bottom left (NOV path, rounded).
TRIANGLE_HOLE = ((0.013, 0.117), (0.13, -0.19), (-0.12, -0.183))


def convex_parts(block_type: str) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The convex CCW polygons a polygonal block collides as: its outline, or for the hollow
    types the pieces around the hole (4 for SquareHole, 3 for TriangleHole).

    >>> [len(convex_parts(t)) for t in ("SquareHole", "TriangleHole", "RectFat")]
    [4, 3, 1]
    """
    if block_type == "SquareHole":
        o, i = BLOCK_SIZES["SquareHole"][0] / 2, SQUARE_HOLE_HALF
        return (((-o, -o), (o, -o), (o, -i), (-o, -i)), ((-o, i), (o, i), (o, o), (-o, o)),
                ((-o, -i), (-i, -i), (-i, i), (-o, i)), ((i, -i), (o, -i), (o, i), (i, i)))
    if block_type == "TriangleHole":
        p1, p2, p3, p4, p5, p6 = local_outline("TriangleHole")
        a, b, c = TRIANGLE_HOLE
        return ((p1, p2, b, c), (p2, p3, p4, a, b), (p4, p5, p6, p1, c, a))
    return (local_outline(block_type),)


def scaled(points: tuple[tuple[float, float], ...], sx: float,
           sy: float) -> tuple[tuple[float, float], ...]:
    """Scale ``points`` by (sx, sy) about the origin; a mirror (sx·sy < 0) reverses the order
    so that outlines stay counter-clockwise.

    >>> scaled(((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)), -1.0, 1.0)
    ((0.0, 1.0), (-1.0, 0.0), (0.0, 0.0))
    """
    out = tuple((px * sx + 0.0, py * sy + 0.0) for px, py in points)
    return out[::-1] if sx * sy < 0 else out


def flat_polygon(width: float, height: float, sides: int) -> tuple[tuple[float, float], ...]:
    """A regular ``sides``-gon (``sides`` divisible by 4) stretched to ``width`` × ``height``
    between its flat faces, with flat bottom, top and sides: the collider of pigs and round
    blocks (Unity's are polygons too, so they do not roll off a slightly tilted support).

    >>> flat_polygon(2.0, 2.0, 4)
    ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
    """
    if sides % 4:
        raise ValueError(f"sides must be divisible by 4, got {sides}")
    half = math.pi / sides
    k = 1.0 / math.cos(half)
    # Rounded so that opposite faces are exactly level (no float tilt to roll on).
    return tuple(
        (round(width / 2 * k * math.cos(half + 2 * half * i), 12) + 0.0,
         round(height / 2 * k * math.sin(half + 2 * half * i), 12) + 0.0)
        for i in range(sides)
    )


def circle_outline(radius: float, n: int = 16) -> tuple[tuple[float, float], ...]:
    """An n-gon (CCW, first vertex on +x) inscribed in a circle of ``radius`` at the origin."""
    return tuple(
        (radius * math.cos(2 * math.pi * i / n), radius * math.sin(2 * math.pi * i / n))
        for i in range(n)
    )


def rotate_exact(
    points: tuple[tuple[float, float], ...], angle_deg: float
) -> tuple[tuple[float, float], ...]:
    """Rotate ``points`` CCW by ``angle_deg`` about the origin with cos/sin rounded to 12
    decimals, so that quarter turns are exact (a 90° RectTiny stands perfectly upright).

    >>> rotate_exact(((1.0, 0.0),), 90.0)
    ((0.0, 1.0),)
    """
    a = math.radians(angle_deg)
    c, s = round(math.cos(a), 12) + 0.0, round(math.sin(a), 12) + 0.0
    return tuple((c * px - s * py + 0.0, s * px + c * py + 0.0) for px, py in points)


def transform(
    points: tuple[tuple[float, float], ...], x: float, y: float, angle_rad: float
) -> tuple[tuple[float, float], ...]:
    """Rotate ``points`` CCW by ``angle_rad`` about the origin, then move them by (x, y)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return tuple((x + c * px - s * py, y + s * px + c * py) for px, py in points)
