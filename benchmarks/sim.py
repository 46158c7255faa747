"""Simulator speed: simulated seconds per wall second for a shot until stable, ms per frame.

For each level (default: the bundled levels plus the shared ``sb038_given_level-00`` when
``../shared`` is there) the benchmark loads and settles the level as the backend does, makes
one safe shot with a red bird at ``--angle`` and runs the world until it rests, timing the
physics only. Baseline, same run: an empty level (sling, ground and one far pig) stepping one bird
in flight, i.e. the cost of the step loop itself. Rendering: ms per 840×480 screenshot of the
settled heaviest level, against a same-run baseline of copying one screenshot-sized array; the
ground truth (GeoJSON) cost per request is reported too.

Also measured: the cost of the anti-tunnelling substeps (the same shots with the substep count
fixed at 2, ``PhysicsParams(max_substeps=2)``: the ratio is what the adaptive substeps cost),
and the level loader on a 1 MB hostile file (a never-closed tag, trailing spaces, unclosed
comments: linear time), against reading a real level of the same run.

Targets (issue 6): ≥ 50× real time for a shot until stable; ≤ 10 ms per frame; (issue 14) the
hostile megabyte in ≤ 1 s.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from typing import Any

import numpy as np

from game.camera import sling_box
from game.cli_support import existing_path, shared_path
from game.launch.aibirds2014 import reference_point
from protocol.backend import Shot
from simulator.backend import SHOT_LIMIT_S, launch_bird, settle
from simulator.groundtruth import ground_truth_json
from simulator.launch import plan_launch, resolve_model
from simulator.levels import LevelError, bundled_level_paths, load_level, load_levels, parse_level
from simulator.params import PhysicsParams
from simulator.render import render
from simulator.view import camera_for, view_of
from simulator.world import World

EMPTY = """<Level width="2"><Camera x="0" y="2" minWidth="20" maxWidth="30">
<Birds><Bird type="BirdRed"/></Birds><Slingshot x="-8" y="-2.5"><GameObjects>
<Pig type="BasicSmall" x="14" y="-3.265" /></GameObjects></Level>"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("levels", nargs="*", type=existing_path, metavar="LEVEL",
                        help="level files or folders (default: bundled + one shared level)")
    parser.add_argument("--angle", type=float, default=30.0, help="launch angle, degrees")
    parser.add_argument("--repeat", type=int, default=3, help="shots per level (best kept)")
    parser.add_argument("--frames", type=int, default=200, help="frames to render")
    parser.add_argument("--launch-model", default=None, choices=("aibirds2014", "sciencebirds"),
                        help="how birds are launched (default: the simulator's)")
    parser.add_argument("--json", action="store_true", help="print one JSON line only")


def _default_levels() -> list:
    levels = [load_level(p) for p in bundled_level_paths()]
    extra = shared_path() / "levels" / "sb038_given_level-00.xml"
    if extra.is_file():
        levels.append(load_level(extra))
    return levels


def _shot_rate(level, angle: float, repeat: int, model=None,
               params=None) -> tuple[float, float, float]:
    """(simulated s, wall s, sim× real time) of one shot until stable, best of ``repeat``."""
    chosen = resolve_model(model)
    best = None
    for _ in range(max(1, repeat)):
        world = World(level, params)
        settle(world)
        cam = camera_for(level)
        box = sling_box(cam, level.slingshot)
        fx, fy = (int(v) for v in reference_point(box))
        rx, ry = chosen.release_point(box, angle)
        launch = plan_launch(Shot(fx, fy, rx - fx, ry - fy), box, cam, chosen, level.slingshot)
        assert launch is not None, "the model's own release point launches"
        launch_bird(world, launch)
        t0 = time.perf_counter()
        sim = world.run_until_stable(SHOT_LIMIT_S)
        wall = time.perf_counter() - t0
        if best is None or sim / wall > best[2]:
            best = (sim, wall, sim / wall)
    assert best is not None
    return best


def _loader_s() -> dict:
    """Seconds to refuse a 1 MB hostile level text, and to parse a real level (same run)."""
    n = 1_000_000 // 3
    hostile = "<Level " + " " * n + "\n" + "a" * n + '="' + "<!--" * 8 + "b" * n
    t0 = time.perf_counter()
    try:
        parse_level(hostile)
    except LevelError:
        pass
    bad = time.perf_counter() - t0
    text = bundled_level_paths()[0].read_text()
    t0 = time.perf_counter()
    for _ in range(20):
        parse_level(text)
    good = (time.perf_counter() - t0) / 20
    return {"hostile_1mb_s": round(bad, 4), "hostile_bytes": len(hostile),
            "real_level_s": round(good, 5), "real_level_bytes": len(text)}


