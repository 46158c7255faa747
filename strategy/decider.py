"""From a scene to a shot, with every fallback the loop needs.

:class:`Decider` is the ``decide(scene, budget_s) -> plan`` function the loop calls. It asks
``strategy.rules.choose_shot`` for the chosen strategy; when that fails (an exception other
than "no sling") it asks for the naive shot; when that fails too it makes :func:`default_plan`,
a 45° shot at the rightmost pig (or straight ahead). Each fallback is one log line and is
named in the plan's ``reason`` (prefixed ``fallback:``).

A plan is duck-typed like ``strategy.rules.ShotPlan``: ``method``, ``target`` (x, y) px,
``target_kind``, ``interval_deg``, ``launch_angle_deg``, ``focus`` (fx, fy), ``release``
(x, y), ``dx``, ``dy``, ``tap_ms``, ``reason``, ``decision_s``. Screen pixels, y down; angles
degrees CCW from +x in the y-up frame.
"""

from __future__ import annotations

import functools
import logging
import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

log = logging.getLogger(__name__)

STRATEGIES = ("full", "naive")

#: the launch angle of the last-resort shot (degrees): a lob that clears low structures
DEFAULT_ANGLE_DEG = 45.0


class NoSling(Exception):
    """The scene has no slingshot, so no shot can be aimed (vision's reason in the message)."""


@dataclass(frozen=True)
class FallbackPlan:
    """A shot made without the planner, in the fields of ``strategy.rules.ShotPlan``."""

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

    def __post_init__(self) -> None:
        if self.tap_ms < 0:
            raise ValueError(f"tap_ms must be >= 0, got {self.tap_ms}")
        if (self.release[0] - self.focus[0], self.release[1] - self.focus[1]) != (
            self.dx,
            self.dy,
        ):
            raise ValueError(
                f"release {self.release} - focus {self.focus} must equal (dx, dy) = "
                f"({self.dx}, {self.dy})"
            )

    def to_json(self) -> dict[str, Any]:
        return {
            "target": None if self.target is None else list(self.target),
            "target_kind": self.target_kind,
            "method": self.method,
            "interval_deg": None if self.interval_deg is None else list(self.interval_deg),
            "launch_angle_deg": self.launch_angle_deg,
            "focus": list(self.focus),
            "release": list(self.release),
            "dx": self.dx,
            "dy": self.dy,
            "tap_ms": self.tap_ms,
            "reason": self.reason,
            "decision_s": self.decision_s,
        }


def plan_at(
    release: tuple[int, int],
    focus: tuple[int, int],
    launch_angle_deg: float,
    *,
    target: tuple[float, float] | None,
    method: str,
    reason: str,
    target_kind: str | None = None,
    interval_deg: tuple[float, float] | None = None,
    tap_ms: int = 0,
    decision_s: float = 0.0,
) -> FallbackPlan:
    """A :class:`FallbackPlan` for the drag from ``focus`` to ``release`` (screen px, y down):
    ``dx, dy`` = release − focus; ``target_kind`` defaults to "pig" with a target, else
    "structure". The one place the agent's own shots (default, arc, fan, sweep) are built.

    >>> p = plan_at((10, 40), (100, 20), 12.5, target=None, method="sweep", reason="r")
    >>> p.dx, p.dy, p.target_kind
    (-90, 20, 'structure')
    """
    return FallbackPlan(
        target=target,
        target_kind=target_kind or ("pig" if target is not None else "structure"),
        method=method,
        interval_deg=interval_deg,
        launch_angle_deg=launch_angle_deg,
        focus=focus,
        release=release,
        dx=release[0] - focus[0],
        dy=release[1] - focus[1],
        tap_ms=tap_ms,
        reason=reason,
        decision_s=decision_s,
    )


