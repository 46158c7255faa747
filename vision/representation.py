"""The planner's zone representation: a per-pixel (type, n_x, n_y) image, BTC encoding.

Shape (H, W, 3) uint8, image coordinates (y down), as in ``../shared/btc/README.md``:
channel 0 is the type id (0 background, 1 ground, 2 hill, 3 sling, 4–8 birds red, yellow,
blue, black, white, 9 pig, 10 ice, 11 wood, 12 stone, 18 TNT); at edge pixels channels 1–2
hold the outward unit normal scaled by 127, stored as (n_x + 127, n_y + 127); (0, 0) means
"no edge". The ground is solid below ``ground_y`` and its surface faces up.

>>> types = np.zeros((20, 20), np.uint8); types[5:, 3:15] = 11
>>> rep = encode(types)
>>> rep[5, 9].tolist()   # top edge of the block: normal (0, -1)
[11, 127, 0]
>>> rep[12, 3].tolist()  # left edge: normal (-1, 0)
[11, 0, 127]
>>> rep[12, 14].tolist() # right edge: normal (+1, 0)
[11, 254, 127]
>>> rep[0, 0].tolist()
[0, 0, 0]
"""

from __future__ import annotations

import cv2
import numpy as np

from game.cells import FLIGHT_FREE, MATERIAL_CELLS, Cell


def paint(shape: tuple[int, int], *, ground_y: int | None = None,
          hills: np.ndarray | None = None, blocks: dict[str, np.ndarray] | None = None,
          tnt: np.ndarray | None = None, sling: np.ndarray | None = None,
          pigs: np.ndarray | None = None, birds: np.ndarray | None = None) -> np.ndarray:
    """(H, W) uint8 type ids from per-concept (H, W) bool masks (``birds`` is a type image).

    Later layers win: ground, hills, blocks, TNT, sling, pigs, birds. The thin dark outlines
    between touching objects are given the type of a neighbour so that no false edges appear
    inside a structure.
    """
    types = np.zeros(shape, np.uint8)
    if ground_y is not None:
        types[max(0, ground_y):] = Cell.GROUND
    if hills is not None:
        types[hills] = Cell.HILL
    for material, mask in (blocks or {}).items():
        types[mask] = MATERIAL_CELLS[material]
    for layer, type_id in ((tnt, Cell.TNT), (sling, Cell.SLING), (pigs, Cell.PIG)):
        if layer is not None:
            types[layer] = type_id
    if birds is not None:
        types = np.where(birds > 0, birds, types).astype(np.uint8)
    solid = (types > 0).astype(np.uint8)
    closed = cv2.morphologyEx(solid, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    gap = (closed > 0) & (solid == 0)
    if gap.any():
        grown = cv2.dilate(types, np.ones((3, 3), np.uint8))
        types[gap] = grown[gap]
    return types


def encode(types: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 BTC image from (H, W) uint8 type ids: outward normals at edge pixels.

    An edge pixel is an obstacle pixel (any type but background, the sling and the birds, which
    a flying bird passes) with a 4-neighbour that is not one. Its normal is the negated
    gradient (5×5 Sobel) of the obstacle mask, pointing out of the object, normalised; the
    image border does not make edges.
    """
    if types.ndim != 2:
        raise ValueError(f"encode: expected an (H, W) type image, got shape {types.shape}")
    h, w = types.shape
    out = np.zeros((h, w, 3), np.uint8)
    out[..., 0] = types
    # surfaces are those of obstacles: the sling and the birds are flown through (planner.zones)
    solid_of = np.ones(256, np.uint8)
    solid_of[list(FLIGHT_FREE)] = 0
    solid_u8 = cv2.LUT(np.ascontiguousarray(types), solid_of)
    # an edge pixel has a 4-neighbour that is not solid (the border repeats: no edge there)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    inner = cv2.erode(solid_u8, cross, borderType=cv2.BORDER_REPLICATE)
    edge = (solid_u8 > inner)
    # only the rows around edges need a gradient (not the sky, not the ground's depth)
    rows = np.flatnonzero(edge.any(axis=1))
    if rows.size == 0:
        return out
    r0, r1 = max(0, int(rows[0]) - 3), min(h, int(rows[-1]) + 4)
    band = solid_u8[r0:r1]
    # a 5x5 Sobel is the derivative of a binomial blur: smooth normals along an outline
    gx = cv2.Sobel(band, cv2.CV_16S, 1, 0, ksize=5, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(band, cv2.CV_16S, 0, 1, ksize=5, borderType=cv2.BORDER_REPLICATE)
    ys, xs = np.nonzero(edge[r0:r1])
    nx = -gx[ys, xs].astype(np.float32)
    ny = -gy[ys, xs].astype(np.float32)
    ys = ys + r0
    norm = np.hypot(nx, ny)
    flat = norm < 1e-6
    norm[flat] = 1.0
    nx, ny = (nx / norm).astype(np.float32), (ny / norm).astype(np.float32)
    nx[flat], ny[flat] = 0.0, -1.0  # degenerate (a 1-px sliver): treat as facing up
    out[ys, xs, 1] = np.clip(np.rint(nx * 127) + 127, 0, 254).astype(np.uint8)
    out[ys, xs, 2] = np.clip(np.rint(ny * 127) + 127, 0, 254).astype(np.uint8)
    return out


def decode_normal(pixel: np.ndarray) -> tuple[float, float] | None:
    """The unit outward normal (n_x, n_y) of one representation pixel, or None (no edge).

    >>> decode_normal(np.array([11, 127, 0], np.uint8))
    (0.0, -1.0)
    """
    gx, gy = int(pixel[1]), int(pixel[2])
    if gx == 0 and gy == 0:
        return None
    return ((gx - 127) / 127.0, (gy - 127) / 127.0)
