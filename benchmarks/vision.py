"""Vision accuracy and speed on the annotated screenshots (tuning vs held-out levels).

``cornershot bench vision [--screenshots PATH] [--json]`` runs :func:`vision.pipeline.analyse`
on every screenshot listed in ``truth.json`` and reports, separately for the tuning split and
the held-out split (screenshots are split by ``level_group``: a group is held out when
``crc32(group) % 3 == 1``; thresholds were tuned on the other groups only):

- sling: share of screenshots whose sling box has IoU ≥ 0.8 with the truth box;
- pigs: precision and recall (a found pig matches an unmatched true pig within 8 px), and the
  share of screenshots with the exact pig count;
- TNT: share of screenshots with the right TNT count;
- bird on the sling: type accuracy, where the truth is the BamBirds peer's on-sling bird
  confirmed by the audited bird list (screenshots without such a label are skipped);
- birds: share of screenshots whose birds per type (on the sling + waiting) equal the truth's
  counts (which also count a bird in flight, so this is a lower bound);
- speed: ms per screenshot for the whole pipeline including the representation, and its
  ratio to decoding the PNG (a baseline measured in the same run).

A third split, ``simulator``, renders every level of ``fixtures/levels`` and
``../shared/levels`` with the simulator (at rest, at 840×480 and 640×480) and scores against
its exact ground truth (sling box, pig centres, TNT, the bird on the sling).
"""

from __future__ import annotations

import argparse
import json
import time
import zlib
from pathlib import Path
from typing import Any

BIRD_NAMES = {"RedBird": "red", "YellowBird": "yellow", "BlueBird": "blue",
              "BlackBird": "black", "WhiteBird": "white"}
SIM_BIRD_NAMES = {"BirdRed": "red", "BirdYellow": "yellow", "BirdBlue": "blue",
                  "BirdBlack": "black", "BirdWhite": "white"}
MATCH_PX = 8.0
REPO = Path(__file__).resolve().parent.parent


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--screenshots", default=str(REPO.parent / "shared" / "screenshots"),
                        help="folder with truth.json and the PNGs (default ../shared/screenshots)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--no-simulator", action="store_true",
                        help="skip the simulator renders (fixtures/levels, ../shared/levels)")
    parser.add_argument("--verbose-misses", action="store_true",
                        help="list every screenshot with a miss")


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


def _empty() -> dict[str, Any]:
    return {"n": 0, "sling_ok": 0, "tp": 0, "fp": 0, "fn": 0, "count_ok": 0, "tnt_ok": 0,
            "bird_n": 0, "bird_ok": 0, "birds_n": 0, "birds_ok": 0, "ms": [], "decode_ms": [],
            "misses": []}


def _shared_items(folder: Path):
    """(record, image) pairs of the screenshots in ``folder`` (truth.json + PNGs)."""
    import cv2
    import numpy as np

    records = json.loads((folder / "truth.json").read_text())["images"]
    for record in records:
        path = folder / record["file"]
        if not path.is_file():
            continue
        data = np.fromfile(str(path), np.uint8)
        t0 = time.perf_counter()
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
        record = dict(record, decode_ms=(time.perf_counter() - t0) * 1000)
        yield record, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _simulator_items(level_paths: list[Path], sizes=((840, 480), (640, 480))):
    """(record, image) pairs rendered by the simulator at rest, with its exact truth."""
    from simulator.backend import SimulatorBackend
    from simulator.groundtruth import ground_truth_json

    for path in level_paths:
        for width, height in sizes:
            backend = SimulatorBackend([path], width=width, height=height)
            image = backend.screenshot()
            features = json.loads(ground_truth_json(backend.view()))[0]["features"]
            truth: dict[str, Any] = {"pigs_xy": [], "tnt_count": 0}
            birds: dict[str, int] = {}
            bird = None
            for f in features:
                props = f.get("properties", {})
                label, kind = props.get("label"), props.get("type")
                ring = (f.get("geometry") or {}).get("coordinates", [[]])[0][:-1]
                if label == "Slingshot":
                    xs, ys = [p[0] for p in ring], [p[1] for p in ring]
                    truth["sling_box"] = {"x": min(xs), "y": min(ys), "w": max(xs) - min(xs),
                                          "h": max(ys) - min(ys)}
                elif kind == "pig" and ring:
                    truth["pigs_xy"].append([sum(p[0] for p in ring) / len(ring),
                                             sum(p[1] for p in ring) / len(ring)])
                elif kind == "tnt":
                    truth["tnt_count"] += 1
                elif kind == "bird":
                    name = SIM_BIRD_NAMES.get(props.get("name", ""))
                    if name:
                        birds[name] = birds.get(name, 0) + 1
                    if props.get("onSling"):
                        bird = props.get("name")
            truth["pig_count"] = len(truth["pigs_xy"])
            truth["birds"] = birds
            record = {"file": f"{path.stem}@{width}x{height}", "truth": truth, "decode_ms": None,
                      "sim_bird": SIM_BIRD_NAMES.get(bird) if bird else None}
            yield record, image