def plan_from_release(sling: tuple[int, int, int, int], release: tuple[int, int],
                      **fields: Any) -> FallbackPlan:
    """:func:`plan_at` from the sling's reference point (rounded to whole px) to ``release``,
    at the launch angle of that integer release point (degrees CCW from +x, y up)."""
    from game.launch.aibirds2014 import reference_point, release_angle

    rx, ry = reference_point(sling)
    focus = (int(round(rx)), int(round(ry)))
    return plan_at(release, focus, release_angle(sling, release), **fields)


def sling_box(scene: Any) -> tuple[int, int, int, int] | None:
    """The scene's sling as a plain ``(x, y, w, h)`` tuple in screen px, or ``None``."""
    sling = getattr(scene, "sling", None)
    if sling is None:
        return None
    box = getattr(sling, "box", sling)
    return tuple(int(v) for v in box)  # type: ignore[return-value]


def default_plan(scene: Any, reason: str, angle_deg: float = DEFAULT_ANGLE_DEG) -> FallbackPlan:
    """The last-resort shot: launch angle ``angle_deg`` from the sling, no tap.

    Uses the AIBirds geometry of ``../shared/trajectory.md``: focus = reference point
    (x + 0.5w, y + 0.65w); release = focus + M·(−cos θ, sin θ) with M = 10·h (screen px, y
    down), truncated to int.

    >>> from types import SimpleNamespace as NS
    >>> p = default_plan(NS(sling=(179, 262, 18, 73), pigs=()), "test")
    >>> p.focus, p.release, p.method
    ((188, 273), (-328, 789), 'default')
    """
    box = sling_box(scene)
    if box is None:
        raise NoSling(getattr(scene, "reason", "") or "no sling in the scene")
    x, y, w, h = box
    ref = (x + 0.5 * w, y + 0.65 * w)
    rad = math.radians(angle_deg)
    m = 10 * h
    release = (int(ref[0] - m * math.cos(rad)), int(ref[1] + m * math.sin(rad)))
    focus = (int(ref[0]), int(ref[1]))
    pigs = list(getattr(scene, "pigs", ()) or ())
    target = None
    if pigs:
        pig = max(pigs, key=lambda p: getattr(p, "x", 0))
        target = (float(pig.x), float(pig.y))
    return plan_at(release, focus, angle_deg, target=target, method="default",
                   reason=f"fallback: {reason}")


def _mark_fallback(plan: Any, why: str) -> Any:
    """The plan with ``fallback: why`` in front of its reason (when it is a dataclass)."""
    try:
        return replace(plan, reason=f"fallback: {why}; {plan.reason}")
    except (TypeError, ValueError):
        return plan


