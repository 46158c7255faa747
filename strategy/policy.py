"""The shot policy: the one object the agent asks "which shot?" and tells how each shot went.

:func:`make_policy` builds it from the strategy name and a seed. :meth:`Policy.choose` returns a
:class:`Decision` — the :class:`game.plan.ShotPlan`, how it was chosen, and notes for the event
log; :meth:`Policy.booked` takes the shot's outcome. Where plans come from is the policy's
:class:`Thinker`: :class:`RuleThinker` is the rule ladder (:func:`strategy.ladder.choose_shot`)
plus the exploration candidates (:mod:`strategy.candidates`).

The **naive** policy decides each scene afresh (the official naive agent neither remembers nor
explores). The **full** policy remembers scenes (:mod:`strategy.memory`: attempts at a level
replay the same scenes) and takes the first of these that has not missed on this scene:

1. ``remembered`` — a plan that made progress here before;
2. ``quick`` (or ``cached``: the quick plan of an earlier visit) — if it aims (not naive);
3. ``deep`` — the ladder again with the deep budget, once per scene, if the round has time;
4. the ideas, each worked out once per scene, in order: ``arc`` (the model's plain arcs),
   ``fan`` (numeric fan search), ``sweep`` (coarse-to-fine launch angles, skipping angles
   within 1° of a miss); fan and sweep only if the round has time;
5. the quick plan even if it is only the naive shot; else ``explore`` (a random naive shot).

A shot's outcome: WON is a hit, LOST a miss, and when the level goes on the next scene of the
same attempt tells (fewer pigs: a hit).

**Thinking with the physics.** A full policy given a ``world_source`` (a
:data:`strategy.physics.sight.WorldSource`: the scene as a simulator level — the server's
ground truth or vision rebuilt, or the benchmark's oracle) decides every scene it can see that
way by simulation (:class:`strategy.physics.think.PhysicsChooser`, choice ``simulated``): a
remembered hit is replayed, shots that missed on this scene *with this bird* are avoided, the
launch model is refitted to the last flight's trail, and predicted vs observed pigs are logged.
Where the source has no world (no ground truth, no reconstruction) the rules above decide.
"""

from __future__ import annotations

import logging
import random
import time
from dataclasses import dataclass
from typing import Protocol

from game.launch.aibirds2014 import AIBirds2014
from game.launch.base import LaunchModel
from game.plan import ShotPlan
from game.scene import Scene
from protocol.gamestate import GameState
from strategy.candidates.arcs import model_arcs
from strategy.candidates.fan import fan_plans
from strategy.candidates.naive import OfficialNaive
from strategy.candidates.sweep import sweep
from strategy.ladder import STRATEGIES, StrategyError, choose_shot
from strategy.memory import ShotMemory, Signature, Tried, scene_signature
from strategy.physics.sight import Sight, WorldSource
from strategy.physics.think import PhysicsChooser, ThinkConfig, ThinkError

log = logging.getLogger(__name__)

#: The exploration ideas, in the order they are tried.
IDEAS = ("arc", "fan", "sweep")
#: How a decision was made (``Decision.choice``; "fallback": the agent's, after an error).
CHOICES = ("quick", "cached", "deep", "remembered", "simulated", *IDEAS, "explore", "fallback")
#: A deep think or a fan/sweep search needs this many deep budgets of round time left.
DEEP_TIME_FACTOR = 4.0
#: A quick plan over this many budgets (+ 0.5 s) is logged as an overrun.
OVERRUN_FACTOR = 1.5


@dataclass(frozen=True)
class Note:
    """One line for the agent's event log: its event name, message and severity."""

    event: str
    message: str
    warning: bool = False


@dataclass(frozen=True)
class Decision:
    """The plan to shoot, how it was chosen (one of :data:`CHOICES`), notes for the event log
    and the fallbacks taken to get it (filled by the agent when choosing failed)."""

    plan: ShotPlan
    choice: str
    notes: tuple[Note, ...] = ()
    fallbacks: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.choice not in CHOICES:
            raise StrategyError(f"Decision: expected a choice in {CHOICES}, got {self.choice!r}")


