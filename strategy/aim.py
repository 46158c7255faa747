"""One decision's fixed inputs — sling box, launch model, bird, start time — and its log.

Every candidate generator of the rule ladder gets an :class:`Aim` and turns a target and an
integer release point (screen px, y down) into a :class:`game.plan.ShotPlan` with
:meth:`Aim.plan`, which stamps the decision time and the log of everything tried so far.

>>> from game.launch import get_model
>>> from strategy.targets import Target
>>> aim = Aim((179, 262, 18, 73), get_model("aibirds2014"), "red")
>>> aim.note("tried something")
>>> p = aim.plan(Target(560.0, 330.0, 8.0, "pig"), "direct", (-537, 356), "because")
>>> p.focus, (p.dx, p.dy), p.log, p.bird
((188, 273), (-725, 83), ('tried something',), 'red')
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from game.launch.aibirds2014 import SlingBox, scene_scale
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from strategy.targets import Target


@dataclass
class Aim:
    """``sling`` box (x, y, w, h) px; ``model`` the (maybe calibrated) launch model of the game
    being played (:mod:`game.launch`: every shot is aimed and flown with it); ``bird``
    the bird on the sling (None: unknown); ``t0`` the decision's start (``time.monotonic()``);
    ``log`` one line per candidate tried."""

    sling: SlingBox
    model: LaunchModel
    bird: str | None
    t0: float = field(default_factory=time.monotonic)
    log: list[str] = field(default_factory=list)

    @property
    def scale(self) -> float:
        """The scene scale: px per launch-model unit (w + h of the sling box)."""
        return scene_scale(self.sling)

    def note(self, line: str) -> None:
        self.log.append(line)

    def plan(
        self,
        target: Target,
        method: str,
        release: tuple[int, int],
        reason: str,
        *,
        tap_ms: int = 0,
        interval: tuple[float, float] | None = None,
    ) -> ShotPlan:
        """The plan of the drag to ``release`` aimed at ``target``; ``interval`` launch degrees."""
        return ShotPlan.from_release(
            self.sling, release, target=target.point, target_kind=target.kind, method=method,
            reason=reason, interval_deg=interval, tap_ms=tap_ms,
            decision_s=time.monotonic() - self.t0, bird=self.bird, log=tuple(self.log),
        )
