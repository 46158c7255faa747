"""Fidelity: Phy-Q's Pig Shooter, mirrored, on the shared Phy-Q templates, next to the game.

A reference agent of ours plays each of the 41 shared Phy-Q templates
(``../shared/levels/phyq/``) with several seeds in the simulator (in process, no sockets; a
process pool over both cores) and the pass rate per scenario is printed next to the published
real-game Pig Shooter figures of ``../shared/levels/phyq/README.md``.

The agent follows Phy-Q's ``HeuristicAgents/PigShooter.py`` and its environment wrapper
(``SBEnvironment/SBEnvironmentWrapper.py``), agents only:

* perception: the exact ground truth (the sling box, the pigs' centres, the bird on the sling);
* target: a pig at random; the organisers' planner (``organisers_release_points``) gives the
  low and the high release point and one of them is taken at random (if it finds none, the
  release point (−600, 560));
* tap: red none, yellow 65–89 %, white 50–69 %, black none, blue 65–84 % of the way
  (``organisers_tap_ms``); a tap time of 0 for a non-red bird becomes the percentage itself, in
  ms (the wrapper's rule);
* the shot: ``[release.x − sling.x, sling.y − release.y]`` is turned by the wrapper into the
  absolute release point ``reference + (dx, −dy)`` with the planner's own reference point, and
  sent in the Science Birds 4-int form (the game drags from the bird to that point).

``--planner organisers`` (above) is the Pig Shooter to the letter; its constants were tuned to
the real game's ground-truth sling box, which the simulator's box does not reproduce (its aim
is then about 2.5° off: see ``docs/simulator.md``). ``--planner game`` (the default) keeps every
rule but aims with the game's own launch model (:class:`game.launch.sciencebirds.ScienceBirds`,
the exact inverse): the shot the Pig Shooter achieves in the real game, so that the pass rates
measure the simulated physics (flight, structures, damage) rather than the sling box.

One attempt per template and seed: passed when the level is won with its birds. The simulator
launches with ``--launch-model`` (default ``sciencebirds``) at ``--size`` (default 640x480,
Phy-Q's). Several seeds per template are not the published experiment (many generated tasks per
template): compare with care.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import random
import re
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from game.cli_support import UsageError, shared_path, track
from game.launch.sciencebirds import ScienceBirds, organisers_release_points, organisers_tap_ms
from protocol.backend import Shot
from protocol.gamestate import GameState
from simulator.backend import SimulatorBackend
from simulator.levels import load_level

#: Tap percentage ranges (inclusive) per bird kind, None: no tap (Pig Shooter).
TAP_RANGES: dict[str, tuple[int, int] | None] = {
    "red": None, "yellow": (65, 89), "white": (50, 69), "black": None, "blue": (65, 84)}
#: The release point Pig Shooter falls back to when its planner finds none.
FALLBACK_RELEASE = (-600, 560)
#: The planner's reference point offsets (fractions of the sling box width).
ORG_OFFSETS = (0.45, 0.35)
PUBLISHED_COLUMN = "Pig Shooter"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--levels", type=Path, default=None,
                        help="folder of Phy-Q templates (default ../shared/levels/phyq)")
    parser.add_argument("--seeds", type=int, default=5, metavar="K",
                        help="seeded attempts per template (seeds 0..K-1)")
    parser.add_argument("--jobs", type=int, default=2, metavar="N", help="worker processes")
    parser.add_argument("--launch-model", default="sciencebirds",
                        choices=("sciencebirds", "aibirds2014"),
                        help="how the simulator launches birds (default sciencebirds, as Phy-Q)")
    parser.add_argument("--size", default="640x480", metavar="WxH", help="screenshot size")
    parser.add_argument("--planner", choices=("game", "organisers"), default="game",
                        help="aim with the game's launch model (default) or the organisers' "
                             "planner to the letter")
    parser.add_argument("--sb-speed", type=float, default=None, metavar="U_S",
                        help="Science Birds launch speed at a full drag (default 10 u/s)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _shared() -> Path:
    return shared_path()


def scenario_of(path: Path) -> str:
    """``A_B_C_1.xml`` → ``A.B``."""
    parts = path.stem.split("_")
    return f"{parts[0]}.{parts[1]}"


def published(readme: Path) -> dict[str, float]:
    """Published pass rate per scenario (``A.B``) of the Pig Shooter column."""
    rows = [ln for ln in readme.read_text(encoding="utf-8").splitlines() if ln.startswith("|")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    col = header.index(PUBLISHED_COLUMN)
    out: dict[str, float] = {}
    for ln in rows[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        m = re.match(r"(\d+\.\d+)\s", cells[0] + " ")
        if m:
            out[m.group(1)] = float(cells[col])
    return out


def _scene(backend: Any) -> tuple[tuple[int, int, int, int], list, str | None]:
    """The ground truth the agent reads: sling box, pig centres (px), bird on the sling
    (kind name)."""
    view = backend.view()
    cam = view.camera
    pigs = []
    for s in view.sprites:
        if s.kind == "pig" and s.circle is not None:
            x, y = cam.to_screen([s.circle[:2]])[0]
            pigs.append((float(x), float(y)))
    bird = view.bird_on_sling[0] if view.bird_on_sling else None
    assert view.sling_box is not None
    return view.sling_box, pigs, bird


def _game_shot(rng: random.Random, model: ScienceBirds, sling: tuple[int, int, int, int],
               pigs: list, bird: str | None) -> Shot:
    """Pig Shooter's rules, aimed with the game's launch model (the absolute release point)."""
    target = pigs[rng.randint(0, len(pigs) - 1)]
    aims = model.aim(sling, target)
    if not aims:
        return Shot(None, None, *FALLBACK_RELEASE, 0, 0)
    aim = aims[0] if len(aims) == 1 else (aims[1] if rng.randint(0, 1) == 0 else aims[0])
    taps = TAP_RANGES.get(bird or "red")
    pct = 0 if taps is None else taps[0] + rng.randint(0, taps[1] - taps[0])
    tap = model.tap_ms(sling, aim.release, target, pct) if pct else 0
    return Shot(None, None, aim.release[0], aim.release[1], 0, tap)


def _shot(rng: random.Random, sling: tuple[int, int, int, int], pigs: list,
          bird: str | None) -> Shot:
    """Pig Shooter's shot for one scene, to the letter (see the module docstring)."""
    target = pigs[rng.randint(0, len(pigs) - 1)]
    pts = organisers_release_points(sling, target)
    if not pts:
        release = FALLBACK_RELEASE
    elif len(pts) == 1:
        release = pts[0]
    else:
        release = pts[1] if rng.randint(0, 1) == 0 else pts[0]
    taps = TAP_RANGES.get(bird or "red")
    pct = 0 if taps is None else taps[0] + rng.randint(0, taps[1] - taps[0])
    tap = organisers_tap_ms(sling, release, target, pct) if pct else 0
    if tap == 0 and bird not in (None, "red", "black") and taps is not None:
        tap = pct   # the wrapper's rule: a zero tap time becomes the percentage, in ms
    dx, dy = release[0] - sling[0], sling[1] - release[1]
    ref = (int(sling[0] + ORG_OFFSETS[0] * sling[2]), int(sling[1] + ORG_OFFSETS[1] * sling[2]))
    return Shot(None, None, int(ref[0] + dx), int(ref[1] - dy), 0, max(0, int(tap)))