class Thinker(Protocol):
    """Where a policy's plans come from (screen px, y down; budgets in seconds)."""

    def quick(self, scene: Scene, budget_s: float) -> ShotPlan:
        """The strategy's own plan within ``budget_s`` (the deep think: a bigger budget)."""
        ...

    def ideas(self, kind: str, scene: Scene, budget_s: float) -> list[ShotPlan]:
        """The exploration shots of one of :data:`IDEAS`, best first."""
        ...

    def explore(self, scene: Scene, budget_s: float) -> ShotPlan:
        """A random shot, for a scene where every plan missed."""
        ...


class RuleThinker:
    """The rule ladder of ``strategy`` ("full" or "naive") and the exploration candidates.

    ``seed`` seeds the naive strategy's random stream (one for the whole round, so that its
    random choices vary from shot to shot as the official agent's do) and, with ``seed + 1``,
    the exploration shots'. ``edge`` is the rebound planner's zone edge (px). ``model`` the
    launch model every rule aims with (default the 2014 one; :meth:`use_model`).
    """

    def __init__(self, strategy: str = "full", *, seed: int = 0, edge: int = 8,
                 model: LaunchModel | None = None) -> None:
        if strategy not in STRATEGIES:
            raise StrategyError(f"expected a strategy in {STRATEGIES}, got {strategy!r}")
        self.strategy = strategy
        self.edge = edge
        self.model: LaunchModel = model or AIBirds2014()
        self._rng = random.Random(seed)
        self._explore_rng = random.Random(seed + 1)

    def use_model(self, model: LaunchModel) -> None:
        """Aim every rule with ``model`` from now on (the game's, maybe calibrated)."""
        self.model = model

    def quick(self, scene: Scene, budget_s: float) -> ShotPlan:
        start = time.monotonic()
        plan = choose_shot(scene, strategy=self.strategy, budget_s=budget_s, edge=self.edge,
                           rng=self._rng, model=self.model)
        spent = time.monotonic() - start
        if self.strategy != "naive" and spent > OVERRUN_FACTOR * budget_s + 0.5:
            log.warning("planner took %.2f s of a %.2f s budget", spent, budget_s)
        return plan

    def ideas(self, kind: str, scene: Scene, budget_s: float) -> list[ShotPlan]:
        if kind == "arc":
            return model_arcs(scene, self.model)
        if kind == "fan":
            return fan_plans(scene, budget_s=budget_s, model=self.model)
        if kind == "sweep":
            return sweep(scene, model=self.model)
        raise StrategyError(f"expected an idea in {IDEAS}, got {kind!r}")

    def explore(self, scene: Scene, budget_s: float) -> ShotPlan:
        return choose_shot(scene, strategy="naive", budget_s=budget_s, edge=self.edge,
                           rng=self._explore_rng, model=self.model)


@dataclass
class _Shot:
    """The decision in flight: where it was made and its entry in the memory."""

    decision: Decision
    level: int
    attempt: int
    n_pigs: int
    tried: Tried | None


