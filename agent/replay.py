"""``cornershot replay DIR``: vision and the chosen shot for recorded screenshots, offline.

For every ``*.png`` in ``DIR`` (sorted by name; a ``cornershot play --out`` folder works too:
its ``shots/*-screen.png`` are used and earlier overlays skipped) it runs vision and the
strategy's quick decision (:meth:`strategy.policy.RuleThinker.quick`, the shot the agent takes
on a scene it sees for the first time; the naive fallback when that fails), writes an overlay
``OUT/<stem>-overlay.png`` and prints one line (``--json``: one JSON object)::

    {"file": "scene_1.png", "scene": {...}, "plan": {...} | null, "error": null | "...",
     "vision_s": 0.05, "decision_s": 0.4, "overlay": "OUT/scene_1-overlay.png"}

A file that cannot be read, a screenshot vision fails on or with no sling gives a line with
``error`` set and no plan; the replay goes on. Coordinates are screen pixels (y down).
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path
from typing import IO, Any

import numpy as np
from PIL import Image

from agent.observe import See
from agent.overlay_draw import draw_overlay
from agent.records import jsonable, summarise_scene
from game.cli_support import track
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


def text_line(line: dict[str, Any]) -> str:
    """The human line of one screenshot's replay (``replay`` without ``--json``).

    >>> text_line({"file": "a.png", "error": "no sling: black", "plan": None,
    ...            "decision_s": None})
    'a.png: no shot (no sling: black)'
    """
    plan = line.get("plan")
    if plan is None:
        return f"{line['file']}: no shot ({line['error']})"
    target = plan.get("target")
    at = f" at ({target[0]:.0f}, {target[1]:.0f})" if target else ""
    tap = f", tap {plan['tap_ms']} ms" if plan.get("tap_ms") else ""
    note = f" ({line['error']})" if line.get("error") else ""
    return (f"{line['file']}: {plan['method']}{at}, launch {plan['launch_angle_deg']:.1f} deg"
            f"{tap}; vision {line['vision_s']:.2f} s, decision {line['decision_s']:.2f} s{note}")


def replay_folder(
    folder: str | Path,
    *,
    out: str | Path | None = None,
    strategy: str = "full",
    budget_s: float = 2.0,
    stream: IO[str],
    see: See | None = None,
    thinker: Thinker | None = None,
    as_json: bool = True,
    seed: int = 0,
) -> int:
    """Replay every screenshot in ``folder``; one line each on ``stream`` (a JSON object, or
    with ``as_json`` False :func:`text_line`); exit code.

    ``out`` defaults to ``out/replay/<folder name>`` in the working directory. Returns 0 when
    at least one screenshot was replayed, 1 when the folder is missing or holds none (the line
    saying so on stderr). ``seed`` seeds the naive strategy's random choices;
    ``see``/``thinker`` override vision and the strategy (tests).
    """
    src = Path(folder)
    if not src.is_dir():
        print(f"cornershot replay: {src} is not a folder (expected a folder of PNG "
              f"screenshots)", file=sys.stderr)
        return 1
    files = screenshot_files(src)
    if not files:
        print(f"cornershot replay: no PNG screenshots in {src} (expected *.png, or a play "
              f"records folder)", file=sys.stderr)
        return 1
    dest = Path(out) if out is not None else Path("out") / "replay" / src.resolve().name
    dest.mkdir(parents=True, exist_ok=True)
    thinker = thinker or RuleThinker(strategy, seed=seed)
    for path in track(files, desc="replay", unit="png"):
        line = replay_one(path, dest, thinker, see or analyse, budget_s)
        stream.write((json.dumps(line, separators=(",", ":")) if as_json else text_line(line))
                     + "\n")
        stream.flush()
    return 0
