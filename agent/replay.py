"""``cornershot replay DIR``: vision and the chosen shot for recorded screenshots, offline.

For every ``*.png`` in ``DIR`` (sorted by name; a ``cornershot play --out`` folder works too:
its ``shots/*-screen.png`` are used and earlier overlays skipped) it runs vision and the
strategy's quick decision (:meth:`strategy.policy.RuleThinker.quick`, the shot the agent takes
on a scene it sees for the first time; the naive fallback when that fails), writes an overlay
``OUT/<stem>-overlay.png`` and prints one JSON line::

    {"file": "scene_1.png", "scene": {...}, "plan": {...} | null, "error": null | "...",
     "vision_s": 0.05, "decision_s": 0.4, "overlay": "OUT/scene_1-overlay.png"}

A file that cannot be read, a screenshot vision fails on or with no sling gives a line with
``error`` set and no plan; the replay goes on. Coordinates are screen pixels (y down).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import IO, Any

import numpy as np
from PIL import Image

from agent.observe import See
from agent.overlay_draw import draw_overlay
from agent.records import jsonable, summarise_scene
from game.plan import ShotPlan
from game.scene import Scene
from strategy.fallbacks import fallback_plan
from strategy.policy import RuleThinker, Thinker
from vision.pipeline import analyse

log = logging.getLogger(__name__)


def screenshot_files(folder: Path) -> list[Path]:
    """The PNG screenshots to replay in ``folder``: its ``shots/*-screen.png`` when it is a
    play records folder, else every ``*.png`` except overlays; sorted by name."""
    shots = folder / "shots"
    if shots.is_dir() and any(shots.glob("*-screen.png")):
        return sorted(shots.glob("*-screen.png"))
    return sorted(p for p in folder.glob("*.png") if not p.name.endswith("-overlay.png"))


def _read_rgb(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.uint8)


def _decide(thinker: Thinker, scene: Scene, budget_s: float, line: dict[str, Any]
            ) -> ShotPlan | None:
    """The quick plan (the naive fallback, error noted, when choosing fails); None without a
    sling."""
    if scene.sling is None:
        line["error"] = f"no sling: {scene.reason}"
        return None
    try:
        return thinker.quick(scene, budget_s)
    except Exception as exc:  # one screenshot's boundary: note the error, shoot the fallback
        line["error"] = f"decide failed: {type(exc).__name__}: {exc}"
        return fallback_plan(scene, line["error"])


def replay_one(path: Path, out: Path | None, thinker: Thinker, see: See, budget_s: float
               ) -> dict[str, Any]:
    """The JSON line for one screenshot (and its overlay when ``out`` is set)."""
    line: dict[str, Any] = {"file": path.name, "scene": None, "plan": None, "error": None,
                            "vision_s": None, "decision_s": None, "overlay": None}
    try:
        image = _read_rgb(path)
    except (OSError, ValueError, Image.DecompressionBombError) as exc:  # not a usable image
        line["error"] = f"cannot read {path.name}: {exc}"
        return line
    t = time.monotonic()
    try:
        scene = see(image)
    except Exception as exc:  # one screenshot's boundary: report it, go on with the next
        line["error"] = f"vision failed: {type(exc).__name__}: {exc}"
        return line
    line["vision_s"] = round(time.monotonic() - t, 4)
    line["scene"] = summarise_scene(scene)
    t = time.monotonic()
    plan = _decide(thinker, scene, budget_s, line)
    line["decision_s"] = round(time.monotonic() - t, 4)
    if plan is not None:
        line["plan"] = jsonable(plan.to_json())
    if out is not None:
        method = "no shot" if plan is None else plan.method
        label = f"{path.name}: {method}" + (f" ({line['error']})" if line["error"] else "")
        target = out / f"{path.stem}-overlay.png"
        try:
            Image.fromarray(draw_overlay(image, scene, plan, label)).save(target,
                                                                          compress_level=1)
            line["overlay"] = target.as_posix()
        except OSError as exc:  # a full disk: the line is still printed
            log.warning("overlay for %s failed: %s", path.name, exc)
    return line


def replay_folder(
    folder: str | Path,
    *,
    out: str | Path | None = None,
    strategy: str = "full",
    budget_s: float = 2.0,
    stream: IO[str],
    see: See | None = None,
    thinker: Thinker | None = None,
) -> int:
    """Replay every screenshot in ``folder``; one JSON line each on ``stream``; exit code.

    ``out`` defaults to ``out/replay/<folder name>``. Returns 0 when at least one screenshot
    was replayed, 1 when the folder is missing or holds none. ``see``/``thinker`` override
    vision and the strategy (tests).
    """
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
    thinker = thinker or RuleThinker(strategy)
    for path in files:
        line = replay_one(path, dest, thinker, see or analyse, budget_s)
        stream.write(json.dumps(line, separators=(",", ":")) + "\n")
        stream.flush()
    return 0
