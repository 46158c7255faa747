"""The trail block of ``cornershot bench vision``: :mod:`vision.trail` on simulated shots and
on the real screenshots, and the launch model the agent picks from it.

- **simulated**: every bundled level, both launch models, launch angles 20°, 45° and 70°, at
  840×480 and 640×480: the screenshot after the shot (when the level goes on: a won or lost
  level shows its end screen) through :func:`vision.pipeline.analyse`, against the dots the
  simulator drew (``SceneView.trajectory``). The truth is the free
  flight: the drawn dots, in the picture, up to the first that leaves the launch's parabola
  by more than 0.5 px (an impact). Recall: a true dot with a found point within 2 px;
  precision: a found point within 2 px of any drawn dot (the trail may go on after an
  impact); error: the distance of each found point to its nearest drawn dot. Each level's
  screenshot before any shot counts a false trail if a trail is found there.
- **real**: the screenshots of ``truth.json``. Each level's first screenshot (``o1-``/``v-``/
  ``planner-`` files numbered 1, and the Science Birds one) shows no shot yet; every other
  one shows the last shot's dots (checked by eye, all 90). Found: a trail of at least
  :data:`vision.trail.MIN_DOTS` dots.
- **time**: :func:`vision.trail.find_trail` alone with the pipeline's arguments, per
  screenshot (best of 3), against the whole pipeline on the same screenshots in the same run.
- **model pick**: the agent (naive strategy) against the simulator in process in the
  ``aibirds`` dialect (no ground truth, as the 2014 server) flying birds with each model:
  the model of each shot, why the agent chose it, and the flights it checked (the trail
  vision saw; RMS px before and after calibrating).
"""

from __future__ import annotations

import json
import re
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from agent.config import PlayConfig
from agent.session import bundled_levels, play_round
from protocol.local import LocalClient
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths, load_levels
from vision.hud import find_hud
from vision.image_io import read_rgb
from vision.layout import scene_mask
from vision.pipeline import analyse
from vision.trail import MIN_DOTS, find_trail

ANGLES = (20.0, 45.0, 70.0)
SIZES = ((840, 480), (640, 480))
MODELS = ("sciencebirds", "aibirds2014")
MATCH_PX = 2.0
#: A level's first screenshot: no shot has been made yet.
FIRST_OF_LEVEL = re.compile(r"^(o1|v|planner)-.*-1\.png$|^i-sb-")


def shows_trail(name: str) -> bool:
    """Whether the real screenshot ``name`` shows a shot's dots (see the module docstring).

    >>> shows_trail("o1-scene14-4.png"), shows_trail("o1-scene14-1.png")
    (True, False)
    """
    return FIRST_OF_LEVEL.match(name) is None


def _timed(fn: Any, repeat: int = 3) -> tuple[Any, float]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best * 1e3


def _trail_ms(image: np.ndarray, scene: Any) -> float:
    """find_trail alone, with the arguments the pipeline gives it."""
    if scene.sling is None:
        return 0.0
    mask = scene_mask(image.shape[0], image.shape[1], find_hud(image))
    return _timed(lambda: find_trail(image, scene.sling.box, mask, scene.ground_y))[1]


def _free_truth(backend: Any, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(all drawn dots, the visible free-flight ones), (N, 2) screen px."""
    view = backend.view()
    if view.trajectory is None or backend.last_launch is None:
        return np.empty((0, 2)), np.empty((0, 2))
    world = np.asarray(view.trajectory, dtype=np.float64)
    dots = view.camera.to_screen(world)
    launch = backend.last_launch
    t = (world[:, 0] - launch.origin[0]) / launch.velocity[0]
    y = launch.origin[1] + launch.velocity[1] * t - 0.5 * launch.gravity * t * t
    off = np.flatnonzero(np.abs(world[:, 1] - y) * view.camera.ppu > 0.5)
    free = dots[: int(off[0]) if off.size else len(dots)]
    h, w = image.shape[:2]
    inside = (free[:, 0] >= 0) & (free[:, 0] < w) & (free[:, 1] >= 0) & (free[:, 1] < h)
    return dots, free[inside]


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For each point of a, the distance to the nearest point of b (inf if b is empty)."""
    if not len(b):
        return np.full(len(a), np.inf)
    return np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1)).min(axis=1)


def _shots() -> Iterator[tuple[str, Any, np.ndarray, np.ndarray, np.ndarray]]:
    """(label, scene, image, all dots, free dots) per simulated shot, and (label, scene,
    image, empty, empty) for each level's screenshot before its first shot."""
    for path in bundled_level_paths():
        for width, height in SIZES:
            fresh = SimulatorBackend([path], width=width, height=height).screenshot()
            yield f"{path.stem} {width}x{height} before", analyse(fresh), fresh, \
                np.empty((0, 2)), np.empty((0, 2))
            for model in MODELS:
                for angle in ANGLES:
                    b = SimulatorBackend([path], width=width, height=height, launch_model=model)
                    if b.play_angle(angle)["state"] != "PLAYING":
                        continue   # the level ended: the game shows its end screen, no trail
                    image = b.screenshot()
                    dots, free = _free_truth(b, image)
                    yield (f"{path.stem} {width}x{height} {model} {angle:g}°", analyse(image),
                           image, dots, free)


