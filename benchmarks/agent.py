"""agent: the acceptance benchmark — full vs naive, one attempt per level, perturbed physics.

Level sets: ``bundled`` (the simulator's own levels), ``shared`` (``../shared/levels/*.xml``)
and ``phyq`` (the 41 Phy-Q templates in ``../shared/levels/phyq/``). Every level is one job:
a fresh in-process game (:class:`protocol.local.LocalClient` over a
:class:`simulator.backend.SimulatorBackend` serving that one level, ``--perturb P`` with a
per-level seed), played by the real agent loop (:func:`agent.session.play_round`) with one
attempt. Jobs run ``--jobs`` at a time in worker processes (levels in parallel; each agent
thinks with ``--think-workers`` rollout processes).

The full policy simulates on a world from ``--world``: ``truth`` (default) — the agent's own
path, :class:`agent.observe.SeenWorld`: the server's ground truth rebuilt by
:mod:`simulator.reconstruct`; ``vision`` — vision's scene rebuilt; ``oracle`` — the server's
exact current state (:func:`strategy.physics.truth.oracle_sight`, for comparison); ``none`` —
the rule ladder alone. Reported per set, perturbation and strategy: levels won, total score,
decision time median/worst (vision + decision, per shot), peak memory (RSS of a job process
and its rollout workers), wall time; for Phy-Q the pass rate per scenario next to the
published figures (``../shared/levels/phyq/README.md``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import re
import resource
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agent.config import PlayConfig
from agent.observe import SeenWorld
from agent.session import play_round
from game.cli_support import (
    LAUNCH_MODELS,
    add_seed,
    count,
    count_or_zero,
    number_type,
    seconds,
)
from game.scene import Scene
from protocol.local import LocalClient
from simulator.backend import SimulatorBackend
from simulator.levels import bundled_level_paths
from simulator.perturb import ROBUST_SIZE, ROBUST_SPEED
from strategy.physics.sight import Sight, WorldSource
from strategy.physics.think import SAFETY_FACTOR, ThinkConfig
from strategy.physics.truth import oracle_sight
from strategy.policy import make_policy

SETS = ("bundled", "shared", "phyq")
positive = number_type(float, lo=0, lo_open=True, what="a factor")
share = number_type(float, lo=0, hi=1, what="a share")
size_share = number_type(float, lo=0, hi=0.5, what="a share")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sets", default="bundled,shared,phyq",
                        help="comma-separated level sets: bundled, shared, phyq")
    parser.add_argument("--pattern", default="*.xml", help="a glob on the level file names")
    parser.add_argument("--limit", type=count_or_zero, default=0, metavar="N",
                        help="at most N levels per set (0: all)")
    parser.add_argument("--perturb", default="0.05",
                        help="comma-separated --perturb values to serve (e.g. 0,0.05)")
    add_seed(parser, "the served perturbation and the policy")
    parser.add_argument("--strategies", default="full,naive",
                        help="comma-separated strategies to compare (full, naive)")
    parser.add_argument("--world", choices=("truth", "vision", "oracle", "none"),
                        default="truth",
                        help="where the full policy's world comes from: the server's ground "
                             "truth rebuilt (the agent's own path; default), vision rebuilt, "
                             "the server's exact state (oracle), or none (the rules alone)")
    parser.add_argument("--think-seconds", type=seconds, default=ThinkConfig.think_seconds,
                        metavar="S",
                        help="the physics policy's think budget per shot (counted rollouts)")
    parser.add_argument("--think-workers", type=count, default=1, metavar="N",
                        help="rollout processes of each agent")
    parser.add_argument("--safety-factor", type=positive, default=SAFETY_FACTOR, metavar="F",
                        help="the think budget's wall-clock safety net, in budgets (a large "
                             "value makes results independent of machine load)")
    parser.add_argument("--robust-speed", type=share, default=ROBUST_SPEED, metavar="F",
                        help="launch-speed range of the policy's perturbed worlds (±F)")
    parser.add_argument("--robust-size", type=size_share, default=ROBUST_SIZE, metavar="F",
                        help="flight-size spread of the policy's robust pass (v²/g ±F; 0: "
                             "every size nominal, the ablation)")
    parser.add_argument("--jobs", type=count, default=2, metavar="N",
                        help="levels played at once (worker processes; default 2)")
    parser.add_argument("--max-attempts", type=count, default=1, metavar="N",
                        help="losses on a level before it is left")
    parser.add_argument("--launch-model", choices=LAUNCH_MODELS, default=None,
                        help="the launch model the simulator flies birds with, told to the "
                             "agent (default: the simulator's, sciencebirds)")
    parser.add_argument("--json", action="store_true", help="one JSON line with every figure")


@dataclass(frozen=True)
class Job:
    set: str
    path: str
    index: int
    strategy: str
    perturb: float
    seed: int
    world: str
    think_seconds: float
    think_workers: int
    max_attempts: int
    robust_speed: float = 0.02
    safety_factor: float = 1.8
    launch_model: str | None = None
    robust_size: float = ROBUST_SIZE


def _shared() -> Path:
    return Path(os.environ.get("CORNERSHOT_SHARED", Path(__file__).resolve().parents[2]
                               / "shared"))


def level_paths(name: str, pattern: str) -> list[Path]:
    """The level files of set ``name`` matching ``pattern``, sorted."""
    if name == "bundled":
        paths = [Path(p) for p in bundled_level_paths()]
    elif name == "shared":
        paths = sorted((_shared() / "levels").glob("*.xml"))
    elif name == "phyq":
        paths = sorted((_shared() / "levels" / "phyq").glob("*.xml"))
    else:
        raise ValueError(f"expected a level set in {SETS}, got {name!r}")
    return sorted(p for p in paths if p.match(pattern))


def _peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return round(max(own, kids) / 1024.0, 1)


def play_job(job: Job) -> dict[str, Any]:
    """Play one level once (a worker process's task); its figures as a dict."""
    # a seed per level: the server draws level k's perturbation from (seed, k)
    backend = SimulatorBackend([job.path], perturb=job.perturb,
                               seed=job.seed * 100_003 + job.index, launch_model=job.launch_model)

    def oracle(_scene: Scene) -> Sight | None:
        return oracle_sight(backend.world, backend.width, backend.height,
                            tuple(backend.trail_px()))

    client = LocalClient(backend)
    sources: dict[str, WorldSource | None] = {
        "oracle": oracle, "truth": SeenWorld(client, truth=True),
        "vision": SeenWorld(client, truth=False), "none": None}
    think = ThinkConfig(think_seconds=job.think_seconds, think_workers=job.think_workers,
                        robust_speed=job.robust_speed, robust_size=job.robust_size,
                        safety_factor=job.safety_factor)
    policy = make_policy(job.strategy, seed=job.seed, think=think,
                         world_source=sources[job.world])
    config = PlayConfig(max_attempts=job.max_attempts, seed=job.seed,
                        launch_model=backend.launch_model.name)  # the model the sim flies
    start = time.monotonic()
    try:
        result = play_round(client, strategy=job.strategy, config=config, policy=policy)
    finally:
        policy.close()
    decisions = [r.vision_s + r.decision_s for r in result.records]
    level = result.levels[0] if result.levels else {"won": False, "score": 0}
    return {
        "set": job.set, "level": Path(job.path).stem, "strategy": job.strategy,
        "perturb": job.perturb, "won": bool(level["won"]), "score": int(level["score"]),
        "shots": len(result.records), "decisions": [round(d, 3) for d in decisions],
        "choices": [f"{r.choice}/{r.method}" for r in result.records],
        "wall_s": round(time.monotonic() - start, 1), "peak_mb": _peak_mb(),
    }


def published_rates() -> dict[str, dict[str, float]]:
    """Phy-Q's published pass rates per scenario ("1.1" → agent → rate), from the README."""
    readme = _shared() / "levels" / "phyq" / "README.md"
    if not readme.is_file():
        return {}
    lines = readme.read_text(encoding="utf-8").splitlines()
    head = next((ln for ln in lines if ln.startswith("| scenario")), None)
    if head is None:
        return {}
    names = [c.strip() for c in head.strip("|").split("|")][1:]
    out = {}
    for ln in lines:
        m = re.match(r"\|\s*(\d\.\d)\s", ln)
        if m:
            cells = [c.strip() for c in ln.strip("|").split("|")][1:]
            out[m.group(1)] = {n: float(c) for n, c in zip(names, cells)}
    return out


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    decisions = [d for r in rows for d in r["decisions"]] or [float("nan")]
    return {
        "levels": len(rows), "won": sum(r["won"] for r in rows),
        "score": sum(r["score"] for r in rows), "shots": sum(r["shots"] for r in rows),
        "median_s": round(statistics.median(decisions), 2),
        "worst_s": round(max(decisions), 2),
        "peak_mb": max((r["peak_mb"] for r in rows), default=0.0),
    }


def _scenarios(rows: list[dict[str, Any]]) -> dict[str, float]:
    by: dict[str, list[bool]] = {}
    for r in rows:
        key = ".".join(r["level"].split("_")[:2])
        by.setdefault(key, []).append(r["won"])
    return {k: round(sum(v) / len(v), 2) for k, v in sorted(by.items())}


def _jobs(args: argparse.Namespace) -> list[Job]:
    jobs = []
    perturbs = [float(p) for p in str(args.perturb).split(",") if p.strip()]
    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    for name in [s.strip() for s in args.sets.split(",") if s.strip()]:
        paths = level_paths(name, args.pattern)
        if args.limit:
            paths = paths[:args.limit]
        for i, path in enumerate(paths):
            for p in perturbs:
                for strategy in strategies:
                    jobs.append(Job(name, str(path), i, strategy, p, args.seed, args.world,
                                    args.think_seconds, args.think_workers, args.max_attempts,
                                    args.robust_speed, args.safety_factor,
                                    args.launch_model, args.robust_size))
    return jobs


def run(args: argparse.Namespace) -> int:
    jobs = _jobs(args)
    if not jobs:
        print(f"bench agent: no levels in {args.sets!r} match {args.pattern!r} (is ../shared "
              "there?)")
        return 1
    start = time.monotonic()
    load = os.getloadavg()[0]
    if args.jobs <= 1:
        rows = [play_job(j) for j in jobs]
    else:
        with ProcessPoolExecutor(args.jobs, mp_context=mp.get_context("spawn")) as pool:
            rows = list(pool.map(play_job, jobs))
    wall = time.monotonic() - start
    groups: dict[tuple[str, float, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["set"], r["perturb"], r["strategy"]), []).append(r)
    table = {f"{k[0]}|{k[1]}|{k[2]}": {**_summary(v), **(
        {"scenarios": _scenarios(v)} if k[0] == "phyq" else {})} for k, v in groups.items()}
    if args.json:
        print(json.dumps({"table": table, "rows": rows, "wall_s": round(wall, 1),
                          "load": round(load, 2)}, separators=(",", ":")))
        return 0
    _print(args, table, rows, wall, load)
    return 0


def _print(args: argparse.Namespace, table: dict[str, Any], rows: list[dict[str, Any]],
           wall: float, load: float) -> None:
    print(f"bench agent: {len(rows)} games, {args.max_attempts} attempt(s) each, think "
          f"{args.think_seconds:g} s × {args.think_workers} worker(s), {args.jobs} level(s) at "
          f"once, world {args.world}, seed {args.seed}, launch model "
          f"{args.launch_model or 'the simulator default'}; wall {wall:.0f} s, load {load:.2f} at "
          "start")
    print(f"{'set':<8} {'perturb':>7} {'strategy':<8} {'won':>7} {'score':>9} {'shots':>5} "
          f"{'median s':>8} {'worst s':>7} {'peak MB':>7}")
    for key, s in table.items():
        name, p, strategy = key.split("|")
        print(f"{name:<8} {float(p):>7.2f} {strategy:<8} {s['won']:>3}/{s['levels']:<3} "
              f"{s['score']:>9} {s['shots']:>5} {s['median_s']:>8.2f} {s['worst_s']:>7.2f} "
              f"{s['peak_mb']:>7.0f}")
    pub = published_rates()
    phyq = {k: v for k, v in table.items() if k.startswith("phyq|")}
    if phyq:
        keys = sorted({sc for v in phyq.values() for sc in v["scenarios"]})
        cols = list(phyq)
        print("Phy-Q pass rate per scenario (ours: one instance per template) vs published")
        print(f"{'scenario':<9}" + "".join(f"{c.split('|')[2] + '@' + c.split('|')[1]:>12}"
                                           for c in cols)
              + "".join(f"{n[:10]:>11}" for n in ("Human", "Bambirds", "Eagle’s Wing")))
        for sc in keys:
            ours = "".join(f"{phyq[c]['scenarios'].get(sc, float('nan')):>12.2f}" for c in cols)
            theirs = "".join(f"{pub.get(sc, {}).get(n, float('nan')):>11.3f}"
                             for n in ("Human", "Bambirds", "Eagle’s Wing"))
            print(f"{sc:<9}{ours}{theirs}")
    for r in rows:
        print(f"  {r['set']:<7} {r['level']:<34} p={r['perturb']:<5} {r['strategy']:<6} "
              f"{'WON ' if r['won'] else 'lost'} {r['score']:>7} {' '.join(r['choices'])} "
              f"[{', '.join(f'{d:.1f}' for d in r['decisions'])}] s")