class Decider:
    """``decide(scene, budget_s) -> plan`` for one strategy, with the naive/default fallbacks.

    ``choose`` defaults to ``strategy.rules.choose_shot`` (imported on first use); it is
    called as ``choose(scene, strategy=…, budget_s=…, edge=…)``. Raises :class:`NoSling`
    when the scene has no sling — the loop handles that (zoom out, retry, reuse a sling).
    """

    def __init__(
        self,
        strategy: str = "full",
        *,
        edge: int = 8,
        choose: Callable[..., Any] | None = None,
        overrun_factor: float = 1.5,
        seed: int = 0,
    ) -> None:
        if strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
        self.strategy = strategy
        self.edge = edge
        self._choose = choose
        self.overrun_factor = overrun_factor
        # one random stream for the whole round, so the naive agent's random choices vary
        # from shot to shot as the official agent's do (the planner's default reseeds per call)
        self._rng = random.Random(seed)

    def _chooser(self) -> tuple[Callable[..., Any], type[BaseException]]:
        from strategy.rules import NoShotError, choose_shot

        if self._choose is not None:
            return self._choose, NoShotError
        return functools.partial(choose_shot, rng=self._rng), NoShotError

    def __call__(self, scene: Any, budget_s: float) -> Any:
        if sling_box(scene) is None:
            raise NoSling(getattr(scene, "reason", "") or "no sling in the scene")
        try:
            choose, no_shot = self._chooser()
        except ImportError as exc:
            log.error("planner unavailable (%s); using the default shot", exc)
            return default_plan(scene, f"planner unavailable: {exc}")
        start = time.monotonic()
        try:
            plan = choose(scene, strategy=self.strategy, budget_s=budget_s, edge=self.edge)
        except no_shot as exc:
            raise NoSling(str(exc)) from exc
        except Exception as exc:  # the planner must never end the round
            log.warning(
                "planner (%s) failed: %s: %s; falling back to the naive shot",
                self.strategy, type(exc).__name__, exc,
            )
            return self._naive(scene, budget_s, f"{self.strategy} planner failed: {exc}")
        spent = time.monotonic() - start
        if self.strategy != "naive" and spent > self.overrun_factor * budget_s + 0.5:
            log.warning("planner took %.2f s of a %.2f s budget", spent, budget_s)
        return plan

    def _naive(self, scene: Any, budget_s: float, why: str) -> Any:
        choose, no_shot = self._chooser()
        try:
            plan = choose(scene, strategy="naive", budget_s=budget_s, edge=self.edge)
        except Exception as exc:  # even the naive shot failed: shoot the default lob
            log.warning("naive shot failed too (%s); using the default 45° shot", exc)
            return default_plan(scene, f"{why}; naive failed: {exc}")
        return _mark_fallback(plan, why)


#: the 2014 AIBirds server silently skips a shot unless fx, fx + dx <= 600 and fy, fy + dy >= 100
REGION_MAX_X = 600
REGION_MIN_Y = 100
#: never shorten a drag below this many px (the game's full stretch is ~0.4 scene scales)
MIN_DRAG_PX = 120


def fit_region(
    fx: int, fy: int, dx: int, dy: int, ref: tuple[float, float] | None = None
) -> tuple[int, int]:
    """The drag ``(dx, dy)`` shortened along its own direction so that the release point
    ``(fx + dx, fy + dy)`` passes the 2014 server's region check (x <= 600, y >= 100, screen px,
    y down); unchanged when it already does or when that would leave less than
    :data:`MIN_DRAG_PX`. The game clamps the stretch, so a long drag and a shortened one in
    the same direction launch alike; of the integer points near the shortened one the one whose
    angle seen from ``ref`` (the sling's exact reference point; default the focus) is closest
    to the original's is taken.

    >>> fit_region(192, 343, -536, -348)          # a -33° shot: its release is above y = 100
    (-371, -241)
    >>> fit_region(192, 343, -628, 116)           # a normal shot: unchanged
    (-628, 116)
    """
    x, y = fx + dx, fy + dy
    if x <= REGION_MAX_X and y >= REGION_MIN_Y:
        return dx, dy
    k = 1.0
    if y < REGION_MIN_Y and dy < 0:
        k = min(k, (fy - REGION_MIN_Y) / -dy)
    if x > REGION_MAX_X and dx > 0:
        k = min(k, (REGION_MAX_X - fx) / dx)
    if k <= 0 or k * math.hypot(dx, dy) < MIN_DRAG_PX:
        return dx, dy
    rx, ry = ref if ref is not None else (float(fx), float(fy))
    angle = math.atan2(y - ry, x - rx)
    best: tuple[float, int, int] | None = None
    bx, by = int(dx * k), int(dy * k)  # toward zero: stays inside the region
    for ex in range(-3, 4):
        for ey in range(-3, 4):
            cx, cy = bx + ex, by + ey
            if fx + cx > REGION_MAX_X or fy + cy < REGION_MIN_Y:
                continue
            err = abs(math.atan2(fy + cy - ry, fx + cx - rx) - angle)
            if best is None or err < best[0]:
                best = (err, cx, cy)
    return (dx, dy) if best is None else (best[1], best[2])