class Policy:
    """See the module docstring. ``memory`` None: decide each scene afresh (the naive policy);
    ``deep_budget_s`` the budget of the deep think and of the fan search."""

    def __init__(self, thinker: Thinker, *, memory: ShotMemory | None = None,
                 deep_budget_s: float = 5.0, physics: PhysicsChooser | None = None,
                 world_source: WorldSource | None = None) -> None:
        self.thinker = thinker
        self.memory = memory
        self.deep_budget_s = deep_budget_s
        self.physics = physics
        self.world_source = world_source
        self._last: _Shot | None = None
        self._pending: _Shot | None = None  # outcome known at the next look
        self._notes: list[Note] = []        # predicted vs observed, for the next decision

    def use_model(self, model: LaunchModel) -> None:
        """Aim and simulate with ``model`` (the agent's choice for the game being played): the
        rules and the physics alike."""
        if isinstance(self.thinker, RuleThinker):
            self.thinker.use_model(model)
        if self.physics is not None:
            self.physics.use_model(model)

    def use_world_source(self, source: WorldSource | None) -> None:
        """Where the scene's simulator world comes from (None: decide by the rules)."""
        self.world_source = source

    def close(self) -> None:
        """Stop the rollout workers (a game's end)."""
        if self.physics is not None:
            self.physics.close()

    # --- outcomes ---------------------------------------------------------------------------
    def booked(self, decision: Decision, outcome: GameState) -> None:
        """Record how the shot of ``decision`` went (the state once the scene settled)."""
        shot = self._last
        if shot is None or shot.decision is not decision or shot.tried is None:
            return
        if outcome == GameState.WON:
            shot.tried.outcome = "hit"
            self._observed(shot, shot.n_pigs)
        elif outcome == GameState.LOST:
            shot.tried.outcome = "miss"
            self._observed(shot, None)
        else:
            self._pending = shot

    def _resolve(self, level: int, attempt: int, scene: Scene) -> None:
        pending, self._pending = self._pending, None
        if pending is not None and pending.tried is not None and (
                pending.level, pending.attempt) == (level, attempt):
            pending.tried.outcome = "hit" if len(scene.pigs) < pending.n_pigs else "miss"
            self._observed(pending, pending.n_pigs - len(scene.pigs))

    def _observed(self, shot: _Shot, killed: int | None) -> None:
        """Log predicted vs observed pigs killed for a simulated shot (None: the level was
        lost, how many died is not shown)."""
        pred = shot.decision.plan.predicted
        if pred is None:
            return
        seen = "the level lost" if killed is None else f"{killed} killed"
        off = killed is None or killed != pred.pigs_killed
        self._notes.append(Note("prediction", f"level {shot.level}: predicted "
                                f"{pred.pigs_killed}/{pred.pigs_before} pigs (won in "
                                f"{pred.win_share:.0%} of {pred.worlds} worlds); observed: {seen}",
                                warning=off))

    # --- choosing ---------------------------------------------------------------------------
    def choose(self, level: int, attempt: int, scene: Scene, budget_s: float, *,
               round_left_s: float | None = None) -> Decision:
        """The shot for ``scene`` (level ``level``, 1-based attempt ``attempt``) within
        ``budget_s`` seconds of thinking; ``round_left_s`` the round's time left (None: no
        limit), which decides whether there is time to think deeper."""
        previous = self._last
        self._resolve(level, attempt, scene)
        tried = None
        notes, self._notes = self._notes, []
        sight = None
        if self.physics is not None and self.memory is not None and self.world_source is not None:
            sight = self.world_source(scene)
        if sight is not None and self.physics is not None and self.memory is not None:
            sig = self.memory.key(scene_signature(level, scene))
            decision = self._simulated(self.physics, self.memory, sig, level, scene, sight,
                                       previous, notes)
            tried = self.memory.used(sig, decision.plan, decision.choice)
        elif self.memory is None:
            decision = Decision(self.thinker.quick(scene, budget_s), "quick", tuple(notes))
        else:
            sig = self.memory.key(scene_signature(level, scene))
            deep_ok = (round_left_s is None
                       or round_left_s > DEEP_TIME_FACTOR * self.deep_budget_s)
            plan, choice = self._recall(self.memory, sig, level, scene, budget_s, deep_ok, notes)
            decision = Decision(plan, choice, tuple(notes))
            tried = self.memory.used(sig, plan, choice)
        self._last = _Shot(decision, level, attempt, len(scene.pigs), tried)
        return decision

    def _simulated(self, physics: PhysicsChooser, mem: ShotMemory, sig: Signature, level: int,
                   scene: Scene, sight: Sight, previous: _Shot | None, notes: list[Note]
                   ) -> Decision:
        """The physics decision: a remembered hit, else the simulated choice avoiding this
        bird's misses on this scene (after refitting the model to the last trail)."""
        if previous is not None and previous.level == level and sight.trail_px:
            line = physics.learn(level, previous.decision.plan, sight.trail_px,
                                 ppu=sight.camera.ppu)
            if line:
                notes.append(Note("calibrated", line))
        remembered = mem.good(sig)
        if remembered is not None and remembered.bird == scene.bird_on_sling:
            return Decision(remembered, "remembered", tuple(notes))
        avoid = mem.misses(sig, bird=scene.bird_on_sling)
        if avoid:
            notes.append(Note("avoid", f"level {level}: {len(avoid)} shot(s) missed here with "
                              f"this bird; simulating the others"))
        try:
            plan = physics.choose(scene, sight, level=level, avoid=avoid)
        except ThinkError as exc:
            notes.append(Note("no_simulation", f"level {level}: {exc}; deciding by the rules",
                              warning=True))
            return Decision(self.thinker.quick(scene, self.deep_budget_s), "quick", tuple(notes))
        return Decision(plan, "simulated", tuple(notes))

    def _recall(self, mem: ShotMemory, sig: Signature, level: int, scene: Scene,
                budget_s: float, deep_ok: bool, notes: list[Note]) -> tuple[ShotPlan, str]:
        remembered = mem.good(sig)
        if remembered is not None:
            return remembered, "remembered"
        quick = mem.quick(sig)
        quick_choice = "cached"  # planned on an earlier visit of this scene
        if quick is None:
            quick = self.thinker.quick(scene, budget_s)
            mem.set_quick(sig, quick)
            quick_choice = "quick"
        if quick.planned and not mem.missed(sig, quick):
            return quick, quick_choice
        deep = self._deep(mem, sig, level, scene, budget_s, deep_ok, quick, notes)
        if deep is not None and deep.planned and not mem.missed(sig, deep):
            return deep, "deep"
        for kind in IDEAS:
            if not mem.ideas_done(sig, kind) and (kind == "arc" or deep_ok):
                mem.set_ideas(sig, kind, [])  # worked out once, even if it fails
                mem.set_ideas(sig, kind, self.thinker.ideas(kind, scene, self.deep_budget_s))
                notes.append(Note(f"{kind}_ideas", f"level {level}: no planned shot left; "
                                  f"{len(mem.ideas(sig, kind))} {kind} shot(s) to try"))
            for plan in mem.ideas(sig, kind):
                if not (mem.near_miss(sig, plan) if kind == "sweep" else mem.missed(sig, plan)):
                    return plan, kind
        if not mem.missed(sig, quick):
            return quick, quick_choice
        notes.append(Note("explore", f"level {level}: every plan for this scene missed; "
                          "exploring with a random naive shot"))
        return self.thinker.explore(scene, budget_s), "explore"

    def _deep(self, mem: ShotMemory, sig: Signature, level: int, scene: Scene, budget_s: float,
              deep_ok: bool, quick: ShotPlan, notes: list[Note]) -> ShotPlan | None:
        """The deep plan of this scene, thought once (when the round has time for it)."""
        deep_budget = self.deep_budget_s
        if deep_budget > budget_s and not mem.deep_done(sig) and deep_ok:
            why = "missed before" if mem.missed(sig, quick) else f"only a {quick.method} shot"
            notes.append(Note("deep_think", f"level {level}: quick plan {why}; thinking again "
                              f"with {deep_budget:.1f} s"))
            mem.set_deep(sig, None)  # thought once, even if it fails
            mem.set_deep(sig, self.thinker.quick(scene, deep_budget))
        return mem.deep(sig)


