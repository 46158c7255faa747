"""The physics decision: fly every candidate, re-fly the best in perturbed worlds, choose.

:class:`PhysicsChooser` decides one shot for a :class:`~strategy.physics.sight.Sight`:

1. **Budget by work.** The shot's rollouts are counted, not timed: ``think_seconds ×
   think_workers`` core-seconds at an estimated cost per rollout that grows with the number of
   bodies (:func:`rollout_budget`), between ``min_rollouts`` and ``max_rollouts``. The same
   scene, config and seed give the same decision on any machine load; the wall clock is only a
   safety net (no rollout is started after ``SAFETY_FACTOR × think_seconds``).
2. **Nominal.** Candidates (:mod:`strategy.physics.candidates`, the rebound planner's
   intervals first) are flown once each in the nominal world, as many as 40 % of the budget
   allows (rebound and pig/TNT shots, the sweep, the rest); if none clears the level, the
   sweep's in-between angles next to its best shots; then the best three regions are refined
   (±0.25°, ±0.6° launch). Each shot's *margin* — how far the nearest shot killing fewer pigs
   is — counts for more than a few blocks' points: the middle of a wide window is preferred.
3. **Flight sizes.** The dominant unknown of a first shot is the flight's size, v²/g: a game
   launching a few per cent faster or with other gravity moves a winning window by degrees.
   Around each of the ``robust_top`` best regions (at most two per aim and per 2° region) the
   shots :data:`SIZE_OFFSETS` away are flown too, then every shot near a region's head — only
   the nominal winners, if there are any — at the
   flight sizes of :data:`~strategy.physics.rollout.SIZE_DESIGN` (v²/g × 1 ∓ ``robust_size``,
   then halfway), which fly in the nominal world itself (no world to build); each shot ranks
   by its value over the sizes (:func:`_size_key`: the nominal size weighs
   :data:`SIZE_NOMINAL_WEIGHT`).
4. **Robust.** The best :data:`FINAL_TOP` of them are flown again in ``robust_worlds`` seeded
   perturbed worlds (:func:`simulator.perturb.robust`: launch speed ±2 %, friction,
   restitution and density ±15 %, the scene ±2 px); each ranks by its mean over sizes and
   worlds blended with the ``quantile`` (a low one) of all its values
   (:data:`QUANTILE_WEIGHT`), plus its margin.
5. **Look-ahead.** When no candidate clears the level and birds remain, each of the best three
   is followed by a short search for the next bird in the world it leaves; the one leaving the
   best position wins.
6. **Avoid and learn.** Shots that missed on this scene with this bird are passed as ``avoid``
   and not chosen again; :meth:`PhysicsChooser.learn` refits the launch model to the last
   flight's observed trail (the part before its first contact), per level and bird type
   (:func:`refit`: the speed the rollouts fly, under either model).

Frames: screen px (y down) for plans and candidates; launch angles degrees CCW, y up.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

from game.launch.base import LaunchError, LaunchModel
from game.launch.sciencebirds import ScienceBirds
from game.plan import CandidateSummary, Prediction, ShotPlan
from game.scene import Scene
from simulator.perturb import ROBUST_PHYSICS, ROBUST_SHIFT_PX, ROBUST_SIZE, ROBUST_SPEED
from strategy.aim import Aim
from strategy.candidates.rebound import rebound_intervals
from strategy.launch_physics import planner_flight
from strategy.physics.candidates import candidates, nudged, sweep_angles, targets_of
from strategy.physics.pool import Job, RolloutPool
from strategy.physics.rollout import SIZE_DESIGN, SIZE_VARIANT, Candidate, Outcome
from strategy.physics.sight import Sight
from strategy.targets import pig_targets

#: No rollout is started once this many think budgets of wall time have passed (safety net).
SAFETY_FACTOR = 1.8
#: Shares of the budget: the nominal pass, then the search (sweep in-betweens when nothing
#: wins, and the refinement); the rest for the robust pass and the look-ahead.
NOMINAL_SHARE = 0.4
SEARCH_SHARE = 0.15
#: The coarse sweep's step (launch degrees) over the feasible range
#: (:func:`strategy.physics.candidates.sweep_angles`).
SWEEP_STEP_DEG = 2.5
#: Estimated core-seconds of one rollout: a fixed part and a part per body (measured on the
#: shared levels, see docs/strategy.md); only the count it gives matters, never the clock.
COST_FIXED_S = 0.012
COST_PER_BODY_S = 0.001
#: Share of the think budget given to rollouts (the rest: the rebound search, building worlds).
ROLLOUT_SHARE = 0.65
#: Rebound searches for at most this many pigs (each bounded by the planner's expansions).
MAX_REBOUND_TARGETS = 2
#: The planner's robust core (degrees) when the physics judges its intervals: the rollouts
#: (margins, perturbed worlds) judge robustness, the planner only says where to look — its
#: default 0.5° drops the narrower windows (btc_03/04 under Science Birds: 0.3–1° wide).
REBOUND_CORE_DEG = 0.1
#: Refinement offsets around the best nominal shots (launch degrees).
REFINE_OFFSETS = (-0.6, -0.25, 0.25, 0.6)
#: Look-ahead: the next bird's candidates per followed shot, and the weight of its value.
LOOKAHEAD_CANDIDATES = 16
LOOKAHEAD_WEIGHT = 0.8
#: Margins: a winning shot's distance (launch degrees, capped) to the nearest worse one is
#: worth this much value per degree — more than a few blocks' points, less than a pig.
MARGIN_WEIGHT = 4_000.0
MARGIN_CAP_DEG = 3.0
#: Shots within this many launch degrees are one region for the robust pass's diversity.
REGION_DEG = 2.0
#: The flight-size pass (``_sizes``): the shots this far (launch degrees) from each of the best
#: regions' heads are flown too; every shot within :data:`SIZE_REACH_DEG` of a head (same tap)
#: is flown at the flight sizes; the nominal size weighs this much of a shot's value over
#: sizes, every other size the same share of the rest; margins count for this share of
#: :data:`MARGIN_WEIGHT` there; the best :data:`FINAL_TOP` go on to the perturbed worlds.
SIZE_OFFSETS = (-1.5, -1.0, -0.5, 0.5, 1.0, 1.5)
SIZE_REACH_DEG = 1.6
SIZE_NOMINAL_WEIGHT = 0.3
SIZE_MARGIN_SHARE = 0.25
FINAL_TOP = 3
#: The low quantile's weight in the final rank (the rest: the mean over sizes and worlds).
QUANTILE_WEIGHT = 0.25
#: This many rollouts are flown in every decision, even past the safety net's deadline.
MIN_FLOWN = 8
#: A candidate within this many px of an avoided release (same tap) counts as that shot.
AVOID_PX = 1


class ThinkError(RuntimeError):
    """No shot could be simulated (the policy then decides by its rules)."""


@dataclass(frozen=True)
class ThinkConfig:
    """How hard the physics thinks per shot: ``think_seconds`` the budget (the CLI's
    ``--think-seconds``; turned into a rollout count), ``think_workers`` rollout processes (1:
    in the agent's own process), ``robust_worlds`` K perturbed worlds, ``robust_top`` shots
    re-flown in them, ``quantile`` the low quantile that ranks them, ``min_rollouts`` /
    ``max_rollouts`` the count's bounds, ``lookahead`` the next-bird search on/off;
    ``robust_speed``, ``robust_physics``, ``robust_shift_px`` the perturbed worlds' ranges
    (launch speed, friction/restitution/density, scene shift in px), ``robust_size`` the flight
    sizes' spread (v²/g ±); ``safety_factor`` the wall-clock safety net in think budgets (no
    rollout started past it)."""

    think_seconds: float = 10.0
    think_workers: int = 1
    robust_worlds: int = 3
    robust_top: int = 4
    quantile: float = 0.25
    min_rollouts: int = 24
    max_rollouts: int = 400
    lookahead: bool = True
    robust_speed: float = ROBUST_SPEED
    robust_physics: float = ROBUST_PHYSICS
    robust_shift_px: float = ROBUST_SHIFT_PX
    robust_size: float = ROBUST_SIZE
    safety_factor: float = SAFETY_FACTOR

    def __post_init__(self) -> None:
        if not (math.isfinite(self.think_seconds) and self.think_seconds > 0):
            raise ValueError(f"ThinkConfig: expected think_seconds > 0, got "
                             f"{self.think_seconds!r}")
        if self.think_workers < 1 or self.robust_worlds < 0 or self.robust_top < 1:
            raise ValueError(f"ThinkConfig: expected think_workers >= 1, robust_worlds >= 0, "
                             f"robust_top >= 1, got {self.think_workers}, {self.robust_worlds}, "
                             f"{self.robust_top}")
        if not self.safety_factor >= 1.0:
            raise ValueError(f"ThinkConfig: expected a safety factor >= 1, got "
                             f"{self.safety_factor}")
        if not 0.0 <= self.robust_size <= 0.5:
            raise ValueError(f"ThinkConfig: expected a flight-size spread in [0, 0.5], got "
                             f"{self.robust_size}")
        if not 0.0 <= self.quantile <= 1.0:
            raise ValueError(f"ThinkConfig: expected a quantile in [0, 1], got {self.quantile}")
        if not 1 <= self.min_rollouts <= self.max_rollouts:
            raise ValueError(f"ThinkConfig: expected 1 <= min_rollouts <= max_rollouts, got "
                             f"{self.min_rollouts}, {self.max_rollouts}")


def rollout_budget(config: ThinkConfig, bodies: int) -> int:
    """Rollouts for one shot in a scene of ``bodies`` bodies (counted work, see module doc).

    >>> rollout_budget(ThinkConfig(), 10), rollout_budget(ThinkConfig(), 200)
    (295, 30)
    """
    cost = COST_FIXED_S + COST_PER_BODY_S * max(0, bodies)
    n = int(config.think_seconds * config.think_workers * ROLLOUT_SHARE / cost)
    return max(config.min_rollouts, min(config.max_rollouts, n))


def low_quantile(values: Sequence[float], q: float) -> float:
    """The ``q`` quantile of ``values`` by the lower order statistic.

    >>> low_quantile([5.0, 1.0, 3.0, 4.0, 2.0], 0.25)
    2.0
    """
    ordered = sorted(values)
    return ordered[int(math.floor(q * (len(ordered) - 1)))]


@dataclass
class _Scored:
    cand: Candidate
    nominal: Outcome
    values: list[float]
    angle: float = 0.0     # launch degrees of the release point
    margin: float = 0.0    # see _margins
    sizes: dict[int, float] = field(default_factory=dict)  # flight size j → value

    @property
    def key(self) -> float:
        """The nominal rank: the value, and the margin over score differences."""
        return self.nominal.value + MARGIN_WEIGHT * self.margin

    @property
    def worlds(self) -> list[float]:
        """Its values in every world and flight size flown (the nominal world first)."""
        return self.values + list(self.sizes.values())

    def robust(self, q: float) -> float:
        """The low quantile of :attr:`worlds`."""
        return low_quantile(self.worlds, q)


class PhysicsChooser:
    """See the module docstring. ``model`` the launch model (:meth:`use_model`), ``config``
    the budget, ``seed`` the perturbed worlds' seed; ``clock`` the safety net's clock."""

    def __init__(self, model: LaunchModel, config: ThinkConfig | None = None, *, seed: int = 0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.model = model
        self.config = config or ThinkConfig()
        self.seed = seed
        self.clock = clock
        self.pool = RolloutPool(self.config.think_workers)
        self._calibrated: dict[tuple[int, str], LaunchModel] = {}
        self.last_work = 0  # rollouts of the last decision

    def use_model(self, model: LaunchModel) -> None:
        """Aim and simulate with ``model`` from now on (calibrations are dropped)."""
        self.model = model
        self._calibrated.clear()

    def close(self) -> None:
        self.pool.close()

    # --- learning ---------------------------------------------------------------------------
    def learn(self, level: int, plan: ShotPlan, trail_px: Sequence[tuple[float, float]],
              ppu: float | None = None) -> str | None:
        """Refit the model of (level, bird) to the observed flight of ``plan`` (screen px),
        cut at the predicted first contact; a line for the log, or None when nothing changed.
        ``ppu`` the scene's px per world unit where known (a Sight's camera): see
        :func:`refit`."""
        pred = plan.predicted
        if plan.bird is None or pred is None or len(trail_px) < 6:
            return None
        stop_x = pred.contacts[0][0] - 5 if pred.contacts else math.inf
        free = []
        for p in trail_px:  # in flight order, up to the predicted first contact
            if p[0] >= stop_x:
                break
            free.append(p)
        if len(free) < 6:
            return None
        model = self._model(level, plan.bird)
        sling = _sling_of(plan)
        try:
            tuned = refit(model, free, sling, plan.release, ppu)
            before = model.trail_error(free, sling, plan.release)
            after = tuned.trail_error(free, sling, plan.release)
        except (LaunchError, ValueError, ZeroDivisionError):
            return None
        if tuned == model or not after < before:
            return None
        self._calibrated[(level, plan.bird)] = tuned
        return (f"level {level}, {plan.bird}: launch model refitted to the observed flight "
                f"(RMS {before:.1f} px → {after:.1f} px over {len(free)} points)")

    def _model(self, level: int, bird: str) -> LaunchModel:
        """The model for ``bird`` ("red", …) on ``level``: calibrated there, else the game's."""
        return self._calibrated.get((level, bird), self.model)

    # --- deciding ---------------------------------------------------------------------------
    def choose(self, scene: Scene, sight: Sight, *, level: int = 0,
               avoid: Sequence[ShotPlan] = ()) -> ShotPlan:
        """The shot for ``scene`` simulated in ``sight`` (see the module docstring)."""
        t0 = self.clock()
        bird = bird_name(sight.bird)
        model = self._model(level, bird)
        job = self.pool.open(sight, model, self.seed, (self.config.robust_speed,
                                                       self.config.robust_physics,
                                                       self.config.robust_shift_px,
                                                       self.config.robust_size))
        nominal_world = job.nominal_world()
        targets = targets_of(nominal_world, sight.camera)
        run = _Run(job, rollout_budget(self.config, len(nominal_world.objects())),
                   t0 + self.config.safety_factor * self.config.think_seconds, self.clock,
                   avoid)
        log: list[str] = []
        rebound = self._rebound(scene, sight, model, log)
        sweep = sweep_angles(model, sight.sling, nominal_world, sight.camera, SWEEP_STEP_DEG)
        cands = candidates(model, sight.sling, sight.bird, targets, rebound=rebound, sweep=sweep)
        run.fly(_nominal_order(cands), int(run.budget * NOMINAL_SHARE))
        log.append(f"{len(cands)} candidates, {len(run.scored)} flown (budget {run.budget} "
                   f"rollouts)")
        if not any(s.nominal.won for s in run.scored):
            # nothing clears the level: fill in the sweep between its lattice points, best
            # neighbourhoods first, then look closer around the best shots
            run.fly(_between(model, sight.sling, run.scored),
                    int(run.budget * (NOMINAL_SHARE + SEARCH_SHARE)) - run.used
                    - 3 * len(REFINE_OFFSETS))
        _margins(run.scored)
        best = _distinct(sorted(run.scored, key=lambda s: s.key, reverse=True), 3)
        run.fly([c for s in best for c in nudged(model, sight.sling, s.cand, REFINE_OFFSETS)],
                int(run.budget * (NOMINAL_SHARE + SEARCH_SHARE)) - run.used)
        _margins(run.scored)
        top = self._sizes(run, model, sight)
        k_max = min(self.config.robust_worlds, max(0, (run.budget - run.used) // max(1, len(top))))
        for k in range(1, k_max + 1):
            outs = job.fly_many([s.cand for s in top], k, run.deadline, self.clock)
            if len(outs) < len(top):   # the safety net: the values so far must do
                break
            for s, o in zip(top, outs):
                s.values.append(o.value)
            run.used += len(outs)
        q = self.config.quantile
        rank = sorted(top, key=lambda s: (_robust_key(s, q), s.key), reverse=True)
        if (self.config.lookahead and len(sight.level.birds) > 1 and rank
                and not rank[0].nominal.won):
            rank, extra = self._lookahead(job, rank[:3], model, sight, run.budget - run.used,
                                          run.deadline)
            run.used += extra
            log.append(f"look-ahead over the best {min(3, len(rank))} ({extra} rollouts)")
        self.last_work = run.used
        return _plan(rank, run.scored, sight, bird, k_max, run.used, log, self.clock() - t0, q)

    def _sizes(self, run: _Run, model: LaunchModel, sight: Sight) -> list[_Scored]:
        """The flight-size pass: around each of the ``robust_top`` best regions, the shots
        :data:`SIZE_OFFSETS` away are flown too, then all of them at the flight sizes of the
        design (:func:`~strategy.physics.rollout.size_of`, extremes first) while the budget
        lasts; the best :data:`FINAL_TOP` by their value over sizes (:func:`_size_key`)."""
        heads = _distinct(sorted(run.scored, key=lambda s: s.key, reverse=True),
                          self.config.robust_top)
        if not heads:
            return []
        def left() -> int:  # what the sizes may spend: the perturbed worlds' share kept
            return run.budget - run.used - FINAL_TOP * self.config.robust_worlds

        run.fly([c for s in heads for c in nudged(model, sight.sling, s.cand, SIZE_OFFSETS)],
                max(0, left() // (1 + len(SIZE_DESIGN))))
        _margins(run.scored)
        near = sorted((s for s in run.scored
                       if any(s.cand.tap_ms == h.cand.tap_ms
                              and abs(s.angle - h.angle) <= SIZE_REACH_DEG for h in heads)),
                      key=lambda s: s.key, reverse=True)
        if any(s.nominal.won for s in near):
            # a shot losing at the nominal size, the likeliest game, bets on a window broken
            # into pieces: only the nominal winners go on
            near = [s for s in near if s.nominal.won]
        # at least the two extreme sizes for every shot kept
        near = near[:max(1, left() // 2)]
        for j in range(len(SIZE_DESIGN)):
            if left() < len(near):
                break
            outs = run.job.fly_many([s.cand for s in near], SIZE_VARIANT + j, run.deadline,
                                    run.clock)
            for s, o in zip(near, outs):
                s.sizes[j] = o.value
            run.used += len(outs)
            if len(outs) < len(near):  # the safety net
                break
        return _distinct(sorted(near, key=_size_key, reverse=True), FINAL_TOP)

    def _rebound(self, scene: Scene, sight: Sight, model: LaunchModel, log: list[str]
                 ) -> list[tuple[float, float, tuple[float, float]]]:
        """The rebound planner's intervals (launch degrees) at the first pigs of the scene."""
        rep = scene.representation
        if rep is None or scene.sling is None:
            return []
        aim = Aim(sight.sling, model, scene.bird_on_sling)
        pigs = pig_targets(scene)[:MAX_REBOUND_TARGETS]
        found = rebound_intervals(aim, rep, pigs, core_deg=REBOUND_CORE_DEG, qualitative=True)
        log.extend(aim.log)
        flight = planner_flight(model, sight.sling)
        out = []
        for (lo, hi), target in found:
            a, b = flight.to_launch(lo), flight.to_launch(hi)
            out.append((min(a, b), max(a, b), target.point))
        return out

    def _lookahead(self, job: Job, heads: list[_Scored], model: LaunchModel, sight: Sight,
                   left: int, deadline: float) -> tuple[list[_Scored], int]:
        """``heads`` re-ranked by their value plus the best next shot in the world each leaves."""
        # each followed shot costs one rollout to reach the world it leaves, then ``per``
        per = min(LOOKAHEAD_CANDIDATES, left // max(1, len(heads)) - 1)
        if per < 4:
            return heads, 0
        used = 0
        best: list[tuple[float, _Scored]] = []
        for s in heads:
            after = job.after(s.cand)
            used += 1
            if after is None:
                best.append((_quantile(s, self.config.quantile), s))
                continue
            nxt = Sight(after, sight.width, sight.height, source=sight.source)
            follow = job.follow(nxt, model, per, deadline)
            used += per
            best.append((_quantile(s, self.config.quantile) + LOOKAHEAD_WEIGHT * follow, s))
        best.sort(key=lambda t: t[0], reverse=True)
        return [s for _, s in best], used


#: Science Birds speed refit: factors of the model's launch speed tried (a grid, counted work).
SPEED_FIT_FACTORS = tuple(round(0.9 + 0.005 * i, 3) for i in range(41))


def refit(model: LaunchModel, trail: Sequence[tuple[float, float]], sling: Sequence[int],
          release: tuple[int, int], ppu: float | None = None) -> LaunchModel:
    """The model refitted to an observed free flight (screen px) of ``release``.

    The 2014 model's own calibration (the official ``adjustTrajectory``) refits its speed
    factor, which the rollouts fly. Science Birds' own calibration refits the px scale, which
    the rollouts do not use (they fly in world units through the level's camera): where the
    scene's ``ppu`` is known the px scale is fixed to it and the launch **speed** refitted
    instead — the factor of :data:`SPEED_FIT_FACTORS` (0.9–1.1) whose flight lies closest to
    the trail — so that a game launching a few per cent faster or slower (a served
    perturbation, another build) is flown that way in the next rollouts.
    """
    if not isinstance(model, ScienceBirds) or ppu is None:
        return model.calibrate(trail, sling, release)
    base = replace(model, px_per_unit=float(ppu))
    best = min(SPEED_FIT_FACTORS, key=lambda k: replace(base, speed=model.speed * k)
               .trail_error(trail, sling, release))
    return replace(base, speed=model.speed * best)


def _over_sizes(s: _Scored, centre: float) -> float:
    """A shot's mean value over the flight sizes it was flown at, ``centre`` its value at the
    nominal size: that one weighs :data:`SIZE_NOMINAL_WEIGHT`, every other size the same
    share of the rest."""
    w_other = (1.0 - SIZE_NOMINAL_WEIGHT) / len(SIZE_DESIGN)
    return ((SIZE_NOMINAL_WEIGHT * centre + w_other * sum(s.sizes.values()))
            / (SIZE_NOMINAL_WEIGHT + w_other * len(s.sizes)))


def _size_key(s: _Scored) -> float:
    """How a shot ranks in the flight-size pass: its value over the sizes, plus its margin."""
    return _over_sizes(s, s.nominal.value) + MARGIN_WEIGHT * SIZE_MARGIN_SHARE * s.margin


def _quantile(s: _Scored, q: float) -> float:
    return s.robust(q)


def _robust_key(s: _Scored, q: float) -> float:
    """How a shot ranks over its worlds: its value over the flight sizes (the perturbed
    worlds' mean standing in for the nominal value), blended with the low quantile of all its
    values by :data:`QUANTILE_WEIGHT` (the quantile alone would prefer a sure miss to a shot
    that wins in some worlds), plus its margin."""
    mean = _over_sizes(s, sum(s.values) / len(s.values))
    return ((1.0 - QUANTILE_WEIGHT) * mean + QUANTILE_WEIGHT * s.robust(q)
            + MARGIN_WEIGHT * SIZE_MARGIN_SHARE * s.margin)


class _Run:
    """One decision's nominal rollouts: what was flown, how many, within which budget."""

    def __init__(self, job: Job, budget: int, deadline: float, clock: Callable[[], float],
                 avoid: Sequence[ShotPlan]) -> None:
        self.job, self.budget, self.deadline, self.clock = job, budget, deadline, clock
        self.avoid = avoid
        self.scored: list[_Scored] = []
        self.used = 0
        self._seen: set[tuple[int, int, int]] = set()

    def angle(self, cand: Candidate) -> float:
        return float(self.job.model.release_angle(self.job.sight.sling, cand.release))

    def fly(self, cands: Sequence[Candidate], limit: int) -> None:
        """Fly the first ``limit`` new, not avoided ``cands`` in the nominal world."""
        todo = [c for c in _unique(list(cands), self._seen) if not _avoided(c, self.avoid)]
        todo = todo[:max(0, min(limit, self.budget - self.used))]
        # the first few rollouts are flown whatever the clock says: a shot is always chosen
        deadline = self.deadline if self.used >= MIN_FLOWN else math.inf
        outs = self.job.fly_many(todo, 0, deadline, self.clock)
        self.scored += [_Scored(c, o, [o.value], self.angle(c)) for c, o in zip(todo, outs)]
        self.used += len(outs)


def _nominal_order(cands: list[Candidate]) -> list[Candidate]:
    """Rebound and pig/TNT shots first, then the sweep, then the rest (supports, towers…)."""
    first = [c for c in cands if c.kind in ("rebound", "pig", "tnt") and c.tap_ms == 0]
    sweep = [c for c in cands if c.kind == "sweep"]
    return first + sweep + [c for c in cands if c not in first and c.kind != "sweep"]


def _between(model: LaunchModel, sling: Sequence[int], scored: list[_Scored]
             ) -> list[Candidate]:
    """The sweep's in-between angles (half its step), those next to its best shots first."""
    sweep = sorted((s for s in scored if s.cand.kind == "sweep"),
                   key=lambda s: s.nominal.value, reverse=True)
    out = []
    for s in sweep:
        out += nudged(model, sling, s.cand, (SWEEP_STEP_DEG / 2, -SWEEP_STEP_DEG / 2))
    return out


def _unique(cands: list[Candidate], seen: set[tuple[int, int, int]]) -> list[Candidate]:
    out = []
    for c in cands:
        if c.key not in seen:
            seen.add(c.key)
            out.append(c)
    return out


def _distinct(scored: list[_Scored], n: int) -> list[_Scored]:
    """The ``n`` best, at most two from the same aim (kind and target) and at most two within
    :data:`REGION_DEG` of each other's launch angle (a low arc's wide window must not be
    crowded out by a high arc's shots that score a few points more)."""
    out: list[_Scored] = []
    per: dict[tuple[str, tuple[float, float] | None], int] = {}
    for s in scored:
        key = (s.cand.kind, s.cand.target)
        near = sum(1 for t in out if abs(t.angle - s.angle) < REGION_DEG and
                   t.cand.tap_ms == s.cand.tap_ms)
        if per.get(key, 0) >= 2 or near >= 2:
            continue
        per[key] = per.get(key, 0) + 1
        out.append(s)
        if len(out) == n:
            break
    return out


def _margins(scored: list[_Scored]) -> None:
    """Each shot's margin: how far (launch degrees) the nearest flown shot with the same tap
    that kills fewer pigs is, at most :data:`MARGIN_CAP_DEG` — a shot in the middle of a wide
    window survives a launch that is a little off."""
    for s in scored:
        worse = [abs(t.angle - s.angle) for t in scored
                 if t.cand.tap_ms == s.cand.tap_ms and
                 t.nominal.pigs_killed < s.nominal.pigs_killed]
        s.margin = min([MARGIN_CAP_DEG, *worse]) if s.nominal.pigs_killed else 0.0


def _avoided(cand: Candidate, avoid: Sequence[ShotPlan]) -> bool:
    return any(abs(cand.release[0] - p.release[0]) <= AVOID_PX
               and abs(cand.release[1] - p.release[1]) <= AVOID_PX and cand.tap_ms == p.tap_ms
               for p in avoid)


def _sling_of(plan: ShotPlan) -> tuple[int, int, int, int]:
    if plan.sling is None:
        raise LaunchError("expected a plan that knows its sling box")
    return plan.sling


def bird_name(level_bird: str) -> str:
    """A level's bird type as the scene names it: "BirdRed" → "red"."""
    return level_bird.removeprefix("Bird").lower()


_METHOD = {"rebound": "rebound", "sweep": "sweep", "refine": "direct", "naive": "naive"}


def _plan(rank: list[_Scored], scored: list[_Scored], sight: Sight, bird: str, k: int,
          work: int, log: list[str], spent: float, q: float) -> ShotPlan:
    """The plan of the best-ranked shot, with its prediction and the candidates' summary."""
    if not scored:
        raise ThinkError("no candidate could be flown (no launch the game would accept)")
    best = rank[0] if rank else max(scored, key=lambda s: s.nominal.value)
    o = best.nominal
    method = _METHOD.get(best.cand.kind, "direct")
    if best.cand.kind == "refine" and best.cand.interval_deg is not None:
        method = "rebound"
    flown = best.worlds
    wins = sum(1 for v in flown if v >= o.pigs_before * 100_000.0) if o.pigs_before else 0
    pred = Prediction(pigs_before=o.pigs_before, pigs_killed=o.pigs_killed, score=o.score,
                      robust_value=round(best.robust(q), 1), worlds=len(flown),
                      win_share=round(wins / len(flown), 3), rollouts=work,
                      path=o.path, contacts=o.contacts, world=sight.source)
    shown = [best] + [s for s in rank if s is not best][:2]
    shown += [s for s in sorted(scored, key=lambda s: s.nominal.value, reverse=True)
              if s not in shown][:max(0, 8 - len(shown))]
    summary = tuple(CandidateSummary(
        kind=s.cand.kind, release=s.cand.release, tap_ms=s.cand.tap_ms,
        pigs_killed=s.nominal.pigs_killed, score=s.nominal.score,
        robust_value=round(s.robust(q), 1), path=s.nominal.path if i < 3 else (),
        contacts=s.nominal.contacts if i < 3 else ()) for i, s in enumerate(shown))
    reason = (f"simulated: {best.cand.why}; predicted {o.pigs_killed}/{o.pigs_before} pigs, "
              f"{o.score} points, wins in {wins}/{len(flown)} worlds")
    return ShotPlan.from_release(
        sight.sling, best.cand.release, target=best.cand.target,
        target_kind="tnt" if best.cand.kind == "tnt" else (
            "pig" if best.cand.target is not None else "structure"),
        method=method, reason=reason, interval_deg=best.cand.interval_deg,
        tap_ms=best.cand.tap_ms, decision_s=spent, bird=bird, log=tuple(log),
        predicted=pred, candidates=summary)