def _baseline_rate(steps: int = 400, repeat: int = 3) -> float:
    """Simulated seconds per wall second of an empty world (one far pig) with one bird in
    flight, best of ``repeat``."""
    best = 0.0
    for _ in range(repeat):
        world = World(parse_level(EMPTY))
        world.run_until_stable()
        world.launch((2.0, 9.0), gravity=0.5)  # a slow high bird: airborne for the whole loop
        t0 = time.perf_counter()
        world.step(steps)
        best = max(best, steps * world.params.dt / (time.perf_counter() - t0))
    return best


def _frame_ms(level, frames: int) -> dict:
    world = World(level)
    settle(world)
    render(world)  # warm the background cache
    t0 = time.perf_counter()
    for _ in range(frames):
        image = render(world)
    render_ms = (time.perf_counter() - t0) / frames * 1000
    t0 = time.perf_counter()
    for _ in range(frames):
        np.copy(image)
    copy_ms = (time.perf_counter() - t0) / frames * 1000
    n_gt = max(1, frames // 4)
    t0 = time.perf_counter()
    for _ in range(n_gt):
        ground_truth_json(view_of(world))
    gt_ms = (time.perf_counter() - t0) / n_gt * 1000
    return {"level": level.name, "objects": len(world.objects()), "render_ms": render_ms,
            "copy_ms": copy_ms, "ground_truth_ms": gt_ms}


def run(args: argparse.Namespace) -> int:
    levels = load_levels(args.levels) if args.levels else _default_levels()
    levels = [replace(lv, birds=("BirdRed",) * len(lv.birds)) for lv in levels]
    base = _baseline_rate(repeat=max(1, args.repeat))
    fixed = PhysicsParams(max_substeps=PhysicsParams().substeps)
    rows: list[dict[str, Any]] = []
    for lv in levels:
        sim, wall, rate = _shot_rate(lv, args.angle, args.repeat, args.launch_model)
        _, wall_fixed, _ = _shot_rate(lv, args.angle, args.repeat, args.launch_model, fixed)
        rows.append({"level": lv.name, "sim_s": round(sim, 2), "wall_s": round(wall, 4),
                     "x_realtime": round(rate, 1), "vs_empty": round(rate / base, 3),
                     "vs_fixed_substeps": round(wall / wall_fixed, 3)})
    heaviest = max(levels, key=lambda lv: len(lv.blocks) + len(lv.pigs) + len(lv.platforms))
    frame = _frame_ms(heaviest, args.frames)
    total_sim = sum(r["sim_s"] for r in rows)
    total_wall = sum(r["wall_s"] for r in rows)
    loader = _loader_s()
    summary = {
        "launch_model": args.launch_model or "default",
        "loader": loader,
        "empty_world_x_realtime": round(base, 1),
        "shots": rows,
        "overall_x_realtime": round(total_sim / total_wall, 1),
        "slowest_x_realtime": min(r["x_realtime"] for r in rows),
        "frame": {k: (round(v, 3) if isinstance(v, float) else v) for k, v in frame.items()},
        "render_vs_copy": round(frame["render_ms"] / frame["copy_ms"], 1),
    }
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"baseline: empty world, one bird in flight: {base:,.0f}× real time")
    print(f"{'level':<28} {'sim s':>7} {'wall s':>8} {'× real':>8} {'vs empty':>9} "
          f"{'vs fixed':>9}")
    for r in rows:
        print(f"{r['level']:<28} {r['sim_s']:>7.2f} {r['wall_s']:>8.4f} {r['x_realtime']:>8.1f} "
              f"{r['vs_empty']:>9.3f} {r['vs_fixed_substeps']:>9.3f}")
    print(f"overall {summary['overall_x_realtime']:.0f}× real time, slowest "
          f"{summary['slowest_x_realtime']:.0f}× (target ≥ 50×)")
    print(f"render {frame['level']} ({frame['objects']} objects): "
          f"{frame['render_ms']:.2f} ms/frame (target ≤ 10), "
          f"copying a frame {frame['copy_ms']:.3f} ms "
          f"({summary['render_vs_copy']:.0f}×); ground truth {frame['ground_truth_ms']:.2f} ms")
    print(f"loader: hostile {loader['hostile_bytes']:,} bytes refused in "
          f"{loader['hostile_1mb_s']:.3f} s (target ≤ 1 s); a real level "
          f"({loader['real_level_bytes']:,} bytes) {loader['real_level_s'] * 1000:.2f} ms")
    return 0
