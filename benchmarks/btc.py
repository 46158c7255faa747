"""Behind-The-Corner scenes: the paper's experiment (Section 4) with the rebound planner.

``cornershot bench btc [--scenes DIR] [--edges 6,8,10,12] [--out DIR]`` runs the ten scenes of
``scenes.json`` with their parameters at each edge length, in three modes — the qualitative
search as the paper describes it (``paper``: hull of low and high parabolas, launch interval =
the angles reaching the first bounce), the improved qualitative search alone
(``qualitative``) and with numeric refinement (``refined``) — and, as the baseline
measured in the same run, a brute-force numeric scan of every launch angle at 0.05° with the
same flight model (``scan``). Per scene, edge and mode: precision and recall against
``possible_intervals_deg`` (definitions in the scenes' README), solved (a returned interval
overlaps the truth), wall time, set-up time, expansions, expansions to the first solution and
µs per expansion. Writes ``btc.json``, ``btc.md`` and ``btc.png`` (Figures 6–7 style) to
``--out``. "P / R vs model" scores the same intervals against the scan (the flight model's own
truth): it separates what the search loses from what the physics model gets wrong about the game.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from game.cli_support import UsageError, add_alias, output_dir_type, shared_path, track

# The game model of these scenes is the planner's default (planner.defaults: the launch speed
# follows the AIBirds table, the scenes' velocity being that of table speed 2.763, each run of
# hits keeps its 0.5° core).
from planner.defaults import CORE_DEG, MAX_EXPANSIONS, SPEED_REF
from planner.flight import PixelScene
from planner.rebound import SearchParams, plan_rebounds
from planner.refine import fly_fan_profiled, robust_core, runs_to_intervals, target_mask
from planner.zones import load_representation

#: published figure for the authors' implementation on the same scenes (scenes' README)
REFERENCE_US_PER_EXPANSION = 230.0


def _default_scenes() -> Path:
    return shared_path() / "btc"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=Path, default=_default_scenes(),
                        help="folder with scenes.json and the scene PNGs (default ../shared/btc)")
    parser.add_argument("--edges", default="6,8,10,12", metavar="LIST",
                        help="zone edge lengths in px, comma-separated")
    parser.add_argument("--out", type=output_dir_type, default="btc-bench", metavar="DIR",
                        help="output folder for btc.json, btc.md and btc.png")
    parser.add_argument("--max-expansions", type=int, default=MAX_EXPANSIONS,
                        help=f"work bound of the search (default {MAX_EXPANSIONS})")
    parser.add_argument("--modes", default="paper,qualitative,refined",
                        help="comma-separated: paper (qualitative, the paper's hull of low and "
                             "high parabolas and the authors' launch-interval extraction), "
                             "qualitative (split parabolas, constraints propagated back), "
                             "refined (qualitative + numeric refinement)")
    parser.add_argument("--no-refine", action="store_true", help="only the qualitative mode")
    parser.add_argument("--no-scan", action="store_true", help="skip the numeric-scan baseline")
    parser.add_argument("--levels", dest="only", default="", metavar="NAMES",
                        help="comma-separated scene names, e.g. BTC-4 (default: all ten)")
    add_alias(parser, "--only", "--levels", dest="only")
    parser.add_argument("--speed-ref", type=float, default=SPEED_REF,
                        help="refined and scan modes: the launch speed follows the AIBirds "
                             "table, the scene's velocity being that of table speed SPEED_REF "
                             f"(default {SPEED_REF}, the planner's; 0 = every angle at the "
                             "scene's velocity, the paper's model)")
    parser.add_argument("--core", type=float, default=CORE_DEG,
                        help="refined and scan modes: keep an angle only if the angles this "
                             f"many degrees either side hit too (default {CORE_DEG}, the "
                             "planner's)")


def merge(intervals) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for lo, hi in sorted((float(a), float(b)) for a, b in intervals if b > a):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(a, b) for a, b in out]


def precision_recall(found, truth) -> tuple[float, float, bool]:
    """(precision, recall, solved) of ``found`` against ``truth`` intervals (deg), both merged
    first: precision = share of the found degrees inside the truth, recall = share of the truth
    covered; solved = they overlap at all.

    >>> precision_recall([(0, 2)], [(1, 3)])
    (0.5, 0.5, True)
    >>> precision_recall([], [(1, 3)])
    (0.0, 0.0, False)
    """
    f, t = merge(found), merge(truth)
    tot = sum(b - a for a, b in f)
    tt = sum(b - a for a, b in t)
    ov = sum(max(0.0, min(b, d) - max(a, c)) for a, b in f for c, d in t)
    return (ov / tot if tot > 0 else 0.0, ov / tt if tt > 0 else 0.0, ov > 0)


def shot_in_truth(found, truth) -> bool:
    """Whether the shot the strategy would take — the centre of the widest found interval
    (``strategy.rules``'s choice) — lies inside a truth interval (degrees).

    >>> shot_in_truth([(0, 1), (10, 14)], [(11, 13)])
    True
    >>> shot_in_truth([(0, 4), (10, 11)], [(10, 11)])
    False
    """
    f = merge(found)
    if not f:
        return False
    lo, hi = max(f, key=lambda iv: iv[1] - iv[0])
    centre = 0.5 * (lo + hi)
    return any(a <= centre <= b for a, b in merge(truth))


def scan_baseline(rep, scene: dict, step_deg: float = 0.05, *, speed_ref: float | None = None,
                  core_deg: float | None = None) -> tuple[list, float, int]:
    """Every launch angle in [−89°, 89°] at ``step_deg``, flown numerically (the planner's
    flight model: bird disc, robust core, speed profile — the same rules as the refinement):
    (intervals, seconds, angles flown)."""
    t0 = time.monotonic()
    ps = PixelScene.from_representation(rep)
    mask = target_mask(ps, scene["target"], 9)
    ks = np.arange(int(np.ceil(-89 / step_deg)), int(np.floor(89 / step_deg)) + 1)
    ang = ks * step_deg
    hit = fly_fan_profiled(ps, scene["origin"], ang, scene["velocity"], scene["gravity"],
                           scene["restitution"], scene["friction"], mask, speed_ref=speed_ref)
    core = CORE_DEG if core_deg is None else core_deg
    hit = robust_core(hit, int(round(core / step_deg)))
    iv = runs_to_intervals(ang, hit, step_deg, 0.15)
    return iv, time.monotonic() - t0, int(ang.size)


def run(args: argparse.Namespace) -> int:
    cfg_path = args.scenes / "scenes.json"
    if not cfg_path.is_file():
        raise UsageError(f"--scenes: no scenes.json in {args.scenes}",
                         "expected the BTC scenes folder, e.g. ../shared/btc; set "
                         "$CORNERSHOT_SHARED")
    cfg = json.loads(cfg_path.read_text())
    scenes = cfg["scenes"]
    if args.only:
        keep = set(args.only.split(","))
        scenes = [s for s in scenes if s["name"] in keep]
    edges = [int(e) for e in args.edges.split(",") if e.strip()]
    modes = [m for m in args.modes.split(",") if m]
    if args.no_refine:
        modes = ["qualitative"]
    speed_ref = args.speed_ref if args.speed_ref and args.speed_ref > 0 else None
    game = SearchParams(speed_ref=speed_ref, core_deg=args.core)
    rows = []
    for s in track(scenes, desc="btc", unit="scene"):
        rep = load_representation(args.scenes / s["image"])
        truth = s["possible_intervals_deg"]
        model_truth = None
        if not args.no_scan:
            iv, secs, n_scan = scan_baseline(rep, s, speed_ref=speed_ref, core_deg=args.core)
            model_truth = iv
            p, r, ok = precision_recall(iv, truth)
            rows.append(dict(scene=s["name"], edge=0, mode="scan", precision=p, recall=r,
                             solved=ok, shot_hit=shot_in_truth(iv, truth), seconds=secs,
                             setup_seconds=0.0, refine_seconds=secs,
                             expansions=0, first_solution=None, us_per_expansion=None,
                             refine_angles=n_scan, stop="-",
                             model_precision=1.0, model_recall=1.0, intervals=iv))
        for e in edges:
            for mode in modes:
                params = SearchParams(split_branches=False, backpropagate=False) \
                    if mode == "paper" else game
                res = plan_rebounds(rep, s["origin"], s["target"], s["velocity"], s["gravity"],
                                    s["restitution"], s["friction"], edge=e,
                                    max_expansions=args.max_expansions,
                                    refine=(mode == "refined"), params=params)
                p, r, ok = precision_recall(res.intervals, truth)
                mp, mr = (precision_recall(res.intervals, model_truth)[:2]
                          if model_truth is not None else (None, None))
                search_s = res.seconds - res.setup_seconds - res.refine_seconds
                rows.append(dict(
                    scene=s["name"], edge=e, mode=mode, precision=p, recall=r, solved=ok,
                    shot_hit=shot_in_truth(res.intervals, truth),
                    seconds=res.seconds, setup_seconds=res.setup_seconds,
                    refine_seconds=res.refine_seconds, expansions=res.expansions,
                    first_solution=res.first_solution_expansions,
                    refine_angles=res.refine_angles, stop=res.stop,
                    model_precision=mp, model_recall=mr,
                    us_per_expansion=(1e6 * search_s / res.expansions) if res.expansions
                    else None,
                    intervals=[list(iv) for iv in res.intervals]))
                print(f"{s['name']:7s} e={e:2d} {mode:11s} P={p:.2f} R={r:.2f} "
                      f"{'solved' if ok else '------'} {res.seconds:.2f}s "
                      f"exp={res.expansions} ({res.stop}) first={res.first_solution_expansions} "
                      f"angles={res.refine_angles}", flush=True)
    summary = summarise(rows, edges, modes, len(scenes), not args.no_scan)
    args.out.mkdir(parents=True, exist_ok=True)
    machine = machine_description()
    (args.out / "btc.json").write_text(json.dumps(
        {"machine": machine, "max_expansions": args.max_expansions, "rows": rows,
         "summary": summary}, indent=1))
    md = markdown(rows, summary, machine, args.max_expansions)
    (args.out / "btc.md").write_text(md)
    draw_figure(rows, edges, modes, [s["name"] for s in scenes], args.out / "btc.png")
    print(md)
    print(f"wrote {args.out / 'btc.json'}, btc.md, btc.png")
    return 0


def summarise(rows, edges, modes, n_scenes, with_scan) -> list[dict]:
    out = []
    keys = [(e, m) for e in edges for m in modes]
    if with_scan:
        keys = [(0, "scan")] + keys
    for e, m in keys:
        sel = [r for r in rows if r["edge"] == e and r["mode"] == m]
        if not sel:
            continue
        solved = [r for r in sel if r["solved"]]
        us = [r["us_per_expansion"] for r in sel if r["us_per_expansion"]]
        firsts = [r["first_solution"] for r in sel if r["first_solution"] is not None]
        out.append(dict(
            edge=e, mode=m, solved=len(solved), scenes=len(sel),
            shots_in_truth=sum(1 for r in sel if r["shot_hit"]),
            mean_precision_solved=(sum(r["precision"] for r in solved) / len(solved))
            if solved else 0.0,
            mean_recall=sum(r["recall"] for r in sel) / len(sel),
            seconds_per_scene=sum(r["seconds"] for r in sel) / len(sel),
            max_seconds=max(r["seconds"] for r in sel),
            setup_seconds=sum(r["setup_seconds"] for r in sel) / len(sel),
            us_per_expansion=(sum(us) / len(us)) if us else None,
            mean_expansions=sum(r["expansions"] for r in sel) / len(sel),
            mean_first_solution=(sum(firsts) / len(firsts)) if firsts else None,
            mean_refine_angles=sum(r["refine_angles"] for r in sel) / len(sel),
            max_refine_angles=max(r["refine_angles"] for r in sel),
            stops={k: sum(1 for r in sel if r["stop"] == k)
                   for k in dict.fromkeys(r["stop"] for r in sel)},
            model_precision=_mean([r["model_precision"] for r in sel
                                   if r["model_precision"] is not None and r["intervals"]]),
            model_recall=_mean([r["model_recall"] for r in sel if r["model_recall"] is not None]),
        ))
    return out


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def machine_description() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{os.cpu_count()} cores ({cpu}), {platform.system()} {platform.machine()}, "
            f"CPython {platform.python_version()}")


def _stops(stops: dict[str, int]) -> str:
    """'9 patience, 1 max_expansions' (the search's stop reasons over the scenes)."""
    return ", ".join(f"{n} {k}" for k, n in stops.items() if k != "-") or "–"


def markdown(rows, summary, machine, max_exp) -> str:
    lines = [f"Machine: {machine}; max {max_exp} expansions per run.", "",
             "| edge | mode | solved | mean P (solved) | mean R | shot in truth | P / R vs model "
             "| s/scene (max) | setup s | µs/expansion | expansions | stopped by "
             "| 1st solution at | angles flown (max) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        us = f"{s['us_per_expansion']:.0f}" if s["us_per_expansion"] else "–"
        fs = f"{s['mean_first_solution']:.0f}" if s["mean_first_solution"] else "–"
        mpr = (f"{s['model_precision']:.2f} / {s['model_recall']:.2f}"
               if s["model_precision"] is not None and s["model_recall"] is not None else "–")
        lines.append(
            f"| {s['edge'] or '–'} | {s['mode']} | {s['solved']}/{s['scenes']} | "
            f"{s['mean_precision_solved']:.2f} | {s['mean_recall']:.2f} | "
            f"{s['shots_in_truth']}/{s['scenes']} | {mpr} | "
            f"{s['seconds_per_scene']:.2f} ({s['max_seconds']:.2f}) | {s['setup_seconds']:.3f} | "
            f"{us} | {s['mean_expansions']:.0f} | {_stops(s['stops'])} | {fs} | "
            f"{s['mean_refine_angles']:.0f} ({s['max_refine_angles']}) |")
    lines += ["", "Per scene (P / R, seconds):", "",
              "| scene | " + " | ".join(f"{s['mode']} e={s['edge']}" for s in summary) + " |",
              "|---|" + "---|" * len(summary)]
    for name in dict.fromkeys(r["scene"] for r in rows):
        cells = []
        for s in summary:
            r = next((r for r in rows if r["scene"] == name and r["edge"] == s["edge"]
                      and r["mode"] == s["mode"]), None)
            cells.append("–" if r is None else
                         f"{r['precision']:.2f} / {r['recall']:.2f}, {r['seconds']:.2f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def draw_figure(rows, edges, modes, names, path: Path) -> None:
    """Figures 6–7 of the paper as grouped bars: share solved per edge length (per mode), and
    precision and recall per scene and edge length (refined mode, qualitative if absent)."""
    colours = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
               (140, 86, 75)]
    w, ph = 1000, 230
    img = Image.new("RGB", (w, 3 * ph + 40), "white")
    d = ImageDraw.Draw(img)
    main_mode = "refined" if "refined" in modes else modes[0]

    def axes(y0, title):
        d.text((10, y0 + 4), title, fill="black")
        x0, x1, yb, yt = 60, w - 20, y0 + ph - 30, y0 + 25
        d.line([(x0, yb), (x1, yb)], fill="black")
        d.line([(x0, yb), (x0, yt)], fill="black")
        for f in (0.0, 0.5, 1.0):
            yy = yb - f * (yb - yt)
            d.line([(x0 - 4, yy), (x0, yy)], fill="black")
            d.text((x0 - 30, yy - 6), f"{f:.1f}", fill="black")
        return x0, x1, yb, yt

    # (a) share of scenes solved per edge length and mode (Fig. 6)
    x0, x1, yb, yt = axes(0, "Scenes solved (at least one interval overlapping the truth) "
                             "per edge length")
    groups = edges
    gw = (x1 - x0) / max(1, len(groups))
    for gi, e in enumerate(groups):
        for mi, m in enumerate(modes):
            sel = [r for r in rows if r["edge"] == e and r["mode"] == m]
            if not sel:
                continue
            v = sum(r["solved"] for r in sel) / len(sel)
            bw = gw * 0.8 / len(modes)
            bx = x0 + gi * gw + gw * 0.1 + mi * bw
            d.rectangle([bx, yb - v * (yb - yt), bx + bw - 2, yb], fill=colours[mi % 6])
        d.text((x0 + gi * gw + gw / 2 - 15, yb + 6), f"e={e}", fill="black")
    for mi, m in enumerate(modes):
        d.rectangle([w - 200, 8 + mi * 14, w - 190, 18 + mi * 14], fill=colours[mi % 6])
        d.text((w - 185, 6 + mi * 14), m, fill="black")
    # (b), (c) precision and recall per scene, bars per edge (Fig. 7b, 7c)
    for pi, key in enumerate(("precision", "recall")):
        x0, x1, yb, yt = axes((pi + 1) * ph + 20, f"{key.capitalize()} per scene "
                              f"({main_mode} mode), bars: edge lengths "
                              + ", ".join(str(e) for e in edges) + " (scan baseline grey)")
        gw = (x1 - x0) / max(1, len(names))
        series = [(0, "scan", (170, 170, 170))] + [(e, main_mode, colours[i % 6])
                                                   for i, e in enumerate(edges)]
        bw = gw * 0.85 / len(series)
        for si, (e, _, col) in enumerate(series):
            ly = (pi + 1) * ph + 28 + si * 12
            d.rectangle([w - 120, ly, w - 112, ly + 8], fill=col)
            d.text((w - 106, ly - 2), "scan" if e == 0 else f"e={e}", fill="black")
        for ni, name in enumerate(names):
            for si, (e, m, col) in enumerate(series):
                r = next((r for r in rows if r["scene"] == name and r["edge"] == e
                          and r["mode"] == m), None)
                if r is None:
                    continue
                v = r[key]
                bx = x0 + ni * gw + gw * 0.07 + si * bw
                d.rectangle([bx, yb - v * (yb - yt), bx + bw - 1, yb], fill=col)
            d.text((x0 + ni * gw + gw / 2 - 18, yb + 6), name, fill="black")
    img.save(path)