def _evaluate(items, split_fn, acc: dict[str, dict[str, Any]]) -> None:
    from vision.pipeline import analyse

    for record, image in items:
        t2 = time.perf_counter()
        scene = analyse(image)
        t3 = time.perf_counter()
        s = acc.setdefault(split_fn(record), _empty())
        s["n"] += 1
        if record.get("decode_ms") is not None:
            s["decode_ms"].append(record["decode_ms"])
        s["ms"].append((t3 - t2) * 1000)
        truth = record["truth"]
        miss: list[str] = []
        tb = truth.get("sling_box")
        if tb is not None:
            box = (tb["x"], tb["y"], tb["w"], tb["h"])
            v = iou(scene.sling.box, box) if scene.sling else 0.0
            if v >= 0.8:
                s["sling_ok"] += 1
            else:
                miss.append(f"sling IoU {v:.2f}")
        found = [(p.x, p.y) for p in scene.pigs]
        true_pigs = [tuple(p) for p in truth.get("pigs_xy", [])]
        tp = match_pigs(found, true_pigs)
        s["tp"] += tp
        s["fp"] += len(found) - tp
        s["fn"] += len(true_pigs) - tp
        if len(found) == truth.get("pig_count", len(true_pigs)):
            s["count_ok"] += 1
        if len(found) != tp or tp != len(true_pigs):
            miss.append(f"pigs found {len(found)} true {len(true_pigs)} matched {tp}")
        if len(scene.tnt) == truth.get("tnt_count", 0):
            s["tnt_ok"] += 1
        else:
            miss.append(f"tnt {len(scene.tnt)} vs {truth.get('tnt_count', 0)}")
        true_birds = truth.get("birds")
        if true_birds:
            s["birds_n"] += 1
            want = {BIRD_NAMES.get(k, k): v for k, v in true_birds.items() if v}
            got: dict[str, int] = {}
            for b in scene.birds:
                got[b.type] = got.get(b.type, 0) + 1
            if got == want:
                s["birds_ok"] += 1
            else:
                miss.append(f"birds {got} vs {want}")
        bird = record["sim_bird"] if "sim_bird" in record else sling_bird_truth(record)
        if bird is not None:
            s["bird_n"] += 1
            if scene.bird_on_sling == bird:
                s["bird_ok"] += 1
            else:
                miss.append(f"bird on sling {scene.bird_on_sling} vs {bird}")
        if miss:
            s["misses"].append(f"{record['file']}: " + "; ".join(miss))


def _simulator_levels(folder: Path) -> list[Path]:
    """Level files to render: the bundled fixtures/levels and ../shared/levels (if the
    simulator package is importable)."""
    try:
        import simulator.backend  # noqa: F401
        import simulator.groundtruth  # noqa: F401
    except ImportError:
        return []
    paths = sorted((REPO / "fixtures" / "levels").glob("*.xml"))
    paths += sorted((folder.parent / "levels").glob("*.xml"))
    return paths


def _summary(s: dict[str, Any]) -> dict[str, Any]:
    import numpy as np

    n = max(s["n"], 1)
    ms = np.array(s["ms"] or [0.0])
    dec = np.array(s["decode_ms"] or [1.0])
    return {
        "screenshots": s["n"],
        "sling_iou80_rate": round(s["sling_ok"] / n, 3),
        "pig_precision": round(s["tp"] / max(s["tp"] + s["fp"], 1), 3),
        "pig_recall": round(s["tp"] / max(s["tp"] + s["fn"], 1), 3),
        "pig_count_exact_rate": round(s["count_ok"] / n, 3),
        "tnt_count_rate": round(s["tnt_ok"] / n, 3),
        "bird_on_sling_accuracy": round(s["bird_ok"] / max(s["bird_n"], 1), 3),
        "bird_on_sling_labelled": s["bird_n"],
        "bird_counts_exact_rate": (round(s["birds_ok"] / s["birds_n"], 3) if s["birds_n"]
                                   else None),
        "ms_mean": round(float(ms.mean()), 1),
        "ms_median": round(float(np.median(ms)), 1),
        "ms_p95": round(float(np.percentile(ms, 95)), 1),
        "ms_vs_png_decode": (round(float(ms.mean() / dec.mean()), 2) if s["decode_ms"]
                             else None),
        "misses": s["misses"],
    }


def run(args: argparse.Namespace) -> int:
    from vision.colours import build_lut

    folder = Path(args.screenshots)
    if not (folder / "truth.json").is_file():
        print(f"bench vision: no truth.json in {folder}")
        return 2
    import numpy as np

    from vision.pipeline import analyse

    build_lut()  # the table is built once per process; not part of per-screenshot time
    analyse(np.full((480, 840, 3), 200, np.uint8))  # warm-up: imports, first-call costs
    acc: dict[str, dict[str, Any]] = {}
    _evaluate(_shared_items(folder), lambda r: split_of(r.get("level_group", "")), acc)
    if not args.no_simulator:
        levels = _simulator_levels(folder)
        if levels:
            _evaluate(_simulator_items(levels), lambda r: "simulator", acc)
    report = {name: _summary(acc[name]) for name in ("tuning", "heldout", "simulator")
              if name in acc}
    if args.json:
        print(json.dumps(report))
        return 0
    keys = [k for k in next(iter(report.values())) if k != "misses"]
    print(f"{'metric':28s}" + "".join(f"{name:>12s}" for name in report))
    for k in keys:
        print(f"{k:28s}" + "".join(f"{report[name][k]!s:>12s}" for name in report))
    for name, r in report.items():
        if r["misses"] and (args.verbose_misses or name != "tuning"):
            print(f"\n{name} misses:")
            for line in r["misses"]:
                print("  " + line)
    return 0
