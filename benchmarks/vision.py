"""Vision accuracy and speed: real screenshots (tuning vs held-out levels), crops, renders.

``cornershot bench vision [--screenshots PATH] [--json]`` runs :func:`vision.pipeline.analyse`
on four splits and reports one column each:

- ``tuning`` / ``heldout``: the screenshots listed in ``truth.json``, split by ``level_group``
  (a group is held out when ``crc32(group) % 3 == 1``; thresholds were tuned on the others);
- ``crops``: every real screenshot with 3 hard pigs (helmet, straw hat, moustache, hurt,
  behind a plank, touching, stacked) and 3 Chrome TNT crates set on it
  (``benchmarks/vision_crops.py``, seeded), the truth extended accordingly;
- ``simulator``: every bundled level and ``../shared/levels`` rendered in the game look at
  840×480 and 640×480, scored against the simulator's exact truth.

Per split: sling found (IoU ≥ 0.8 with the truth box); pig precision, recall (a found pig
matches an unmatched true pig within 8 px) and exact count; TNT recall, precision (a found
crate's centre within half a side of a true one; where only the count is known, the count) and
exact count; the bird on the sling's type (real screenshots: the BamBirds peer's on-sling bird
confirmed by the audited list); birds per type exact (a lower bound: the truth also counts a
bird in flight); what the **official 2014 vision** (``benchmarks/official_vision.py``, a
re-implementation of its rules) finds: sling (IoU ≥ 0.8), pig recall (a true pig inside one of
its boxes), the bird on the sling; and speed, ms per screenshot for the whole pipeline
(representation included) and its ratio to decoding the PNG in the same run. Last, the
official naive agent's decisions (official vision + official planner) on the bundled ordinary
levels: shots launched and pigs killed in 3 shots per level. Then the trail block
(``benchmarks/vision_trail.py``; ``--trail-only`` runs just that).
"""

from __future__ import annotations

import argparse
import json
import time
import zlib
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from benchmarks.official_vision import (
    naive_shot,
    official_bird_on_sling,
    official_pigs,
    official_sling,
)
from benchmarks.vision_crops import crop_record
from benchmarks.vision_trail import print_report as print_trail
from benchmarks.vision_trail import trail_report
from game.cli_support import UsageError, shared_path
from protocol.backend import Shot
from simulator.backend import SimulatorBackend
from simulator.groundtruth import ground_truth_json
from simulator.levels import bundled_level_paths
from vision.colours import build_lut
from vision.pipeline import analyse

BIRD_NAMES = {"RedBird": "red", "YellowBird": "yellow", "BlueBird": "blue",
              "BlackBird": "black", "WhiteBird": "white"}
SIM_BIRD_NAMES = {"BirdRed": "red", "BirdYellow": "yellow", "BirdBlue": "blue",
                  "BirdBlack": "black", "BirdWhite": "white"}
MATCH_PX = 8.0
SPLITS = ("tuning", "heldout", "crops", "simulator")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--screenshots", default=str(shared_path() / "screenshots"),
                        help="folder with truth.json and the PNGs (default "
                        "$CORNERSHOT_SHARED/screenshots, else ../shared/screenshots)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-simulator", action="store_true",
                        help="skip the simulator renders and the naive agent")
    parser.add_argument("--verbose-misses", action="store_true",
                        help="list every screenshot with a miss")
    parser.add_argument("--trail-only", action="store_true",
                        help="only the trail block (benchmarks/vision_trail.py)")


def split_of(group: str) -> str:
    """'heldout' or 'tuning' for a level group, deterministically."""
    return "heldout" if zlib.crc32(group.encode()) % 3 == 1 else "tuning"