def play(job: tuple[str, int, str, int, int, str, float | None]) -> dict[str, Any]:
    """One attempt: (level path, seed, launch model, width, height, planner, SB speed) → the
    outcome."""
    path, seed, model, width, height, planner, speed = job
    level = load_level(path)
    launch: str | ScienceBirds = model
    if model == "sciencebirds" and speed is not None:
        launch = ScienceBirds(speed=speed)
    backend = SimulatorBackend([level], width=width, height=height, launch_model=launch)
    aim_model = ScienceBirds(px_per_unit=backend.camera().ppu,
                             speed=speed if speed is not None else ScienceBirds().speed)
    rng = random.Random(seed)
    shots = 0
    while backend.state() == GameState.PLAYING and backend.world.birds_waiting:
        sling, pigs, bird = _scene(backend)
        if not pigs:
            break
        if planner == "game":
            backend.shoot(_game_shot(rng, aim_model, sling, pigs, bird))
        else:
            backend.shoot(_shot(rng, sling, pigs, bird))
        shots += 1
    return {"level": Path(path).name, "scenario": scenario_of(Path(path)), "seed": seed,
            "won": backend.state() == GameState.WON, "shots": shots,
            "pigs_left": backend.world.pigs_left}


def run(args: argparse.Namespace) -> int:
    folder = args.levels or _shared() / "levels" / "phyq"
    files = sorted(folder.glob("*_*_*_*.xml"))
    if not files:
        raise UsageError(f"--levels: no Phy-Q templates in {folder}",
                         "expected A_B_C_D.xml files; set $CORNERSHOT_SHARED")
    width, height = (int(v) for v in args.size.lower().split("x"))
    jobs = [(str(f), seed, args.launch_model, width, height, args.planner, args.sb_speed)
            for f in files for seed in range(args.seeds)]
    t0 = time.perf_counter()
    if args.jobs > 1:
        with multiprocessing.Pool(args.jobs) as pool:  # imap: in order, as map, with a bar
            results = list(track(pool.imap(play, jobs, chunksize=1), total=len(jobs),
                                 desc="fidelity", unit="attempt"))
    else:
        results = [play(j) for j in track(jobs, desc="fidelity", unit="attempt")]
    wall = time.perf_counter() - t0
    readme = folder / "README.md"
    paper = published(readme) if readme.is_file() else {}
    by: dict[str, list[bool]] = defaultdict(list)
    for r in results:
        by[r["scenario"]].append(r["won"])
    rows: list[dict[str, Any]] = []
    for sc in sorted(by, key=lambda s: tuple(int(p) for p in s.split("."))):
        ours = sum(by[sc]) / len(by[sc])
        ref = paper.get(sc)
        rows.append({"scenario": sc, "attempts": len(by[sc]), "ours": round(ours, 3),
                     "published": ref, "diff": None if ref is None else round(ours - ref, 3)})
    mean = sum(r["ours"] for r in rows) / len(rows)
    pmean = [r["published"] for r in rows if r["published"] is not None]
    summary: dict[str, Any] = {"launch_model": args.launch_model, "planner": args.planner,
               "sb_speed": args.sb_speed, "size": f"{width}x{height}",
               "templates": len(files), "seeds": args.seeds, "wall_s": round(wall, 1),
               "scenarios": rows, "mean_ours": round(mean, 3),
               "mean_published": round(sum(pmean) / len(pmean), 3) if pmean else None,
               "within_0.1": sum(1 for r in rows
                                 if r["diff"] is not None and abs(r["diff"]) <= 0.1),
               "levels": {f.name: sum(r["won"] for r in results if r["level"] == f.name)
                          for f in files}}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"Pig Shooter mirror ({args.planner} planner), {len(files)} templates × "
          f"{args.seeds} seeds, {args.launch_model} launch, {width}x{height}, {wall:.0f} s")
    print(f"{'scenario':<10} {'ours':>6} {'published':>10} {'diff':>7}")
    for r in rows:
        pub = "—" if r["published"] is None else f"{r['published']:.3f}"
        diff = "" if r["diff"] is None else f"{r['diff']:+.3f}"
        print(f"{r['scenario']:<10} {r['ours']:>6.3f} {pub:>10} {diff:>7}")
    print(f"mean       {mean:>6.3f} {summary['mean_published'] or 0:>10.3f}; "
          f"{summary['within_0.1']}/{len(rows)} scenarios within ±0.1")
    return 0
