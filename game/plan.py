"""The shot plan: what the strategy hands to the agent — one drag, one tap, and why.

Frames: screen pixels (x right, **y down**) for every point; angles in degrees counter-clockwise
from +x with y up. ``launch_angle_deg`` and ``interval_deg`` are **launch** (drag) angles, not
the bird's actual flight direction (see :mod:`game.launch.aibirds2014`).

A plan is built from the sling box and an integer release point with
:meth:`ShotPlan.from_release`: the focus is the sling's reference point (truncated to whole
pixels, :func:`game.launch.aibirds2014.reference_point`), ``dx, dy`` = release − focus (the AIBirds
``cshoot`` drag) and the launch angle is the one of that integer release point.

>>> p = ShotPlan.from_release((179, 262, 18, 73), (-328, 789), target=(600.0, 400.0),
...                           method="default", reason="a 45° lob")
>>> p.focus, p.dx, p.dy, round(p.launch_angle_deg, 2), p.target_kind
((188, 273), -516, 516, 45.0, 'pig')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from game.launch.aibirds2014 import SlingBox, reference_point, release_angle

#: How a plan was made: the strategy's rules (direct, rebound, naive), the last-resort lob
#: (default) and the exploration shots of a scene the agent could not plan (arc, fan, sweep).
METHODS: tuple[str, ...] = ("direct", "rebound", "naive", "default", "arc", "fan", "sweep")
#: What a plan aims at.
TARGET_KINDS: tuple[str, ...] = ("pig", "tnt", "structure")


class PlanError(ValueError):
    """A shot plan whose fields do not fit together (the message says what was expected)."""


Path = tuple[tuple[float, float], ...]


def _path_json(points: Path) -> list[list[float]]:
    return [[round(x, 1), round(y, 1)] for x, y in points]


@dataclass(frozen=True)
class Prediction:
    """What the simulation predicts for a plan: ``pigs_killed`` of ``pigs_before``, the shot's
    ``score``, ``robust_value`` its low-quantile value over ``worlds`` simulated worlds (the
    nominal one and the perturbed ones), ``win_share`` the share of those worlds it clears the
    level in, ``rollouts`` the decision's simulated shots; ``path`` the bird's simulated flight
    and ``contacts`` where it touches something (screen px, y down)."""

    pigs_before: int
    pigs_killed: int
    score: int
    robust_value: float
    worlds: int
    win_share: float
    rollouts: int
    path: Path = ()
    contacts: Path = ()
    world: str = ""

    def __post_init__(self) -> None:
        if not 0 <= self.pigs_killed <= self.pigs_before:
            raise PlanError(f"Prediction: expected 0 <= pigs killed <= pigs before, got "
                            f"{self.pigs_killed} of {self.pigs_before}")
        if not 0.0 <= self.win_share <= 1.0 or self.worlds < 1 or self.rollouts < 0:
            raise PlanError(f"Prediction: expected a win share in [0, 1], worlds >= 1 and "
                            f"rollouts >= 0, got {self.win_share}, {self.worlds}, {self.rollouts}")

    def to_json(self) -> dict[str, Any]:
        return {"pigs_before": self.pigs_before, "pigs_killed": self.pigs_killed,
                "score": self.score, "robust_value": self.robust_value, "worlds": self.worlds,
                "win_share": self.win_share, "rollouts": self.rollouts,
                "path": _path_json(self.path), "contacts": _path_json(self.contacts),
                "world": self.world}


@dataclass(frozen=True)
class CandidateSummary:
    """One simulated candidate of a decision: how it was proposed (``kind``), its ``release``
    point (screen px) and ``tap_ms``, its predicted pigs killed and score in the nominal world,
    its ``robust_value``; the runners-up also carry their simulated ``path`` and ``contacts``."""

    kind: str
    release: tuple[int, int]
    tap_ms: int
    pigs_killed: int
    score: int
    robust_value: float
    path: Path = ()
    contacts: Path = ()

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind, "release": list(self.release),
                               "tap_ms": self.tap_ms, "pigs_killed": self.pigs_killed,
                               "score": self.score, "robust_value": self.robust_value}
        if self.path:
            out["path"] = _path_json(self.path)
            out["contacts"] = _path_json(self.contacts)
        return out


@dataclass(frozen=True)
class ShotPlan:
    """One chosen shot and why.

    ``target`` (x, y) screen px (None: no pig to aim at, e.g. a blind sweep); ``target_kind``
    pig/tnt/structure; ``method`` one of :data:`METHODS`; ``interval_deg`` the launch-angle
    interval (lo, hi) degrees the shot was chosen from, or None; ``launch_angle_deg`` the angle
    of the integer ``release`` point (absolute screen px); ``focus`` (fx, fy) the reference
    point in whole px; ``dx, dy`` = release − focus; ``tap_ms`` ms after release (0 = none);
    ``reason`` one line; ``decision_s`` the wall time of the decision; ``bird`` the bird type
    assumed; ``log`` what was tried, one line per candidate; ``sling`` the sling box the plan
    was made from (x, y, w, h px; None if not known); ``predicted`` the simulation's
    :class:`Prediction` (None: not simulated) and ``candidates`` the simulated candidates'
    :class:`CandidateSummary` (the chosen one first, then the two runners-up, then the best
    others).
    """

    target: tuple[float, float] | None
    target_kind: str
    method: str
    interval_deg: tuple[float, float] | None
    launch_angle_deg: float
    focus: tuple[int, int]
    release: tuple[int, int]
    dx: int
    dy: int
    tap_ms: int
    reason: str
    decision_s: float = 0.0
    bird: str | None = None
    log: tuple[str, ...] = ()
    sling: tuple[int, int, int, int] | None = None
    predicted: Prediction | None = None
    candidates: tuple[CandidateSummary, ...] = ()

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise PlanError(f"ShotPlan: expected a method in {METHODS}, got {self.method!r}")
        if self.target_kind not in TARGET_KINDS:
            raise PlanError(
                f"ShotPlan: expected a target kind in {TARGET_KINDS}, got {self.target_kind!r}")
        if self.interval_deg is not None and not self.interval_deg[0] <= self.interval_deg[1]:
            raise PlanError(f"ShotPlan: expected interval lo <= hi, got {self.interval_deg}")
        if not math.isfinite(self.launch_angle_deg):
            raise PlanError(f"ShotPlan: expected a finite launch angle, got "
                            f"{self.launch_angle_deg!r}")
        if (self.release[0] - self.focus[0], self.release[1] - self.focus[1]) != (self.dx, self.dy):
            raise PlanError(
                f"ShotPlan: expected dx, dy = release − focus, got {self.dx}, {self.dy} for "
                f"release {self.release} and focus {self.focus}")
        if self.tap_ms < 0:
            raise PlanError(f"ShotPlan: expected tap_ms >= 0, got {self.tap_ms}")

    @classmethod
    def from_release(
        cls,
        sling: SlingBox,
        release: tuple[int, int],
        *,
        target: tuple[float, float] | None,
        method: str,
        reason: str,
        target_kind: str | None = None,
        interval_deg: tuple[float, float] | None = None,
        tap_ms: int = 0,
        decision_s: float = 0.0,
        bird: str | None = None,
        log: tuple[str, ...] = (),
        predicted: Prediction | None = None,
        candidates: tuple[CandidateSummary, ...] = (),
    ) -> ShotPlan:
        """The plan of the drag from ``sling``'s reference point (whole px) to ``release``.

        ``target_kind`` defaults to "pig" with a target, else "structure".
        """
        rx, ry = reference_point(sling)
        focus = (int(rx), int(ry))
        release = (int(release[0]), int(release[1]))
        return cls(
            target=target,
            target_kind=target_kind or ("pig" if target is not None else "structure"),
            method=method,
            interval_deg=interval_deg,
            launch_angle_deg=release_angle(sling, release),
            focus=focus,
            release=release,
            dx=release[0] - focus[0],
            dy=release[1] - focus[1],
            tap_ms=int(tap_ms),
            reason=reason,
            decision_s=decision_s,
            bird=bird,
            log=tuple(log),
            sling=(int(sling[0]), int(sling[1]), int(sling[2]), int(sling[3])),
            predicted=predicted,
            candidates=tuple(candidates),
        )

    @property
    def planned(self) -> bool:
        """Whether the plan aims (direct, rebound, an exploration shot, or any simulated shot —
        a simulated naive-type shot was chosen on its predicted outcome) rather than falls back
        (the naive shot, the default lob)."""
        return self.predicted is not None or self.method not in ("naive", "default")

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict of every field (tuples as lists, floats rounded)."""
        return {
            "target": None if self.target is None
            else [round(self.target[0], 1), round(self.target[1], 1)],
            "target_kind": self.target_kind,
            "method": self.method,
            "interval_deg": None if self.interval_deg is None
            else [round(self.interval_deg[0], 3), round(self.interval_deg[1], 3)],
            "launch_angle_deg": round(self.launch_angle_deg, 4),
            "focus": list(self.focus),
            "release": list(self.release),
            "dx": self.dx,
            "dy": self.dy,
            "tap_ms": self.tap_ms,
            "reason": self.reason,
            "decision_s": round(self.decision_s, 4),
            "bird": self.bird,
            "log": list(self.log),
            "sling": None if self.sling is None else list(self.sling),
            "predicted": None if self.predicted is None else self.predicted.to_json(),
            "candidates": [c.to_json() for c in self.candidates],
        }
