"""``cornershot replay DIR``: vision and the chosen shot for recorded screenshots, offline.

For every ``*.png`` in ``DIR`` (sorted by name; a ``cornershot play --out`` folder works too:
its ``shots/*-screen.png`` are used and earlier overlays skipped) it runs
``vision.pipeline.analyse`` and the strategy (with the agent's fallbacks), writes an overlay
``OUT/<stem>-overlay.png`` and prints one JSON line::

    {"file": "scene_1.png", "scene": {...}, "plan": {...} | null, "error": null | "...",
     "vision_s": 0.05, "decision_s": 0.4, "overlay": "OUT/scene_1-overlay.png"}

A file that cannot be read, or a screenshot with no sling, gives a line with ``error`` set and
no plan; the replay goes on. Coordinates are screen pixels (y down).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import IO, Any

import numpy as np

log = logging.getLogger(__name__)


def screenshot_files(folder: Path) -> list[Path]:
    """The PNG screenshots to replay in ``folder``: its ``shots/*-screen.png`` when it is a
    play records folder, else every ``*.png`` except overlays; sorted by name."""
    shots = folder / "shots"
    if shots.is_dir() and any(shots.glob("*-screen.png")):
        return sorted(shots.glob("*-screen.png"))
    return sorted(p for p in folder.glob("*.png") if not p.name.endswith("-overlay.png"))


def _read_rgb(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.uint8)


def replay_one(path: Path, out: Path | None, decide: Any, see: Any, budget_s: float
               ) -> dict[str, Any]:
    """The JSON line for one screenshot (and its overlay when ``out`` is set)."""
    from agent.overlay_draw import draw_overlay
    from agent.records import _jsonable, summarise_scene
    from strategy.decider import NoSling

    line: dict[str, Any] = {"file": path.name, "scene": None, "plan": None, "error": None,
                            "vision_s": None, "decision_s": None, "overlay": None}
    try:
        image = _read_rgb(path)
    except Exception as exc:  # a corrupt or non-image file: report it, go on
        line["error"] = f"cannot read {path.name}: {exc}"
        return line
    t = time.monotonic()
    try:
        scene = see(image)
    except Exception as exc:
        line["error"] = f"vision failed: {type(exc).__name__}: {exc}"
        return line
    line["vision_s"] = round(time.monotonic() - t, 4)
    line["scene"] = summarise_scene(scene)
    plan = None
    t = time.monotonic()
    try:
        plan = decide(scene, budget_s)
    except NoSling as exc:
        line["error"] = f"no sling: {exc}"
    except Exception as exc:
        line["error"] = f"decide failed: {type(exc).__name__}: {exc}"
    line["decision_s"] = round(time.monotonic() - t, 4)
    if plan is not None:
        line["plan"] = _jsonable(plan.to_json()) if hasattr(plan, "to_json") else None
    if out is not None:
        method = getattr(plan, "method", "no shot")
        label = f"{path.name}: {method}" + (f" ({line['error']})" if line["error"] else "")
        try:
            from PIL import Image

            target = out / f"{path.stem}-overlay.png"
            Image.fromarray(draw_overlay(image, scene, plan, label)).save(target, compress_level=1)
            line["overlay"] = target.as_posix()
        except Exception as exc:
            log.warning("overlay for %s failed: %s", path.name, exc)
    return line


def replay_folder(
    folder: str | Path,
    *,
    out: str | Path | None = None,
    strategy: str = "full",
    budget_s: float = 2.0,
    stream: IO[str],
    see: Any = None,
    decide: Any = None,
) -> int:
    """Replay every screenshot in ``folder``; one JSON line each on ``stream``; exit code.

    ``out`` defaults to ``out/replay/<folder name>``. Returns 0 when at least one screenshot
    was replayed, 1 when the folder is missing or holds none.
    """
    from strategy.decider import Decider

    src = Path(folder)
    if not src.is_dir():
        log.error("replay: %s is not a folder", src)
        print(f"cornershot replay: {src} is not a folder", file=stream)
        return 1
    files = screenshot_files(src)
    if not files:
        print(f"cornershot replay: no PNG screenshots in {src}", file=stream)
        return 1
    dest = Path(out) if out is not None else Path("out") / "replay" / src.resolve().name
    dest.mkdir(parents=True, exist_ok=True)
    if see is None:
        from vision.pipeline import analyse as see
    decide = decide or Decider(strategy)
    for path in files:
        line = replay_one(path, dest, decide, see, budget_s)
        stream.write(json.dumps(line, separators=(",", ":")) + "\n")
        stream.flush()
    return 0
