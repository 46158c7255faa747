"""Scene → world: how well a rebuilt level matches the level it was seen in, and its cost.

For each level (the bundled ones, and with ``../shared`` its 15 Science Birds levels and 41
Phy-Q templates) at each screen size (840×480, 640×480): load and settle it as the simulator
backend does, take the screenshot and the ground truth, and rebuild the level from

* ``scene+image`` — vision's scene and the screenshot (the agent's path; the outlines in the
  screenshot separate touching blocks of one material),
* ``scene`` — vision's scene alone (touching blocks of one material decomposed by shape),
* ``gt`` / ``gt-dev`` / ``gt-noisy`` — the ground truth, plain labels, dev labels, noisy.

Reported per source and level set: **recall** (seen blocks, pigs and TNT with a rebuilt body of
the same kind and material within 3 px, centres, screen px through the original camera),
**precision** (rebuilt bodies that match one), **type** (matched pairs of the same block/pig
type), the camera and sling exactly right, terrain IoU (area-weighted), **stable** (rebuilt
bodies that move ≤ 3 px when the rebuilt world settles), and the rebuild time against a
rollout in the same run: one red-bird shot (30°) flown to rest in the rebuilt world.
``--shots N`` also flies N launch angles (−10° … 80°) in the original and the rebuilt world
(bundled levels, scene+image) and counts the shots that leave the same number of pigs.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import statistics
import time
from dataclasses import dataclass

import numpy as np

from game.cli_support import UsageError, existing_path, shared_path, track
from game.scene import Scene
from simulator.backend import SimulatorBackend, settle
from simulator.levels import Level, bundled_level_paths, load_level, load_levels
from simulator.reconstruct import (
    Reconstruction,
    reconstruct_ground_truth,
    reconstruct_scene,
)
from simulator.reconstruct_check import LevelMatch, compare
from simulator.world import World
from vision.pipeline import analyse

SOURCES = ("scene+image", "scene", "gt", "gt-dev", "gt-noisy")
SIZES = ((840, 480), (640, 480))
#: A rebuilt body that moves more than this when its world settles did not stand (px).
STABLE_PX = 3.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("levels", nargs="*", type=existing_path, metavar="LEVEL",
                        help="level files or folders (default: bundled + ../shared levels)")
    parser.add_argument("--sources", default=",".join(SOURCES),
                        help=f"comma-separated, from {', '.join(SOURCES)}")
    parser.add_argument("--sizes", default="840x480,640x480", help="screen sizes WxH")
    parser.add_argument("--shots", type=int, default=0,
                        help="angles flown in original and rebuilt bundled levels")
    parser.add_argument("--per-level", action="store_true", help="print every level's line")
    parser.add_argument("--json", action="store_true", help="print one JSON line only")


@dataclass(frozen=True)
class Seen:
    """One level as the agent meets it: the settled backend, its screenshot, vision's scene."""

    level: Level
    backend: SimulatorBackend
    image: np.ndarray
    scene: Scene


def see(level: Level, width: int, height: int) -> Seen:
    """Load and settle ``level`` at ``width`` × ``height`` and look at it."""
    backend = SimulatorBackend([level], width=width, height=height, noise_seed=7)
    image = backend.screenshot()
    return Seen(level, backend, image, analyse(image))


def rebuild(seen: Seen, source: str) -> Reconstruction:
    """The level rebuilt from ``source`` (module docstring)."""
    b = seen.backend
    if source == "scene+image":
        return reconstruct_scene(seen.scene, seen.image)
    if source == "scene":
        return reconstruct_scene(seen.scene)
    b.labels = "dev" if source == "gt-dev" else "plain"
    text = b.ground_truth(noisy=source == "gt-noisy")
    return reconstruct_ground_truth(text, b.width, b.height)


def stable_share(seen: Seen, rebuilt: Level) -> tuple[int, int]:
    """(bodies that move ≤ STABLE_PX when the rebuilt world settles, bodies)."""
    cam = seen.backend.camera()
    world = World(rebuilt)
    before = {o.id: o.center for o in world.objects() if o.kind in ("block", "pig", "tnt")}
    settle(world)
    after = {o.id: o.center for o in world.objects()}
    still = 0
    for oid, centre in before.items():
        if oid in after:
            a, b = cam.to_screen([centre, after[oid]])
            still += float(np.hypot(*(a - b))) <= STABLE_PX
    return still, len(before)


def _rollout_ms(level: Level, width: int, height: int) -> float:
    backend = SimulatorBackend([level], width=width, height=height)
    t0 = time.perf_counter()
    backend.play_angle(30.0)
    return (time.perf_counter() - t0) * 1000.0


def agreement(level: Level, rebuilt: Level, angles: list[float]) -> int:
    """How many of ``angles`` leave the same number of pigs in both levels."""
    same = 0
    for a in angles:
        left = [SimulatorBackend([lv]).play_angle(a)["pigs_left"] for lv in (level, rebuilt)]
        same += left[0] == left[1]
    return same


def _levels(args: argparse.Namespace) -> dict[str, list[Level]]:
    logging.getLogger("simulator.levels").setLevel(logging.ERROR)
    if args.levels:
        return {"given": load_levels(args.levels)}
    sets = {"bundled": [load_level(p) for p in bundled_level_paths()]}
    shared = shared_path() / "levels"
    if shared.is_dir():
        sets["shared"] = [load_level(p) for p in sorted(shared.glob("*.xml"))]
        sets["phyq"] = [load_level(p) for p in sorted((shared / "phyq").glob("*.xml"))]
    return sets