def make_policy(strategy: str = "full", *, seed: int = 0, model: LaunchModel | None = None,
                think: ThinkConfig | None = None, world_source: WorldSource | None = None,
                deep_budget_s: float = 5.0, edge: int = 8) -> Policy:
    """The policy of ``strategy``: "full" (physics where ``world_source`` gives a world, else
    the rule ladder with a scene memory, the deep think and the exploration ideas) or "naive"
    (the official naive agent, no memory, no physics).

    ``model`` the launch model to aim and simulate with (default the 2014 one; the agent may
    change it with :meth:`Policy.use_model`); ``think`` the physics budget
    (:class:`strategy.physics.think.ThinkConfig`: ``think_seconds``, ``think_workers``, …);
    ``seed`` seeds every random choice and the perturbed worlds: a given seed decides the same.

    >>> make_policy("naive").memory is None, make_policy("full").memory is not None
    (True, True)
    """
    if strategy == "naive":
        game = model.name if model is not None else "aibirds2014"
        return NaivePolicy(OfficialNaive(game, seed=seed, model=model))
    thinker = RuleThinker(strategy, seed=seed, edge=edge, model=model)
    if strategy != "full":
        return Policy(thinker, memory=None, deep_budget_s=deep_budget_s)
    physics = PhysicsChooser(thinker.model, think, seed=seed)
    return Policy(thinker, memory=ShotMemory(), deep_budget_s=deep_budget_s, physics=physics,
                  world_source=world_source)


class NaivePolicy(Policy):
    """The official naive agent as a policy (:class:`strategy.candidates.naive.OfficialNaive`,
    helper K's): no memory; it is told each shot's outcome (its first-shot rule) and the game's
    launch model (its rules and planner)."""

    def __init__(self, agent: OfficialNaive) -> None:
        super().__init__(agent, memory=None)
        self.naive = agent

    def use_model(self, model: LaunchModel) -> None:
        self.naive.use_model(model)

    def booked(self, decision: Decision, outcome: GameState) -> None:
        super().booked(decision, outcome)
        self.naive.booked(outcome)
