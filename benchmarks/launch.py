"""Launch models: aim at a grid of targets, fly the shots in the simulator, measure the miss.

For each pair (aiming model, simulated game): the simulator launches birds with the game's
model (``SimulatorBackend(..., launch_model=game)``) in an empty level; the agent side aims at
each target of a grid (screen px) with the aiming model from the rendered sling box alone (as
an agent sees it), every solution (low and high) is flown, and the miss is the vertical
distance (px) between the recorded flight and the target at the target's x. Same-model pairs
measure how well a model predicts its own game (whole-pixel release points, the sling box's
rounding, the 2014 planner's quirks); cross pairs show what aiming with the wrong game's model
costs. Also timed: one ``aim`` call per model (median over the grid, µs), against a same-run
baseline of one ``fly`` call.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np

from game.launch import MODEL_NAMES, get_model
from simulator.backend import SimulatorBackend
from simulator.levels import parse_level

EMPTY = """<Level width="2"><Camera x="0" y="{cy}" minWidth="20" maxWidth="{mw}">
<Birds><Bird type="BirdRed"/></Birds><Slingshot x="{sx}" y="-2.5"><GameObjects>
<Pig type="BasicSmall" x="16.5" y="-3.265" /></GameObjects></Level>"""
#: (name, width, height, camera y, maxWidth, slingshot x): the AIBirds and the Phy-Q set-ups.
SETUPS = (("840x480 AIBirds", 840, 480, 2.0, 30.0, -8.0),
          ("640x480 Phy-Q", 640, 480, -1.0, 35.0, -12.0))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--step", type=int, default=40, help="grid step, px")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _grid(width: int, ground_row: int, sling: tuple[int, int, int, int],
          step: int) -> list[tuple[int, int]]:
    """Targets from 3 steps right of the sling to the right edge, from 60 px below the top to
    20 px above the ground."""
    x0 = sling[0] + 3 * step
    return [(x, y) for x in range(x0, width - 20, step) for y in range(60, ground_row - 20, step)]


def _miss(backend: Any, release: tuple[int, int], target: tuple[int, int]) -> float:
    backend.restart_level()
    backend.play_release(release)
    trail = np.asarray(backend.trail_px())
    xs, ys = trail[:, 0], trail[:, 1]
    if len(xs) < 2 or xs.max() < target[0]:
        return float("inf")
    i = int(np.argmax(xs >= target[0]))
    if i == 0:
        return abs(float(ys[0]) - target[1])
    t = (target[0] - xs[i - 1]) / (xs[i] - xs[i - 1])
    return abs(float(ys[i - 1] + t * (ys[i] - ys[i - 1])) - target[1])


def _pair(setup: tuple, aiming: str, game: str, step: int) -> dict:
    name, width, height, cy, mw, sx = setup
    level = parse_level(EMPTY.format(cy=cy, mw=mw, sx=sx))
    backend = SimulatorBackend([level], width=width, height=height, launch_model=game)
    sling = backend.sling_box()
    model = get_model(aiming)
    misses: dict[str, list[float]] = {"low": [], "high": []}
    aim_us = []
    for target in _grid(width, backend.camera().ground_row, sling, step):
        t0 = time.perf_counter()
        aims = model.aim(sling, target)
        aim_us.append((time.perf_counter() - t0) * 1e6)
        for aim in aims:
            misses[aim.label].append(_miss(backend, aim.release, target))
    out: dict = {"setup": name, "aiming": aiming, "game": game, "aim_us": round(
        statistics.median(aim_us), 1)}
    for label, values in misses.items():
        finite = [v for v in values if np.isfinite(v)]
        out[label] = {"n": len(values), "median_px": round(statistics.median(finite), 2)
                      if finite else None,
                      "p90_px": round(float(np.percentile(finite, 90)), 2) if finite else None,
                      "max_px": round(max(finite), 2) if finite else None,
                      "within_2px": sum(v <= 2 for v in finite)}
    return out


def _fly_us(model_name: str, sling: tuple[int, int, int, int]) -> float:
    model = get_model(model_name)
    t0 = time.perf_counter()
    for _ in range(200):
        model.fly(sling, (sling[0] - 300, sling[1] + 200))
    return (time.perf_counter() - t0) / 200 * 1e6


def run(args: argparse.Namespace) -> int:
    rows = [_pair(setup, aiming, game, args.step)
            for setup in SETUPS for game in MODEL_NAMES for aiming in MODEL_NAMES]
    fly = {m: round(_fly_us(m, (183, 332, 18, 64)), 1) for m in MODEL_NAMES}
    if args.json:
        print(json.dumps({"pairs": rows, "fly_us": fly}))
        return 0
    print(f"{'set-up':<16} {'aim with':<13} {'game':<13} {'arc':<5} {'n':>4} {'median':>7} "
          f"{'p90':>7} {'max':>7} {'≤2 px':>6} {'aim µs':>7}")
    for r in rows:
        for label in ("low", "high"):
            s = r[label]
            if not s["n"]:
                continue
            print(f"{r['setup']:<16} {r['aiming']:<13} {r['game']:<13} {label:<5} {s['n']:>4} "
                  f"{s['median_px']:>7} {s['p90_px']:>7} {s['max_px']:>7} {s['within_2px']:>6} "
                  f"{r['aim_us']:>7}")
    print("one fly() call (baseline), µs: " + ", ".join(f"{k} {v}" for k, v in fly.items()))
    return 0
