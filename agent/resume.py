"""What an earlier run in the same records folder tells the policy: the shots it already tried.

Levels replay identically (the same scene at the start of every attempt), so a resumed run
that forgot what it tried would fire the same missed shots again. :func:`remember_tried` feeds
the earlier run's shot records into the policy's scene memory (:mod:`strategy.memory`, through
its public API: ``key``, ``used`` and each entry's ``outcome``), exactly as if this run had
made them:

- the scene of a record is its level and pig centres (``scene.pigs``, screen px), the same
  signature the policy computes from vision (:func:`strategy.memory.scene_signature`);
- the shot is the record's plan (drag, tap, launch angle, bird: what :func:`plan_key` and the
  miss checks compare);
- its outcome: WON a hit, LOST a miss; a shot after which the level went on is a hit when the
  attempt's next shot saw fewer pigs, else a miss; a shot whose outcome was never seen (the
  run was killed, the connection dropped) stays unknown and bans nothing.

The levels' results (won, losses, attempts) are :meth:`agent.levels.LevelChooser.restore`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from game.plan import PlanError, ShotPlan
from game.scene import Pig, Scene, SceneError, Sling
from strategy.memory import ShotMemory, scene_signature


def _scene(rec: Mapping[str, Any]) -> Scene:
    """The part of a record's scene a signature needs: its pig centres (and its sling)."""
    summary = rec.get("scene") or {}
    box = summary.get("sling")
    sling = Sling(*box) if box else None
    pigs = tuple(Pig(float(x), float(y), 1.0) for x, y in summary.get("pigs", []))
    return Scene(0, 0, sling, "", pigs=pigs)


def _plan(rec: Mapping[str, Any]) -> ShotPlan:
    """The record's shot as a plan (screen px, launch degrees)."""
    target = rec.get("target")
    interval = rec.get("interval_deg")
    detail = rec.get("plan_detail") or {}
    return ShotPlan(
        target=None if target is None else (float(target[0]), float(target[1])),
        target_kind=str(rec.get("target_kind") or "pig"), method=str(rec["method"]),
        interval_deg=None if interval is None else (float(interval[0]), float(interval[1])),
        launch_angle_deg=float(rec["launch_angle_deg"]),
        focus=(int(rec["focus"][0]), int(rec["focus"][1])),
        release=(int(rec["release"][0]), int(rec["release"][1])),
        dx=int(rec["dx"]), dy=int(rec["dy"]), tap_ms=int(rec["tap_ms"]),
        reason=str(rec.get("reason", "")),
        bird=detail.get("bird", (rec.get("scene") or {}).get("bird_on_sling")))


def _outcome(rec: Mapping[str, Any], after: Mapping[str, Any] | None) -> str | None:
    """"hit", "miss" or None (not seen) for the shot of ``rec``; ``after`` the next record."""
    state = rec.get("state_after")
    if state == "WON":
        return "hit"
    if state == "LOST":
        return "miss"
    if state != "PLAYING" or after is None:
        return None
    same = (after.get("level"), after.get("attempt")) == (rec.get("level"), rec.get("attempt"))
    if not same or after.get("shot_in_attempt") != rec.get("shot_in_attempt", 0) + 1:
        return None
    before = len((rec.get("scene") or {}).get("pigs", []))
    now = len((after.get("scene") or {}).get("pigs", []))
    return "hit" if now < before else "miss"


def remember_tried(memory: ShotMemory, records: Sequence[Mapping[str, Any]]) -> int:
    """Put every logged shot with a scene into ``memory`` with its outcome (see the module
    docstring); the number of shots whose outcome is known (hits and misses). A record too
    old or too damaged to rebuild is skipped."""
    known = 0
    for i, rec in enumerate(records):
        try:
            scene, plan = _scene(rec), _plan(rec)
            level = int(rec["level"])
        except (KeyError, TypeError, ValueError, IndexError, PlanError, SceneError):
            continue
        sig = memory.key(scene_signature(level, scene))
        tried = memory.used(sig, plan, str(rec.get("choice", "quick")))
        tried.outcome = _outcome(rec, records[i + 1] if i + 1 < len(records) else None)
        known += tried.outcome is not None
    return known
