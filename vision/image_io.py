"""Reading and writing RGB PNGs (OpenCV stores BGR; everything in vision is RGB)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np


def read_rgb(path: str | Path) -> tuple[np.ndarray | None, str | None]:
    """(image (H, W, 3) uint8 RGB, None) or (None, why it could not be read)."""
    path = Path(path)
    if not path.is_file():
        return None, f"no such file: {path}"
    data = np.fromfile(str(path), np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if image is None:
        return None, f"not a readable image: {path}"
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB), None


def write_rgb(path: str | Path, image: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 RGB array as PNG (stored losslessly, channel order kept)."""
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")