@dataclass
class _Tally:
    seen: int = 0
    rebuilt: int = 0
    matched: int = 0
    same_type: int = 0
    camera_ok: int = 0
    levels: int = 0
    iou_num: float = 0.0
    iou_den: float = 0.0
    still: int = 0
    bodies: int = 0

    def add(self, m: LevelMatch, cam_ok: bool, still: tuple[int, int]) -> None:
        self.seen += m.seen
        self.rebuilt += m.rebuilt
        self.matched += m.matched
        self.same_type += m.same_type
        self.camera_ok += cam_ok
        self.levels += 1
        self.iou_num += m.terrain_iou
        self.iou_den += 1
        self.still += still[0]
        self.bodies += still[1]

    def row(self) -> dict:
        def ratio(a: float, b: float) -> float:
            return round(a / b, 3) if b else 1.0
        return {"levels": self.levels, "bodies_seen": self.seen,
                "recall": ratio(self.matched, self.seen),
                "precision": ratio(self.matched, self.rebuilt),
                "type": ratio(self.same_type, self.matched),
                "camera_exact": ratio(self.camera_ok, self.levels),
                "terrain_iou": ratio(self.iou_num, self.iou_den),
                "stable": ratio(self.still, self.bodies)}


def _camera_ok(rec: Reconstruction, level: Level) -> bool:
    return (abs(rec.camera.max_width - level.camera.max_width) < 1e-6
            and abs(rec.camera.y - level.camera.y) < 1e-6
            and np.allclose(rec.level.slingshot, level.slingshot))


def run(args: argparse.Namespace) -> int:
    sources = [s for s in args.sources.split(",") if s]
    bad = [s for s in sources if s not in SOURCES]
    if bad:
        raise UsageError(f"--sources: unknown source(s) {', '.join(bad)}",
                         f"expected some of {', '.join(SOURCES)}")
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",") if s]
    tallies: dict[tuple[str, str, str], _Tally] = {}
    times: dict[str, list[float]] = {s: [] for s in sources}
    rollouts: list[float] = []
    shots = {"same": 0, "flown": 0}
    angles = list(np.linspace(-10.0, 80.0, args.shots)) if args.shots else []
    for set_name, levels in _levels(args).items():
        for width, height in sizes:
            size = f"{width}x{height}"
            for level in track(levels, desc=f"reconstruct {set_name} {size}", unit="level"):
                seen = see(level, width, height)
                for source in sources:
                    t0 = time.perf_counter()
                    try:
                        rec = rebuild(seen, source)
                    except ValueError as exc:
                        print(f"{level.name} {size} {source}: {exc}")
                        continue
                    times[source].append((time.perf_counter() - t0) * 1000.0)
                    m = compare(seen.backend.world.objects(), rec.level, seen.backend.camera())
                    still = stable_share(seen, rec.level)
                    tallies.setdefault((set_name, size, source), _Tally()).add(
                        m, _camera_ok(rec, level), still)
                    if args.per_level:
                        print(f"{set_name} {size} {source:11s} {level.name:34s} seen {m.seen:3d} "
                              f"rebuilt {m.rebuilt:3d} matched {m.matched:3d} "
                              f"type {m.same_type:3d} stable {still[0]}/{still[1]} "
                              f"iou {m.terrain_iou:.2f}")
                    if source == "scene+image" and len(rollouts) < 40:
                        rollouts.append(_rollout_ms(rec.level, width, height))
                    if angles and set_name == "bundled" and source == "scene+image" \
                            and size == "840x480":
                        shots["same"] += agreement(level, rec.level, angles)
                        shots["flown"] += len(angles)
    rows = [{"set": k[0], "size": k[1], "source": k[2], **t.row()}
            for k, t in tallies.items()]
    speed = {s: round(statistics.median(v), 2) for s, v in times.items() if v}
    rollout = round(statistics.median(rollouts), 1) if rollouts else None
    out = {"rows": rows, "rebuild_ms_median": speed, "rollout_ms_median": rollout,
           "rebuild_over_rollout": ({s: round(v / rollout, 3) for s, v in speed.items()}
                                    if rollout else None),
           "shots_same": shots, "load": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(out))
        return 0
    _print_table(out)
    return 0


def _print_table(out: dict) -> None:
    print("| set | size | source | levels | bodies | recall ≤3 px | precision | type | "
          "camera exact | terrain IoU | stable |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in out["rows"]:
        print(f"| {r['set']} | {r['size']} | {r['source']} | {r['levels']} | {r['bodies_seen']} "
              f"| {r['recall']:.3f} | {r['precision']:.3f} | {r['type']:.3f} | "
              f"{r['camera_exact']:.3f} | {r['terrain_iou']:.3f} | {r['stable']:.3f} |")
    print()
    print(f"rebuild ms (median): {out['rebuild_ms_median']}; one rollout (30° shot to rest, "
          f"same run): {out['rollout_ms_median']} ms; ratio {out['rebuild_over_rollout']}; "
          f"load average {out['load']:.1f}")
    if out["shots_same"]["flown"]:
        s = out["shots_same"]
        print(f"shots leaving the same pigs (bundled, scene+image, 840×480): "
              f"{s['same']}/{s['flown']}")