def simulated() -> dict[str, Any]:
    """The simulated block (module docstring)."""
    recalls, errors, trail_ms, pipe_ms = [], [], [], []
    true_n = hit_n = found_n = good_n = false_trails = fresh = 0
    low: list[str] = []
    for label, scene, image, dots, free in _shots():
        trail = np.asarray(scene.trail, dtype=np.float64).reshape(-1, 2)
        trail_ms.append(_trail_ms(image, scene))
        pipe_ms.append(_timed(lambda im=image: analyse(im), repeat=1)[1])
        if label.endswith("before"):
            fresh += 1
            false_trails += bool(len(trail))
            continue
        hit = _nearest(free, trail) <= MATCH_PX
        near = _nearest(trail, dots)
        true_n, hit_n = true_n + len(free), hit_n + int(hit.sum())
        found_n, good_n = found_n + len(trail), good_n + int((near <= MATCH_PX).sum())
        errors.extend(near[near <= MATCH_PX].tolist())
        if len(free):
            recalls.append(float(hit.mean()))
            if hit.mean() < 0.9:
                low.append(f"{label}: {hit.sum()}/{len(free)}")
    r, e = np.asarray(recalls), np.asarray(errors)
    return {"shots": len(recalls), "free_flight_dots": true_n,
            "recall": round(hit_n / max(true_n, 1), 3),
            "shots_recall_ge_0.9": round(float((r >= 0.9).mean()), 3),
            "min_shot_recall": round(float(r.min()), 3),
            "precision": round(good_n / max(found_n, 1), 3),
            "error_px_median": round(float(np.median(e)), 2),
            "error_px_p95": round(float(np.percentile(e, 95)), 2),
            "screenshots_before_a_shot": fresh, "false_trails": false_trails,
            **_times(trail_ms, pipe_ms), "below_0.9": low}


def _times(trail_ms: list[float], pipe_ms: list[float]) -> dict[str, float]:
    t, p = np.asarray(trail_ms), np.asarray(pipe_ms)
    return {"trail_ms_mean": round(float(t.mean()), 2),
            "trail_ms_p95": round(float(np.percentile(t, 95)), 2),
            "trail_ms_max": round(float(t.max()), 2),
            "pipeline_ms_mean": round(float(p.mean()), 1),
            "trail_share_of_pipeline": round(float(t.mean() / p.mean()), 3)}


def real(folder: Path) -> dict[str, Any]:
    """The real block (module docstring)."""
    records = json.loads((folder / "truth.json").read_text())["images"]
    shown = found = before = false = 0
    lengths, trail_ms, pipe_ms = [], [], []
    missed: list[str] = []
    for rec in records:
        image, error = read_rgb(folder / rec["file"])
        if image is None:
            continue
        scene, ms = _timed(lambda im=image: analyse(im), repeat=1)
        pipe_ms.append(ms)
        trail_ms.append(_trail_ms(image, scene))
        has = len(scene.trail) >= MIN_DOTS
        if shows_trail(rec["file"]):
            shown, found = shown + 1, found + has
            lengths.append(len(scene.trail))
            if not has:
                missed.append(rec["file"])
        else:
            before, false = before + 1, false + has
    return {"screenshots_with_dots": shown, "trails_found": found,
            "trail_dots_median": int(np.median(lengths)) if lengths else 0,
            "screenshots_before_a_shot": before, "false_trails": false,
            **_times(trail_ms, pipe_ms), "missed": missed}


def model_pick() -> dict[str, Any]:
    """The model-pick block (module docstring)."""
    levels = load_levels(bundled_levels("btc_0[12]*.xml"))
    out: dict[str, Any] = {}
    def game(model: str) -> Callable[[], SimulatorBackend]:
        return lambda: SimulatorBackend(levels, launch_model=model)

    for model in MODELS:
        with tempfile.TemporaryDirectory() as tmp:
            client = LocalClient(game(model), dialect="aibirds")
            result = play_round(client, strategy="naive",
                                config=PlayConfig(max_attempts=1, strict=True), out=Path(tmp),
                                save_images=False)
            summary = json.loads((Path(tmp) / "summary.json").read_text())["launch_model"]
        flights = summary["flights"]
        out[model] = {"models_per_shot": [r.launch_model for r in result.records],
                      "why": summary["why"],
                      "first_flight_error_px": flights[0]["error_px"] if flights else None,
                      "calibrated_error_px_max": max(
                          (f["calibrated_error_px"] for f in flights), default=None),
                      "later_flights_error_px_max": max(
                          (f["error_px"] for f in flights[1:]), default=None),
                      "flights": len(flights)}
    return out


def trail_report(folder: Path, simulator: bool = True) -> dict[str, Any]:
    """The whole trail block: real screenshots (if ``folder`` has them), and with
    ``simulator`` the simulated shots and the model pick."""
    report: dict[str, Any] = {}
    if (folder / "truth.json").is_file():
        report["real"] = real(folder)
    if simulator:
        report["simulated"] = simulated()
        report["model_pick"] = model_pick()
    return report


def print_report(report: dict[str, Any]) -> None:
    """The trail block as text."""
    print("\ntrail (vision.trail)")
    for part in ("simulated", "real"):
        if part in report:
            shown = {k: v for k, v in report[part].items() if k not in ("below_0.9", "missed")}
            print(f"  {part}: " + ", ".join(f"{k} {v}" for k, v in shown.items()))
            for line in report[part].get("below_0.9", []) + report[part].get("missed", []):
                print(f"    {line}")
    for model, r in report.get("model_pick", {}).items():
        print(f"  model pick, simulator flying {model} (aibirds dialect): "
              f"{' '.join(r['models_per_shot'])}; {r['why']}; first flight "
              f"{r['first_flight_error_px']} px, calibrated ≤ {r['calibrated_error_px_max']} "
              f"px, later flights ≤ {r['later_flights_error_px_max']} px "
              f"({r['flights']} flights)")