def iou(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Intersection over union of two (x, y, w, h) boxes.

    >>> iou((0, 0, 10, 10), (5, 0, 10, 10))
    0.3333333333333333
    """
    ix = max(0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union else 0.0


def match_pigs(found: list[tuple[float, float]], truth: list[tuple[float, float]],
               radius: float = MATCH_PX) -> int:
    """Number of found pigs matched one-to-one (closest first) to true pigs within radius."""
    pairs = sorted(
        ((fx - tx) ** 2 + (fy - ty) ** 2, i, j)
        for i, (fx, fy) in enumerate(found) for j, (tx, ty) in enumerate(truth)
    )
    used_f: set[int] = set()
    used_t: set[int] = set()
    for d2, i, j in pairs:
        if d2 > radius * radius:
            break
        if i in used_f or j in used_t:
            continue
        used_f.add(i)
        used_t.add(j)
    return len(used_f)


def sling_bird_truth(record: dict[str, Any]) -> str | None:
    """The type of the bird on the sling per the peer, if the audited truth agrees."""
    peer = (record.get("peers", {}).get("bambirds") or {}).get("birds") or []
    on = [b["type"] for b in peer if b.get("where") == "on_sling"]
    if len(on) != 1 or on[0] not in BIRD_NAMES:
        return None
    truth_birds = record["truth"].get("birds")
    if truth_birds is not None and on[0] not in truth_birds:
        return None
    return BIRD_NAMES[on[0]]


class Tally:
    """Counts of one split."""

    def __init__(self) -> None:
        self.c: dict[str, int] = {}
        self.ms: list[float] = []
        self.decode_ms: list[float] = []
        self.misses: list[str] = []

    def add(self, key: str, value: int = 1) -> None:
        self.c[key] = self.c.get(key, 0) + int(value)

    def rate(self, num: str, den: str) -> float | None:
        d = self.c.get(den, 0)
        return round(self.c.get(num, 0) / d, 3) if d else None

    def pr(self, tp: str, fp: str, fn: str) -> tuple[float | None, float | None]:
        t, p, n = self.c.get(tp, 0), self.c.get(fp, 0), self.c.get(fn, 0)
        return (round(t / (t + p), 3) if t + p else None, round(t / (t + n), 3) if t + n else None)


def _shared_items(folder: Path):
    """(record, image) pairs of the screenshots in ``folder`` (truth.json + PNGs), with the
    PNG decode time."""
    for record in json.loads((folder / "truth.json").read_text())["images"]:
        path = folder / record["file"]
        if not path.is_file():
            continue
        data = np.fromfile(str(path), np.uint8)
        t0 = time.perf_counter()
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
        record = dict(record, decode_ms=(time.perf_counter() - t0) * 1000)
        if bgr is None:
            print(f"bench vision: {path} is not a readable image; skipped")
            continue
        yield record, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _crop_items(folder: Path):
    """Every real screenshot with hard pigs and TNT crates set on it (seeded)."""
    rng = np.random.default_rng(15)
    for record, image in _shared_items(folder):
        ground = analyse(image).ground_y or 384
        yield crop_record(record, image, ground, rng)


def _truth_of_view(view) -> dict[str, Any]:
    """The screenshot truth of a simulator view (sling box, pigs, TNT, birds)."""
    truth: dict[str, Any] = {"pigs_xy": [], "tnt_xy": [], "birds": {}, "sim_bird": None}
    for f in json.loads(ground_truth_json(view))[0]["features"]:
        props = f.get("properties", {})
        label, kind = props.get("label"), props.get("type")
        ring = (f.get("geometry") or {}).get("coordinates", [[]])[0][:-1]
        xs, ys = [p[0] for p in ring], [p[1] for p in ring]
        if label == "Slingshot":
            truth["sling_box"] = {"x": min(xs), "y": min(ys), "w": max(xs) - min(xs),
                                  "h": max(ys) - min(ys)}
        elif kind in ("pig", "tnt") and ring:
            truth["pigs_xy" if kind == "pig" else "tnt_xy"].append(
                [sum(xs) / len(ring), sum(ys) / len(ring)])
        elif kind == "bird":
            name = SIM_BIRD_NAMES.get(props.get("name", ""))
            if name:
                truth["birds"][name] = truth["birds"].get(name, 0) + 1
            if props.get("onSling"):
                truth["sim_bird"] = name
    truth["pig_count"], truth["tnt_count"] = len(truth["pigs_xy"]), len(truth["tnt_xy"])
    return truth


def _simulator_items(level_paths: list[Path], sizes=((840, 480), (640, 480))):
    """(record, image) pairs rendered by the simulator at rest, with its exact truth."""
    for path in level_paths:
        for width, height in sizes:
            backend = SimulatorBackend([path], width=width, height=height)
            truth = _truth_of_view(backend.view())
            record = {"file": f"{path.stem}@{width}x{height}", "truth": truth,
                      "sim_bird": truth.pop("sim_bird")}
            yield record, backend.screenshot()


def _score_tnt(t: Tally, found: list, truth: dict[str, Any], miss: list[str]) -> None:
    n_true = int(truth.get("tnt_count", 0))
    if len(found) == n_true:
        t.add("tnt_ok")
    else:
        miss.append(f"tnt {len(found)} vs {n_true}")
    centres = truth.get("tnt_xy")
    if centres is None:  # only the count is known
        tp = min(len(found), n_true)
    else:
        tp = match_pigs([(b.bbox[0] + b.bbox[2] / 2, b.bbox[1] + b.bbox[3] / 2) for b in found],
                        [tuple(c) for c in centres], radius=6.0)
    t.add("tnt_tp", tp)
    t.add("tnt_fp", len(found) - tp)
    t.add("tnt_fn", n_true - tp)


def _score_official(t: Tally, image, truth: dict[str, Any], bird: str | None) -> None:
    tb = truth.get("sling_box")
    if tb is not None:
        box = official_sling(image)
        t.add("off_sling_n")
        t.add("off_sling_ok", box is not None and iou(box, (tb["x"], tb["y"], tb["w"],
                                                            tb["h"])) >= 0.8)
    boxes = official_pigs(image)
    for x, y in truth.get("pigs_xy", []):
        t.add("off_pig_n")
        t.add("off_pig_ok", any(bx <= x <= bx + bw and by <= y <= by + bh
                                for bx, by, bw, bh in boxes))
    if bird is not None:
        t.add("off_bird_n")
        t.add("off_bird_ok", official_bird_on_sling(image) == bird)


def _score(t: Tally, record: dict[str, Any], image, scene) -> list[str]:
    """Add one screenshot's results to a split's tally; returns what it missed."""
    truth, miss = record["truth"], []
    tb = truth.get("sling_box")
    if tb is not None:
        v = iou(scene.sling.box, (tb["x"], tb["y"], tb["w"], tb["h"])) if scene.sling else 0.0
        t.add("sling_n")
        t.add("sling_ok", v >= 0.8)
        if v < 0.8:
            miss.append(f"sling IoU {v:.2f}")
    found = [(p.x, p.y) for p in scene.pigs]
    true_pigs = [tuple(p) for p in truth.get("pigs_xy", [])]
    tp = match_pigs(found, true_pigs)
    t.add("pig_tp", tp)
    t.add("pig_fp", len(found) - tp)
    t.add("pig_fn", len(true_pigs) - tp)
    t.add("pig_count_ok", len(found) == truth.get("pig_count", len(true_pigs)))
    if len(found) != tp or tp != len(true_pigs):
        miss.append(f"pigs found {len(found)} true {len(true_pigs)} matched {tp}")
    _score_tnt(t, list(scene.tnt), truth, miss)
    if truth.get("birds"):
        want = {BIRD_NAMES.get(k, k): v for k, v in truth["birds"].items() if v}
        got: dict[str, int] = {}
        for b in scene.birds:
            got[b.type] = got.get(b.type, 0) + 1
        t.add("birds_n")
        t.add("birds_ok", got == want)
        if got != want:
            miss.append(f"birds {got} vs {want}")
    bird = record["sim_bird"] if "sim_bird" in record else sling_bird_truth(record)
    if bird is not None:
        t.add("bird_n")
        t.add("bird_ok", scene.bird_on_sling == bird)
        if scene.bird_on_sling != bird:
            miss.append(f"bird on sling {scene.bird_on_sling} vs {bird}")
    _score_official(t, image, truth, bird)
    return miss


def _evaluate(items, split_fn, acc: dict[str, Tally]) -> None:
    for record, image in items:
        t0 = time.perf_counter()
        scene = analyse(image)
        ms = (time.perf_counter() - t0) * 1000
        t = acc.setdefault(split_fn(record), Tally())
        t.add("n")
        t.ms.append(ms)
        if record.get("decode_ms") is not None:
            t.decode_ms.append(record["decode_ms"])
        miss = _score(t, record, image, scene)
        if miss:
            t.misses.append(f"{record['file']}: " + "; ".join(miss))


def _summary(t: Tally) -> dict[str, Any]:
    ms = np.array(t.ms or [0.0])
    pig_p, pig_r = t.pr("pig_tp", "pig_fp", "pig_fn")
    tnt_p, tnt_r = t.pr("tnt_tp", "tnt_fp", "tnt_fn")
    return {
        "screenshots": t.c.get("n", 0),
        "sling_iou80_rate": t.rate("sling_ok", "sling_n"),
        "pig_precision": pig_p, "pig_recall": pig_r,
        "pig_count_exact_rate": t.rate("pig_count_ok", "n"),
        "tnt_precision": tnt_p, "tnt_recall": tnt_r,
        "tnt_count_rate": t.rate("tnt_ok", "n"),
        "bird_on_sling_accuracy": t.rate("bird_ok", "bird_n"),
        "bird_on_sling_labelled": t.c.get("bird_n", 0),
        "bird_counts_exact_rate": t.rate("birds_ok", "birds_n"),
        "official_sling_iou80": t.rate("off_sling_ok", "off_sling_n"),
        "official_pig_recall": t.rate("off_pig_ok", "off_pig_n"),
        "official_bird_on_sling": t.rate("off_bird_ok", "off_bird_n"),
        "ms_mean": round(float(ms.mean()), 1),
        "ms_median": round(float(np.median(ms)), 1),
        "ms_p95": round(float(np.percentile(ms, 95)), 1),
        "ms_vs_png_decode": (round(float(ms.mean() / np.mean(t.decode_ms)), 2)
                             if t.decode_ms else None),
        "misses": t.misses,
    }


def naive_agent(levels: list[Path], shots: int = 3) -> dict[str, int]:
    """The official naive agent's decisions on each level (fresh, ``shots`` shots): how many
    levels it saw a sling and a pig on, shots launched, pigs killed, levels won."""
    rng = np.random.default_rng(2014)
    out = {"levels": len(levels), "saw_pigs": 0, "shots": 0, "pigs": 0, "killed": 0, "won": 0}
    for path in levels:
        b = SimulatorBackend([path])
        before = b.world.pigs_left
        out["pigs"] += before
        for k in range(shots):
            if b.world.outcome != "playing":
                break
            decision = naive_shot(b.screenshot(), rng, first_shot=k == 0)
            if decision is None:
                break
            out["saw_pigs"] += k == 0
            out["shots"] += bool(b.shoot(Shot(*decision, 0, 0)) and b.last_launch is not None)
        out["killed"] += before - b.world.pigs_left
        out["won"] += b.world.outcome == "won"
    return out


def run(args: argparse.Namespace) -> int:
    folder = Path(args.screenshots)
    if not (folder / "truth.json").is_file():
        raise UsageError(f"--screenshots: no truth.json in {folder}",
                         "expected the shared screenshots folder; set $CORNERSHOT_SHARED")
    build_lut()  # the table is built once per process; not part of per-screenshot time
    analyse(np.full((480, 840, 3), 200, np.uint8))  # warm-up: imports, first-call costs
    trail = trail_report(folder, simulator=not args.no_simulator)
    if args.trail_only:
        if args.json:
            print(json.dumps(trail))
        else:
            print_trail(trail)
        return 0
    acc: dict[str, Tally] = {}
    _evaluate(_shared_items(folder), lambda r: split_of(r.get("level_group", "")), acc)
    _evaluate(_crop_items(folder), lambda r: "crops", acc)
    naive = None
    if not args.no_simulator:
        levels = bundled_level_paths() + sorted((folder.parent / "levels").glob("*.xml"))
        _evaluate(_simulator_items(levels), lambda r: "simulator", acc)
        naive = naive_agent([p for p in bundled_level_paths() if p.stem.startswith("std_")])
    report: dict[str, Any] = {name: _summary(acc[name]) for name in SPLITS if name in acc}
    if args.json:
        print(json.dumps({**report, "official_naive_agent": naive, "trail": trail}))
        return 0
    _print(report, naive, args.verbose_misses)
    print_trail(trail)
    return 0


def _print(report: dict[str, Any], naive: dict[str, int] | None, verbose: bool) -> None:
    keys = [k for k in next(iter(report.values())) if k != "misses"]
    print(f"{'metric':28s}" + "".join(f"{name:>12s}" for name in report))
    for k in keys:
        print(f"{k:28s}" + "".join(f"{report[name][k]!s:>12s}" for name in report))
    if naive is not None:
        print(f"\nofficial naive agent, {naive['levels']} ordinary levels, 3 shots each: saw a "
              f"pig on {naive['saw_pigs']}, launched {naive['shots']} shots, killed "
              f"{naive['killed']}/{naive['pigs']} pigs, won {naive['won']}")
    for name, r in report.items():
        if r["misses"] and (verbose or name not in ("tuning", "crops")):
            print(f"\n{name} misses:")
            for line in r["misses"]:
                print("  " + line)
