"""Connected components of a mask, labelled only inside the rectangle that holds its pixels.

Labelling costs time in proportion to the array, and most masks (pigs, one material) occupy
a small part of the screenshot; cropping to the rows and columns that hold any pixel first
makes the pipeline fast without changing any result. Coordinates in :class:`Components` are
full-image pixels (y down).

>>> m = np.zeros((100, 50), np.uint8); m[40:44, 10:20] = 1
>>> c = components(m)
>>> c.n, c.stats[1].tolist(), c.crop(1).shape, int(c.union(np.array([False, True])).sum())
(2, [10, 40, 10, 4, 40], (4, 10), 40)
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Components:
    """Labels of a mask's components: ``n`` counts the background label 0; ``stats`` (n, 5)
    int rows (x, y, w, h, area) and ``centroids`` (n, 2) float in full-image px;
    ``labels`` covers rows ``y0 …`` and columns ``x0 …`` of the (H, W) image."""

    n: int
    labels: np.ndarray
    stats: np.ndarray
    centroids: np.ndarray
    y0: int
    shape: tuple[int, int]
    x0: int = 0

    def _window(self) -> tuple[slice, slice]:
        h, w = self.labels.shape
        return slice(self.y0, self.y0 + h), slice(self.x0, self.x0 + w)

    def crop(self, i: int) -> np.ndarray:
        """(h, w) bool mask of component i inside its bbox."""
        x, y, w, h = (int(v) for v in self.stats[i][:4])
        return self.labels[y - self.y0: y - self.y0 + h, x - self.x0: x - self.x0 + w] == i

    def union(self, keep: np.ndarray) -> np.ndarray:
        """(H, W) bool: pixels of the components i with keep[i] True (keep: (n,) bool)."""
        out = np.zeros(self.shape, bool)
        if self.labels.size:
            out[self._window()] = keep[self.labels]
        return out

    def count_in(self, mask: np.ndarray) -> np.ndarray:
        """(n,) int: how many pixels of each component are set in the (H, W) bool mask."""
        return np.bincount(self.labels[mask[self._window()]], minlength=self.n)


def components(mask: np.ndarray, connectivity: int = 8) -> Components:
    """Label the components of an (H, W) uint8/bool mask."""
    mask = mask.astype(np.uint8, copy=False)
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return Components(1, np.zeros((0, 0), np.int32), np.zeros((1, 5), np.int32),
                          np.zeros((1, 2)), 0, mask.shape)
    y0, y1 = int(rows[0]), int(rows[-1]) + 1
    cols = np.flatnonzero(mask[y0:y1].any(axis=0))
    x0, x1 = int(cols[0]), int(cols[-1]) + 1
    n, labels, stats, cents = cv2.connectedComponentsWithStats(
        np.ascontiguousarray(mask[y0:y1, x0:x1]), connectivity=connectivity)
    stats = stats.copy()
    stats[:, 0] += x0
    stats[:, 1] += y0
    cents = cents.copy()
    cents[:, 0] += x0
    cents[:, 1] += y0
    return Components(int(n), labels, stats, cents, y0, mask.shape, x0)
