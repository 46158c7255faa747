"""Which shot to take on a scene: the quick plan, or — with a memory — what experience says.

:class:`ShotChooser` wraps the ``decide(scene, budget_s) -> plan`` function. Without a
:class:`~strategy.memory.ShotMemory` it just decides (with the default shot when ``decide``
fails). With one it goes down this list and takes the first plan that has not missed on this
scene (see :mod:`strategy.memory` for why):

1. ``remembered`` — a plan that made progress here before;
2. ``quick`` (or ``cached``: the quick plan of an earlier visit) — if it aims (direct/rebound);
3. ``deep`` — the decide function again with the deep budget, once per scene;
4. the ideas, each worked out once per scene, in order: ``arc`` (the model's plain arcs),
   ``fan`` (numeric fan search), ``sweep`` (coarse-to-fine launch angles, skipping angles
   within 1° of a miss);
5. the quick plan even if it is only the naive shot; else ``explore`` (a random naive shot).

:meth:`ShotChooser.booked` records each shot's outcome: WON is a hit, LOST a miss, and when the
level goes on the next scene tells (fewer pigs: a hit).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from protocol.gamestate import GameState
from strategy.decider import NoSling, default_plan
from strategy.memory import ShotMemory, Tried, scene_signature

Decide = Callable[[Any, float], Any]
Ideas = Callable[[Any, float], list[Any]]


def planned(plan: Any) -> bool:
    """Whether a plan aims (direct, rebound, …) rather than falls back (naive, default)."""
    return str(getattr(plan, "method", "")) not in ("naive", "default")


@dataclass
class Chosen:
    """A chosen plan, how it was chosen, and its entry in the memory (None without one)."""

    plan: Any
    choice: str
    level: int
    attempt: int
    n_pigs: int
    tried: Tried | None = None


def _no_event(name: str, message: str, severity: int = logging.WARNING, **fields: Any) -> None:
    logging.getLogger(__name__).log(severity, "%s", message)


class ShotChooser:
    """See the module docstring. ``deep_allowed(deep_budget_s)`` says whether the round has
    time for a deep think or an idea search; ``event(name, message, severity, **fields)`` logs
    one line per event (the loop's event log)."""

    def __init__(
        self,
        decide: Decide,
        *,
        memory: ShotMemory | None = None,
        ideas: Sequence[tuple[str, Ideas | None]] = (),
        explore: Decide | None = None,
        deep_budget_s: float = 5.0,
        deep_allowed: Callable[[float], bool] = lambda budget: True,
        event: Callable[..., None] = _no_event,
    ) -> None:
        self.decide = decide
        self.memory = memory
        self.ideas = [(name, source) for name, source in ideas if source is not None]
        self.explore = explore
        self.deep_budget_s = deep_budget_s
        self.deep_allowed = deep_allowed
        self.event = event
        self._pending: Chosen | None = None

    # --- outcomes ---------------------------------------------------------------------------
    def booked(self, chosen: Chosen, state_after: GameState) -> None:
        """Record the outcome of the shot made with ``chosen``."""
        if chosen.tried is None:
            return
        if state_after == GameState.WON:
            chosen.tried.outcome = "hit"
        elif state_after == GameState.LOST:
            chosen.tried.outcome = "miss"
        else:  # known at the next look: did a pig die?
            self._pending = chosen

    def _resolve(self, level: int, attempt: int, scene: Any) -> None:
        pending, self._pending = self._pending, None
        if pending is None or pending.tried is None:
            return
        if (pending.level, pending.attempt) == (level, attempt):
            n_now = len(getattr(scene, "pigs", ()) or ())
            pending.tried.outcome = "hit" if n_now < pending.n_pigs else "miss"

    # --- choosing ---------------------------------------------------------------------------
    def _decide(self, decide: Decide, scene: Any, budget: float, level: int,
                fallbacks: list[str]) -> Any:
        try:
            return decide(scene, budget)
        except NoSling as exc:  # cannot happen with a sling, but a decide() may disagree
            fallbacks.append("default shot")
            return default_plan(scene, f"decide found no sling: {exc}")
        except Exception as exc:  # the decide function must never end the round
            self.event(
                "decide_failed",
                f"level {level}: decide failed ({type(exc).__name__}: {exc}); default shot",
                level=level,
            )
            fallbacks.append("default shot")
            return default_plan(scene, f"decide failed: {exc}")

    def choose(self, level: int, attempt: int, scene: Any, budget: float,
               fallbacks: list[str]) -> Chosen:
        """The plan for ``scene`` (level ``level``, 1-based attempt ``attempt``)."""
        self._resolve(level, attempt, scene)
        n_pigs = len(getattr(scene, "pigs", ()) or ())
        mem = self.memory
        if mem is None:
            plan = self._decide(self.decide, scene, budget, level, fallbacks)
            return Chosen(plan, "quick", level, attempt, n_pigs)
        sig = mem.key(scene_signature(level, scene))
        plan, choice = self._from_memory(mem, sig, level, scene, budget, fallbacks)
        return Chosen(plan, choice, level, attempt, n_pigs, mem.used(sig, plan, choice))

    def _from_memory(self, mem: ShotMemory, sig: Any, level: int, scene: Any, budget: float,
                     fallbacks: list[str]) -> tuple[Any, str]:
        remembered = mem.good(sig)
        if remembered is not None:
            return remembered, "remembered"
        quick = mem.quick(sig)
        quick_choice = "cached"  # planned on an earlier visit of this scene
        if quick is None:
            quick = self._decide(self.decide, scene, budget, level, fallbacks)
            mem.set_quick(sig, quick)
            quick_choice = "quick"
        if planned(quick) and not mem.missed(sig, quick):
            return quick, quick_choice
        deep_budget = self.deep_budget_s
        if deep_budget > budget and not mem.deep_done(sig) and self.deep_allowed(deep_budget):
            why = "missed before" if mem.missed(sig, quick) else f"only a {quick.method} shot"
            self.event(
                "deep_think",
                f"level {level}: quick plan {why}; thinking again with {deep_budget:.1f} s",
                logging.INFO, level=level,
            )
            mem.set_deep(sig, self._decide(self.decide, scene, deep_budget, level, fallbacks))
        deep = mem.deep(sig)
        if deep is not None and planned(deep) and not mem.missed(sig, deep):
            return deep, "deep"
        for name, source in self.ideas:
            if not mem.ideas_done(sig, name) and (name == "arc" or self.deep_allowed(deep_budget)):
                try:
                    plans = list(source(scene, deep_budget))
                except Exception as exc:  # an idea that fails is no idea, never an end
                    self.event(f"{name}_failed", f"level {level}: {name} ideas failed ({exc})",
                               level=level)
                    plans = []
                mem.set_ideas(sig, name, plans)
                self.event(f"{name}_ideas", f"level {level}: no planned shot left; "
                           f"{len(plans)} {name} shot(s) to try", logging.INFO, level=level)
            for plan in mem.ideas(sig, name):
                if not (mem.near_miss(sig, plan) if name == "sweep" else mem.missed(sig, plan)):
                    return plan, name
        if not mem.missed(sig, quick):
            return quick, quick_choice
        if self.explore is not None:
            self.event("explore", f"level {level}: every plan for this scene missed; "
                       "exploring with a random naive shot", logging.INFO, level=level)
            return self._decide(self.explore, scene, budget, level, fallbacks), "explore"
        return quick, quick_choice
